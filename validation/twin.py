"""The plate model as the 3D's twin: each caption scene's plate run, from the 3D scene's own inputs, named
in the 3D words at the caption time T and at T - 60 min, beside the committed 3D caption run's words.

    python -m validation twin [--out DIR] [--scenes fig2b fig2c ...] [--n 64] [--results docs/results]

Per scene the plate scene is ``kind = "plate"``, ``layout = SCENE``, ``inputs = "3d"`` (lubrication.plate_scene):
the 3D scene's box, sheet, patches, rate, reactant, bending stiffness and the sheet's weight, on tau_Ra.  The
words come from fullsim.sheet.shape.classify, the plate's h~ sampled on the 3D sheet's nodes
(lubrication.plate_shape.shape_of); the 3D words from docs/results/SCENE (fullsim.tools.caption_results).
A scene the plate model cannot represent yet is listed with the reason, not run.

Writes DIR/twin.json: ``scenes`` {name: {label_2d_T, label_2d_T60, label_3d_T, label_3d_T60, wall_s, ...}}
and ``branches`` {name: {window_3d, window_2d, folds_2d, ...}} (the 2D entries None while the plate model
has no continuation), and DIR/twin.md, a table of the same.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from chemomorph.io import write_text_atomic

__all__ = ["TWIN_SCENES", "run_twin", "twin_config", "twin_scene"]

TWIN_SCENES = ("fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d", "fig4b")

# the 3D branches whose windows a 2D branch is to reproduce: the committed branch folder and its parameter
BRANCHES = {
    "fig2b-catalase-rate": {"branch": "docs/results/branches/fig2b-cat-printed", "param": "sheet.rates.CAT"},
    "fig2b-excess-density": {"branch": "docs/results/branches/fig2b-excess-printed",
                             "param": "sheet.excess_density"},
    "lift": {"branch": "docs/results/branches/lift-wall3", "param": "lift.weights"},
}


def _word(res: dict | None) -> str | None:
    from fullsim.tools.caption_results import _describe
    return None if res is None else _describe(res)


def twin_config(scene: str, n: int = 64) -> dict:
    """The plate scene of a caption scene's twin: its 3D inputs, run to the caption time T with an output at
    T - 60 min (the built-in lubrication scene SCENE-twin is this)."""
    from fullsim.sheet.captions import CAPTIONS
    T = CAPTIONS[scene].minutes
    return {"kind": "plate", "name": f"{scene}-twin", "layout": scene, "inputs": "3d", "n": n,
            "t_end_minutes": T, "outputs_minutes": [T - 60.0, T]}


def twin_scene(scene: str, n: int = 64, results: Path = Path("docs/results")) -> dict:
    """One scene's twin entry (see the module docstring)."""
    from fullsim.sheet.captions import CAPTIONS
    from fullsim.tools.caption_results import scene_row
    from lubrication.plate_scene import plate_scene_from_config
    from lubrication.plate_shape import shape_of
    from lubrication.plate_solver import solve_plate

    cap = CAPTIONS[scene]
    row = scene_row(Path(results), scene)
    out = {"paper": cap.words, "caption_min": cap.minutes, "label_3d_T60": _word(row["before"]),
           "label_3d_T": _word(row["at"]), "label_2d_T60": None, "label_2d_T": None, "wall_s": None,
           "n": n, "status": None, "message": ""}
    try:
        sc = plate_scene_from_config(twin_config(scene, n))
    except ValueError as e:   # a layout the plate model does not carry (several reactants, wall enzymes)
        out.update(status="not representable", message=str(e))
        return out
    _, model = sc.runs[0]
    tau = sc.physical.time_scale("Ra")
    t0 = time.perf_counter()
    try:
        sol = solve_plate(model, n, sc.times, sc.solver)
    except ValueError as e:   # a grid that does not fit the sheet
        out.update(status="not representable", message=str(e))
        return out
    out["wall_s"] = time.perf_counter() - t0
    out.update(status=sol.status, message=sol.message, t_reached_min=float(sol.t[-1] * tau / 60.0),
               h_range_T=[float(sol.h[-1].min()), float(sol.h[-1].max())], ceiling=model.ceiling,
               model={k: getattr(model, k) for k in ("Ra", "B", "D", "Q", "h0_over_H", "cini_over_C0", "KM_over_C0",
                                                     "sheet_buoyancy_over_C0", "chamber")})
    for key, k in (("label_2d_T60", 1), ("label_2d_T", 2)):
        if sol.t.size > k:
            out[key] = _word(shape_of(sol, scene, k))
    return out


def _branch_points_3d(folder: Path, param: str) -> dict:
    """The committed 3D branch's points: the parameter, label and steadiness of each, up and down."""
    import csv
    f = Path(folder) / "branches.csv"
    if not f.is_file():
        return {"points": None, "message": f"no {f}"}
    rows = list(csv.DictReader(f.open()))
    return {"points": [{"direction": r["direction"], "value": float(r[param]), "label": r["label"],
                        "steady": r["steady"] == "True"} for r in rows]}


def run_twin(out: Path, scenes=TWIN_SCENES, n: int = 64, results: Path = Path("docs/results")) -> dict:
    """Every scene's twin entry and the branches' 3D points; writes out/twin.json and out/twin.md."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = {"n": n, "scenes": {}, "branches": {}}
    for s in scenes:
        data["scenes"][s] = twin_scene(s, n, results)
        print(s, {k: data["scenes"][s][k] for k in ("label_2d_T60", "label_2d_T", "label_3d_T60", "label_3d_T",
                                                    "wall_s", "status")}, flush=True)
    for name, b in BRANCHES.items():
        data["branches"][name] = {"param": b["param"], "branch_3d": b["branch"], "window_2d": None, "folds_2d": None,
                                  "window_3d": None, "message_2d": "the plate model has no continuation yet",
                                  **_branch_points_3d(Path(b["branch"]), b["param"])}
    write_text_atomic(out / "twin.json", json.dumps(data, indent=1) + "\n")
    write_text_atomic(out / "twin.md", markdown(data))
    return data


def markdown(data: dict) -> str:
    lines = ["| scene | paper | 3D at T - 60 | 3D at T | 2D at T - 60 | 2D at T | 2D h~ at T | 2D wall s |",
             "|---|---|---|---|---|---|---|---|"]
    for s, r in data["scenes"].items():
        if r["status"] == "not representable":
            lines.append(f"| {s} | {r['paper']} | {r['label_3d_T60']} | {r['label_3d_T']} | not run: "
                         f"{r['message']} | | | |")
            continue
        h = r.get("h_range_T")
        hs = f"{h[0]:.2f}-{h[1]:.2f} (ceiling {r['ceiling']:.2f})" if h else "-"
        lines.append(f"| {s} | {r['paper']} | {r['label_3d_T60']} | {r['label_3d_T']} | {r['label_2d_T60']} | "
                     f"{r['label_2d_T']} | {hs} | {r['wall_s']:.1f} |")
    return "\n".join(lines) + "\n"

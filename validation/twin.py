"""The plate model as the 3D's twin: each caption scene's plate run, from the 3D scene's own inputs, named
in the 3D words at the caption time T and at T - 60 min, beside the committed 3D caption run's words.

    python -m validation twin [--out DIR] [--scenes fig2b fig2c ...] [--n 64] [--results docs/results]

Per scene the plate scene is ``kind = "plate"``, ``layout = SCENE``, ``inputs = "3d"`` (lubrication.plate_scene):
the 3D scene's box, sheet, patches, rate, reactant, bending stiffness and the sheet's weight, on tau_Ra.  The
words come from fullsim.sheet.shape.classify, the plate's h~ sampled on the 3D sheet's nodes
(lubrication.plate_shape.shape_of); the 3D words from docs/results/SCENE (fullsim.tools.caption_results).
A scene the plate model cannot represent yet is listed with the reason, not run.

The plate scene of each is the built-in lubrication scene SCENE-twin (twin_config).  The 2D branches are
steady sheets continued in the 3D branch's parameter at the caption time (branch_2d, lubrication.plate_steady);
``contrast`` is the plate's steady sheet for fig2b's reactant field with its lateral contrast scaled
(contrast_branch).

Writes DIR/twin.json: ``scenes`` {name: {label_2d_T, label_2d_T60, label_3d_T, label_3d_T60, wall_s, ...}},
``branches`` {name: {window_3d, window_2d, folds_2d, points_2d, wall_s_2d, ...}} and ``contrast``, and
DIR/twin.md, tables of the same.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from chemomorph.io import write_text_atomic

__all__ = ["TWIN_SCENES", "at_caption", "branch_2d", "contrast_branch", "lift_branch", "reactant_at_T", "run_twin",
           "sheet_load", "twin_config", "twin_scene"]

TWIN_SCENES = ("fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d", "fig4b")

# the 3D branches whose windows a 2D branch is to reproduce: the committed branch folder and its parameter
# and the 2D branch's range (lo, hi) in that parameter's units, continued from lo
BRANCHES = {
    "fig2b-catalase-rate": {"branch": "docs/results/branches/fig2b-cat-printed", "param": "sheet.rates.CAT",
                            "range_2d": (4.5e-7, 2.16e-5)},
    "fig2b-excess-density": {"branch": "docs/results/branches/fig2b-excess-printed",
                             "param": "sheet.excess_density", "range_2d": (0.04, 0.0005)},
    "lift": {"branch": "docs/results/branches/lift-wall3", "param": "lift.weights", "range_2d": (0.02, 2.0),
             "also": ("docs/results/branches/lift-wall3-down", "docs/results/branches/lift-wall3-fine")},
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


def _folds_3d(points) -> list:
    """The 3D branch's folds, bracketed: where the way up first leaves its flat sheet (between its last flat
    point and its first dome) and where the way down falls back (between its last dome and its first flat
    point); [lo, hi] each, or none where a direction does not change."""
    out = []
    for direction, a, b in (("up", "flat", "dome"), ("down", "dome", "flat")):
        leg = [p for p in points if p["direction"] == direction]
        if not leg:
            continue
        pts = sorted((p["value"], p["label"]) for p in leg)
        if leg[0]["value"] == pts[-1][0]:      # the leg steps its parameter down (from its first point)
            pts = pts[::-1]
        for (v0, w0), (v1, w1) in zip(pts, pts[1:]):
            if w0 == a and w1 == b:
                out.append(sorted([v0, v1]))
                break
    return out


def lift_branch(n: int = 64, at: dict | None = None) -> dict:
    """The prescribed lift in 2D: fig2b's twin with no reactant and the lift scene's sheet (its excess density
    scales the weight and the buoyancy), the lift (lubrication.plate's, fullsim's [lift] Gaussian of 3 dx as
    its column integral) continued in lift.weights over BRANCHES["lift"]["range_2d"]."""

    from fullsim.scene import load_scene as load_3d
    from lubrication.plate_steady import flat_start

    t0 = time.perf_counter()
    at = at or at_caption("fig2b", n)
    disc = at["disc"]
    m = disc.model
    lift_3d = load_3d("lift")
    s = float(lift_3d["sheet"]["excess_density"]) / float(load_3d("fig2b")["sheet"]["excess_density"])
    L = float(at["scene"].config["physical_from_3d"]["L"])
    sigma = float(lift_3d["lift"]["sigma_dx"]) * float(lift_3d["domain"]["dx"]) / L
    from lubrication.plate_discretisation import PlateDiscretisation
    disc = PlateDiscretisation(m.replace(lift_sigma=sigma), n)
    c = np.zeros(disc.n_c)
    lo, hi = BRANCHES["lift"]["range_2d"]

    def problem(lam):
        return disc.with_model(sheet_weight=m.sheet_weight * s, sheet_buoyancy_over_C0=m.sheet_buoyancy_over_C0 * s,
                               lift=lam), c

    return _continued(problem, disc, flat_start(problem(lo)[0], c), lo, hi, "lift.weights", t0)


def sheet_load(scene: str = "fig2b", n: int = 64, results: Path = Path("docs/results"), at: dict | None = None) -> dict:
    """Where the plate's and the 3D's sheets differ at the caption time T: the load each one's fluid carries.

    * 3D: the fluid's force on each node of the committed caption snapshot at T, which at a steady sheet
      balances the sheet's own forces (elastic, the floor's contact, weight: fullsim.sheet.network at the
      snapshot's positions), per node area over the sheet's weight per area: at its centre, its edge rows,
      its mean, and the share the floor carries.
    * 2D: the plate's steady sheet for the reactant at T (lubrication.plate_steady), its load
      p^- - p^+ = B lap^2 h + w - Pi(h) over w, the same places.
    * The 3D's load put on the plate's sheet alone (loaded_sheet, bilinear from the node grid), with the
      plate's bending and the network's: the height its centre takes, against the 3D's.
    * The flow under the 3D sheet's rim at T (the x = mid section): the inflow by the floor, the outflow
      above it, and their sum, through the vertical line under the rim below 5 dx."""
    from scipy.interpolate import RegularGridInterpolator

    from fullsim.scene import load_scene as load_3d
    from fullsim.sheet import network
    from fullsim.sheet.buckling import _sheet
    from lubrication.plate_discretisation import PlateDiscretisation
    from lubrication.plate_steady import flat_start, loaded_sheet, steady_sheet

    at = at or at_caption(scene, n)
    sc, disc, c = at["scene"], at["disc"], at["c"]
    T = sc.config["t_end_minutes"]
    cfg = load_3d(scene)
    spec, lat, net, box = _sheet(cfg)
    forces = network.make_sheet_forces(net, lat.kappa_s, lat.kappa_b, lat.epsilon, lat.omega, lat.r0, box,
                                       lat.weight, r0_wall=lat.r0_wall)
    snap = np.load(Path(results) / scene / f"snapshot_{T:08.2f}min.npz")
    pos = snap["positions"]
    f, *_ = forces(pos)
    steric = f - network.make_sheet_forces(net, lat.kappa_s, lat.kappa_b, 0.0, lat.omega, lat.r0, box, lat.weight,
                                           r0_wall=lat.r0_wall)(pos)[0]
    ni, nj = spec.nodes
    area = np.ones((ni, nj))                  # each node's share of the sheet, in b0^2
    area[[0, -1], :] *= 0.5
    area[:, [0, -1]] *= 0.5
    per_area = (-f[:, 2] / lat.weight).reshape(ni, nj) / area * (area.sum() / (ni * nj))

    def places(q, a):
        i, j = q.shape[0] // 2, q.shape[1] // 2
        return {"centre": float(q[i - 1:i + 1, j - 1:j + 1].mean()),
                "edge_rows": float(np.r_[q[0], q[-1], q[:, 0], q[:, -1]].mean()),
                "mean": float(np.sum(q * a) / a.sum())}

    out = {"scene": scene, "minutes": T, "load_3d": places(per_area, area),
           "floor_share_3d": float(steric[:, 2].sum() / (lat.weight * ni * nj)),
           "centre_3d": float(snap["centre_height"] / lat.r0_wall)}
    m = disc.model
    u, _ = steady_sheet(disc, c, flat_start(disc, c))
    h = u[:disc.n_sheet]
    W = (m.B * disc.L4 @ h + m.sheet_weight - disc.contact_pressure(h)) / m.sheet_weight
    out["load_2d"] = places(W.reshape(disc.nx, disc.ny), np.ones((disc.nx, disc.ny)))
    out["floor_share_2d"] = float(np.mean(disc.contact_pressure(h)) / m.sheet_weight)
    s = np.linspace(0.0, 1.0, ni)
    X = np.clip((disc.x - m.sheet.x0) / (m.sheet.x1 - m.sheet.x0), 0, 1)
    Y = np.clip((disc.y - m.sheet.y0) / (m.sheet.y1 - m.sheet.y0), 0, 1)
    XX, YY = np.meshgrid(X, Y, indexing="ij")
    q = RegularGridInterpolator((s, s), per_area)(np.stack([XX.ravel(), YY.ravel()], 1))
    for bending in ("plate", "network"):
        d = PlateDiscretisation(m.replace(bending=bending), n) if bending != m.bending else disc
        hh = loaded_sheet(d, m.sheet_weight * q).reshape(d.nx, d.ny)
        i, j = d.nx // 2, d.ny // 2
        out[f"under_3d_load_{bending}_centre"] = float(hh[i - 1:i + 1, j - 1:j + 1].mean())
    sec = np.load(Path(results) / scene / f"sections_{T:08.2f}min.npz")
    u_y = sec["x_mid_velocity"][1]                 # (y, z) at x = mid, m/s
    rim = int(np.floor(pos[:, 1].min()))           # the cell column under the sheet's rim
    col = u_y[rim + 1, :5] * 1e9                   # nm/s, z = 0.5 ... 4.5 dx
    out["rim_flow_3d"] = {"column_y_dx": rim + 1.5, "u_y_nm_s": [float(v) for v in col],
                          "inflow": float(col[col > 0].sum()), "outflow": float(col[col < 0].sum()),
                          "net": float(col.sum())}
    return out


def _window(points, word):
    """[lo, hi]: the least and the greatest parameter value among the points named `word`; None if none."""
    vals = [v for v, label in points if label == word]
    return [min(vals), max(vals)] if vals else None


def at_caption(scene: str = "fig2b", n: int = 64) -> dict:
    """A twin at its caption time T, for the 2D branches: its plate scene, grid and the reactant's field at T
    (computed once; branch_2d, contrast_branch and reactant_at_T take it)."""
    from lubrication.plate_discretisation import PlateDiscretisation
    from lubrication.plate_scene import plate_scene_from_config
    from lubrication.plate_steady import chamber_field

    sc = plate_scene_from_config(twin_config(scene, n))
    disc = PlateDiscretisation(sc.model, n)
    return {"scene": sc, "disc": disc, "c": chamber_field(disc, sc.times[-1])}


def branch_2d(name: str, n: int = 64, at: dict | None = None) -> dict:
    """The 2D branch of fig2b in a 3D branch's parameter, at the caption time T: the steady sheet for the
    reactant's field at T (lubrication.plate_steady), continued over BRANCHES[name]["range_2d"].

    * sheet.excess_density: the sheet's weight (sheet_weight) and its buoyancy in the drive
      (sheet_buoyancy_over_C0) scale with it; the reactant's field does not depend on it.
    * sheet.rates.CAT: Q scales with it on the scene's own scales (C0, tau_Ra kept); the reactant's field at
      T is computed at 13 rates spaced evenly in log over the range, linear between them.

    Each point is named by fullsim.sheet.shape.classify on the 3D sheet's nodes."""

    from fullsim.scene import load_scene as load_3d
    from lubrication.plate_steady import chamber_field, flat_start

    t0 = time.perf_counter()
    b = BRANCHES[name]
    at = at or at_caption("fig2b", n)
    sc, disc = at["scene"], at["disc"]
    m, T = sc.model, sc.times[-1]
    sheet = load_3d("fig2b")["sheet"]
    lo, hi = b["range_2d"]
    if b["param"] == "sheet.excess_density":
        base = float(sheet["excess_density"])
        c = at["c"]

        def problem(lam):
            return disc.with_model(sheet_weight=m.sheet_weight * lam / base,
                                   sheet_buoyancy_over_C0=m.sheet_buoyancy_over_C0 * lam / base), c
    else:
        base = float(sheet["rates"]["CAT"])
        grid = np.geomspace(lo, hi, 13)
        fields = np.array([chamber_field(disc.with_model(Q=m.Q * r / base), T) for r in grid])

        def problem(lam):
            k = int(np.clip(np.searchsorted(grid, lam) - 1, 0, grid.size - 2))
            a = (lam - grid[k]) / (grid[k + 1] - grid[k])
            return disc.with_model(Q=m.Q * lam / base), (1 - a) * fields[k] + a * fields[k + 1]

    d0, c0 = problem(lo)
    return _continued(problem, disc, flat_start(d0, c0), lo, hi, b["param"], t0)


def _continued(problem, disc, u0, lo, hi, param, t0) -> dict:
    """A 2D branch continued from the steady sheet nearest u0 over [lo, hi] (continue_branch), each point named
    on fig2b's nodes, with its dome window over the points reached without a fold."""
    from types import SimpleNamespace

    from lubrication.plate_shape import shape_of
    from lubrication.plate_steady import SteadyFailed, continue_branch

    try:
        br = continue_branch(problem, u0, lo, hi, param=param, ds=0.02, ds_max=0.05, max_points=400)
    except SteadyFailed as e:
        return {"window_2d": None, "folds_2d": None, "message_2d": str(e), "wall_s_2d": time.perf_counter() - t0}
    labels = [shape_of(SimpleNamespace(x=disc.x, y=disc.y, h=h[None]), "fig2b", 0)["label"] for h in br.h]
    # the points continued in the branch's own direction (dlam/ds of the start's sign) are those reached
    # from the start without a fold; between two folds the branch runs back (unstable on an S-curve)
    forward = np.sign(br.dlam_ds) == np.sign(br.dlam_ds[0])
    return {"window_2d": _window([(v, w) for v, w, f in zip(br.lam, labels, forward) if f], "dome"),
            "folds_2d": [f["lam"] for f in br.folds], "status_2d": br.status, "message_2d": br.message,
            "points_2d": [{"value": float(v), "label": w, "forward": bool(f), "h_max": float(h.max()),
                           "h_min": float(h.min())} for v, w, f, h in zip(br.lam, labels, forward, br.h)],
            "wall_s_2d": time.perf_counter() - t0}


def contrast_branch(n: int = 64, k_end: float = 80.0, at: dict | None = None) -> dict:
    """How much drive the plate needs for fig2b's dome: its steady sheet at the caption time T for the
    reactant's own field at T with its lateral contrast multiplied by k (c_mean + k (c - c_mean)), continued
    from k = 1 to k_end.  The 3D makes its dome at k = 1 (its own field, whose contrast the plate's matches:
    docs/results/2026-12-22-twin.md)."""
    from types import SimpleNamespace

    from lubrication.plate_shape import shape_of
    from lubrication.plate_steady import continue_branch, flat_start

    t0 = time.perf_counter()
    at = at or at_caption("fig2b", n)
    disc, c = at["disc"], at["c"]
    cm = float(np.sum(disc.cell_area * c) / disc.cell_area.sum())
    br = continue_branch(lambda k: (disc, cm + k * (c - cm)), flat_start(disc, c), 1.0, k_end,
                         param="contrast factor k", ds=0.01, ds_max=0.03, max_points=400)
    labels = [shape_of(SimpleNamespace(x=disc.x, y=disc.y, h=h[None]), "fig2b", 0)["label"] for h in br.h]
    return {"window_2d": _window(list(zip(br.lam, labels)), "dome"), "folds_2d": [f["lam"] for f in br.folds],
            "lifted_from": next((float(v) for v, w in zip(br.lam, labels) if w == "lifted"), None),
            "status_2d": br.status, "message_2d": br.message, "wall_s_2d": time.perf_counter() - t0,
            "points_2d": [{"value": float(v), "label": w, "h_max": float(h.max()), "h_min": float(h.min())}
                          for v, w, h in zip(br.lam, labels, br.h)]}


def reactant_at_T(scene: str = "fig2b", n: int = 64, results: Path = Path("docs/results"),
                  at: dict | None = None) -> dict | None:
    """The reactant on the chamber's mid-plane y = W/2 at the caption time T, 3D against 2D (mol/m^3): the 3D
    caption run's section (depth-averaged, and its range at each height) and the plate's c_ini - c~ C0 (depth-
    averaged by construction) along the same line.  None when the 3D section is not committed."""
    from fullsim.sheet.captions import CAPTIONS

    T = CAPTIONS[scene].minutes
    f = Path(results) / scene / f"sections_{T:08.2f}min.npz"
    if not f.is_file():
        return None
    z = np.load(f)
    C = z["y_mid_conc"][0].astype(float)                     # (x, z) on the 3D cells
    depth = C.mean(axis=1)
    at = at or at_caption(scene, n)
    sc, disc = at["scene"], at["disc"]
    c = at["c"].reshape(disc.Nx, disc.Ny)
    phys = sc.physical
    j = int(np.argmin(np.abs(disc.yc - 0.5 * sc.model.width)))
    plate = phys.initial_concentration - c[:, j] * phys.concentration_scale
    return {"section": str(f), "c_ini": phys.initial_concentration,
            "mean_3d": float(depth.mean()), "contrast_3d_depth_mean": float(np.ptp(depth)),
            "contrast_3d_by_height": [float(np.ptp(C[:, k])) for k in range(C.shape[1])],
            "mean_2d": float(plate.mean()), "contrast_2d": float(np.ptp(plate))}


def run_twin(out: Path, scenes=TWIN_SCENES, n: int = 64, results: Path = Path("docs/results")) -> dict:
    """Every scene's twin entry and the branches' 3D points; writes out/twin.json and out/twin.md."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = {"n": n, "scenes": {}, "branches": {}}
    for s in scenes:
        data["scenes"][s] = twin_scene(s, n, results)
        print(s, {k: data["scenes"][s][k] for k in ("label_2d_T60", "label_2d_T", "label_3d_T60", "label_3d_T",
                                                    "wall_s", "status")}, flush=True)
    at = at_caption("fig2b", n)       # fig2b at its caption time: the 2D branches and the reactant's comparison
    for name, b in BRANCHES.items():
        entry = {"param": b["param"], "branch_3d": b["branch"], "window_2d": None, "folds_2d": None,
                 "window_3d": None, **_branch_points_3d(Path(b["branch"]), b["param"])}
        for extra in b.get("also", ()):   # the same branch's other committed legs (down, finer)
            more = _branch_points_3d(Path(extra), b["param"])["points"]
            if entry["points"] is not None and more:
                entry["points"] += more
        if entry["points"]:
            entry["window_3d"] = _window([(p["value"], p["label"]) for p in entry["points"]
                                          if p["steady"] and (p["direction"] == "up" or "also" in b)], "dome")
            entry["folds_3d"] = _folds_3d(entry["points"])
        entry.update(lift_branch(n, at) if name == "lift" else branch_2d(name, n, at))
        data["branches"][name] = entry
        print(name, {k: entry.get(k) for k in ("window_3d", "window_2d", "folds_2d", "wall_s_2d")}, flush=True)
    data["reactant"] = reactant_at_T("fig2b", n, results, at)
    data["load"] = sheet_load("fig2b", n, results, at)
    data["contrast"] = contrast_branch(n, at=at)
    print("fig2b reactant contrast", {k: data["contrast"].get(k) for k in ("window_2d", "lifted_from", "wall_s_2d")},
          flush=True)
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
    if data.get("branches"):
        lines += ["", "| branch | 3D window (dome, steady) | 3D folds (bracketed) | 2D window (dome) | 2D folds | "
                      "2D wall s |", "|---|---|---|---|---|---|"]
        for name, b in data["branches"].items():
            fmt = lambda w: f"{w[0]:.3g} to {w[1]:.3g}" if w else "none"   # noqa: E731
            folds = ", ".join(f"{f:.3g}" for f in b.get("folds_2d") or []) or "none"
            wall = f"{b['wall_s_2d']:.1f}" if b.get("wall_s_2d") is not None else b.get("message_2d", "")
            folds3 = ", ".join(f"({lo:.3g}, {hi:.3g})" for lo, hi in b.get("folds_3d") or []) or "none"
            lines.append(f"| {name} ({b['param']}) | {fmt(b.get('window_3d'))} | {folds3} | "
                         f"{fmt(b.get('window_2d'))} | "
                         f"{folds} | {wall} |")
    if data.get("reactant"):
        r = data["reactant"]
        lines += ["", f"fig2b's reactant on the mid-plane at T (mol/m^3, c_ini {r['c_ini']:.4g}): 3D mean "
                      f"{r['mean_3d']:.3f}, range across x of the depth average {r['contrast_3d_depth_mean']:.3f} "
                      f"(at single heights {min(r['contrast_3d_by_height']):.3f}-"
                      f"{max(r['contrast_3d_by_height']):.3f}); "
                      f"2D mean {r['mean_2d']:.3f}, range {r['contrast_2d']:.3f}."]
    if data.get("load"):
        ld = data["load"]
        a, b, fl = ld["load_3d"], ld["load_2d"], ld["rim_flow_3d"]
        lines += ["", f"The load each fluid carries on fig2b's sheet at T, over the sheet's weight per area: 3D centre "
                      f"{a['centre']:.2f}, edge rows {a['edge_rows']:.2f}, mean {a['mean']:.2f} (the floor "
                      f"{ld['floor_share_3d']:.2f}); 2D centre {b['centre']:.2f}, edge rows {b['edge_rows']:.2f}, "
                      f"mean {b['mean']:.2f} (the floor {ld['floor_share_2d']:.2f}). The 3D's load on the plate's "
                      f"sheet alone: centre h~ {ld['under_3d_load_plate_centre']:.2f} (plate bending), "
                      f"{ld['under_3d_load_network_centre']:.2f} (network), against the 3D's {ld['centre_3d']:.2f}. "
                      f"Under the 3D's rim (y = {fl['column_y_dx']:.1f} dx, z < 5 dx): inflow {fl['inflow']:.0f}, "
                      f"outflow {fl['outflow']:.0f}, net {fl['net']:.0f} nm/s dx."]
    if data.get("contrast"):
        k = data["contrast"]
        w = k["window_2d"]
        lines += ["", f"fig2b's reactant field at T, its lateral contrast x k: the plate's steady sheet is a dome for "
                      f"k = {w[0]:.3g} to {w[1]:.3g}" if w else "fig2b's reactant contrast x k: no dome",
                  f"and lifted from k = {k['lifted_from']:.3g}" if k.get("lifted_from") else "",
                  f"({k['wall_s_2d']:.1f} s); the 3D makes its dome at k = 1."]
    return "\n".join(lines) + "\n"

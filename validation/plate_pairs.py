"""The 2D lubrication model (plate scenes) against the 3D simulation at early times, as maps.

    python -m validation plate [--out DIR] [--pairs fig2b fig2c fig3b] [--dt-factor F] [--threads N]

Pairs: the plate scene fig2b-2d, fig2c-2d, fig3b-2d against the 3D scene whose layout it reads
(lubrication.plate_scene), at the plate's output times.  Scales: tau_Ra and C0 = r L^2 / D of
lubrication.params.PhysicalParameters with the inputs in each plate scene's header (the Methods'
list for catalase; AP's K_M, PNPP's D, the net beta and the scaled rate for AP).  The 3D runs use the
validation settings of validation/compare.py (excess density 0.008 kg/m^3, the fixed buoyancy
reference) at ``--dt-factor`` x the paper's dt (default 1), once reacting and once passive (every
sheet enzyme off).  The chemically driven sheet is h~(reacting) - h~(passive), node by node.

Numbers per time (validation.metrics on the flattened maps):

* c~: the depth average (c_ini - <C>_z) / C0 on the 3D cells against the plate's c~ interpolated
  there: amplitude ratio (3D / plate), normalised L2, correlation r, and where each maximum is;
* h~: the 3D chemically driven height on the nodes against the plate's h~ - 1 interpolated at the
  nodes' (x, y): the same numbers, and the mean rise of the centre (the four middle nodes), the
  mid-edges and the corners in each model: which parts of the sheet rise first.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import write_text_atomic

from . import metrics
from .compare import PAPER_DT, VALIDATION_SETS

__all__ = ["PLATE_PAIRS", "PlatePair", "compare_plate_pair", "run_plate_comparison"]


@dataclass(frozen=True)
class PlatePair:
    name: str
    plate: str            # lubrication plate scene
    three_d: str          # fullsim scene
    species: str          # the reactant the plate's c is the depletion of
    physical: tuple       # PhysicalParameters keywords (as in the plate scene's header)
    sets_3d: tuple = ()


AP_PHYSICAL = (("K_M", 1.25), ("D", 0.209e-9), ("beta", 0.046e-3), ("r", 0.005 * 4.7e-8 / 3.6e-6), ("c_ini", 0.6))
PLATE_PAIRS = {
    "fig2b": PlatePair("fig2b", "fig2b-2d", "fig2b", "H2O2", (), VALIDATION_SETS),
    "fig2c": PlatePair("fig2c", "fig2c-2d", "fig2c", "PNPP", AP_PHYSICAL,
                       ("sheet.excess_density=0.008", "fluid.buoyancy_reference=fixed")),
    "fig3b": PlatePair("fig3b", "fig3b-2d", "fig3b", "H2O2", (), VALIDATION_SETS),
}


def _regions(Z):
    """Mean of the centre (middle 2 x 2), mid-edge and corner nodes of a node map (n_i, n_j)."""
    from fullsim.tools.branches import edge_heights

    n_i, n_j = Z.shape
    pos = np.zeros((n_i * n_j, 3))
    pos[:, 2] = Z.ravel()
    c, m, k, _ = edge_heights(pos, n_i, n_j)
    return {"centre": c, "mid_edges": m, "corners": k}


def _run_3d_maps(scene, times_s, sets, species, threads):
    from fullsim.scene import load_scene, setup_run
    from fullsim.sheet.coupler import SheetCoupler

    cfg = load_scene(scene, sets=list(sets) + ["scene.progress=false"])
    cfg["scene"]["threads"] = int(threads)
    sim, _ = setup_run(cfg)
    sheet = next(c for c in sim.couplers if isinstance(c, SheetCoupler))
    isp = sim.species[species]
    c_ini = float(cfg["species"][species]["C_init"])
    h0 = float(sheet.lat.origin[2])
    nx = sim.shape[0]
    n_i, n_j = sheet.spec.nodes
    out = {"steps": [], "time_s": [], "Z": [], "c": [], "xy": [], "c_ini": c_ini, "h0_lu": h0, "shape": sim.shape}
    t0 = time.perf_counter()
    for t in times_s:
        n = int(round(t / sim.units.dt))
        if n > sim.time_step:
            sim.step(n - sim.time_step)
        p = sheet.positions
        out["steps"].append(sim.time_step)
        out["time_s"].append(sim.units.time_si(sim.time_step))
        out["Z"].append(p[:, 2].reshape(n_i, n_j) / h0)
        out["xy"].append(p[:, :2].reshape(n_i, n_j, 2) / nx)     # x/L, y/L (L = nx dx)
        out["c"].append(c_ini - np.asarray(sim.conc[isp], float).mean(axis=2))
    out["wall_s"] = time.perf_counter() - t0
    out["dt"] = sim.units.dt
    return out


def _compare_maps(a, b):
    r = {"amplitude_plate": metrics.amplitude(a), "amplitude_3d": metrics.amplitude(b)}
    r["amplitude_ratio_3d_over_plate"] = None if r["amplitude_plate"] == 0 else r["amplitude_3d"] / r["amplitude_plate"]
    r["normalised_l2"] = metrics.normalised_l2(a, b)
    r["correlation"] = metrics.correlation(a, b)
    return r


def compare_plate_pair(pair, dt_factor=1.0, threads=1, log=print):
    from scipy.interpolate import RegularGridInterpolator

    from lubrication.params import PhysicalParameters
    from lubrication.plate_solver import solve_plate
    from lubrication.scene import load_scene

    if isinstance(pair, str):
        if pair not in PLATE_PAIRS:
            raise ValueError(f"pair = {pair!r}; known: {sorted(PLATE_PAIRS)}")
        pair = PLATE_PAIRS[pair]
    phys = PhysicalParameters(**dict(pair.physical))
    tau, C0 = phys.time_scale("Ra"), phys.concentration_scale
    sc = load_scene(pair.plate)
    model = sc.runs[0][1]
    t0 = time.perf_counter()
    sol = solve_plate(model, sc.n, sc.times, sc.solver)
    plate_s = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"plate scene {pair.plate}: {sol.message}")
    times_s = [t * tau for t in sc.times]
    sets = list(pair.sets_3d) + [f"domain.dt={dt_factor * PAPER_DT!r}"]
    log(f"{pair.name}: plate {plate_s:.1f} s; 3D at {times_s[-1]:.1f} s simulated, reacting and passive ...")
    from .compare import passive_sets
    rates_off = passive_sets(pair.three_d)
    tri = _run_3d_maps(pair.three_d, times_s, sets, pair.species, threads)
    pas = _run_3d_maps(pair.three_d, times_s, sets + rates_off, pair.species, threads)
    rows, maps = [], []
    for k, t in enumerate(sc.times):
        ih = RegularGridInterpolator((sol.x, sol.y), sol.h[k + 1] - 1.0, bounds_error=False, fill_value=None)
        ic = RegularGridInterpolator((sol.xc, sol.yc), sol.c[k + 1], bounds_error=False, fill_value=None)
        xy = tri["xy"][k]
        h_plate = ih(xy.reshape(-1, 2)).reshape(xy.shape[:2])
        dh_3d = tri["Z"][k] - pas["Z"][k]
        nx3, ny3 = tri["c"][k].shape
        XC, YC = np.meshgrid((np.arange(nx3) + 0.5) / nx3, (np.arange(ny3) + 0.5) / nx3, indexing="ij")
        c_plate = ic(np.stack([XC.ravel(), YC.ravel()], 1)).reshape(nx3, ny3)
        c_3d = tri["c"][k] / C0
        cc, ch = _compare_maps(c_plate, c_3d), _compare_maps(h_plate, dh_3d)
        for name, arr in (("c", (c_plate, c_3d)), ("h", (h_plate, dh_3d))):
            where = lambda q, g: [float(v) for v in g[np.unravel_index(np.argmax(q), q.shape)]]   # noqa: E731
            grid = xy if name == "h" else np.stack([XC, YC], -1)
            (cc if name == "c" else ch)["max_at_plate"] = where(arr[0], grid)
            (cc if name == "c" else ch)["max_at_3d"] = where(arr[1], grid)
        ch["regions_plate"], ch["regions_3d"] = _regions(h_plate), _regions(dh_3d)
        centre = np.array([0.5 * (model.sheet.x0 + model.sheet.x1), 0.5 * (model.sheet.y0 + model.sheet.y1)])
        for key in ("plate", "3d"):   # a symmetric layout has several equal maxima: their distance from the centre
            ch[f"max_radius_{key}"] = float(np.hypot(*(np.array(ch[f"max_at_{key}"]) - centre)))
        rows.append({"t_tilde": t, "time_s": times_s[k], "time_s_3d": tri["time_s"][k], "c_tilde": cc, "h_chem": ch,
                     "passive_mean_h_minus_1": float(pas["Z"][k].mean() - 1.0)})
        maps.append({"h_plate": h_plate, "dh_3d": dh_3d, "c_plate": c_plate, "c_3d": c_3d, "xy": xy})
    info = {"pair": pair.name, "plate_scene": pair.plate, "scene_3d": pair.three_d, "species": pair.species,
            "tau_s": tau, "C0": C0, "n": sc.n, "plate_solve_s": plate_s, "dt_3d_s": tri["dt"],
            "wall_3d_s": tri["wall_s"], "wall_3d_passive_s": pas["wall_s"], "sets_3d": sets, "times": rows}
    return info, maps


def _fmt(v, spec=".3g"):
    return "-" if v is None else format(v, spec)


def write_plate_report(report, out):
    lines = ["# The plate model against the 3D simulation: early-time maps", "",
             "Commands: " + "; ".join(sorted({f"`{i['command']}`" for i in report["pairs"].values()})), "",
             "h: the chemically driven 3D height (reacting - passive) on the nodes against the plate's h~ - 1 "
             "there; c: the depth-averaged depletion on the 3D cells.  Ratio: 3D / plate amplitude.  Regions: "
             "mean rise (h~ units) of the centre / mid-edges / corners.", "",
             "The h maximum: its distance from the sheet's centre (x/L), plate; 3D.", "",
             "| pair | t~ | s | c~ ratio | c~ L2 | c~ r | h ratio | h L2 | h r | h max from centre (plate; 3D) "
             "| regions plate | regions 3D |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, info in report["pairs"].items():
        for r in info["times"]:
            c, h = r["c_tilde"], r["h_chem"]
            reg = lambda d: " / ".join(f"{d[k]:.2e}" for k in ("centre", "mid_edges", "corners"))   # noqa: E731
            lines.append(
                f"| {name} | {r['t_tilde']:g} | {r['time_s']:.1f} | {_fmt(c['amplitude_ratio_3d_over_plate'])} | "
                f"{_fmt(c['normalised_l2'])} | {_fmt(c['correlation'])} | {_fmt(h['amplitude_ratio_3d_over_plate'])} | "
                f"{_fmt(h['normalised_l2'])} | {_fmt(h['correlation'])} | "
                f"{h['max_radius_plate']:.3f}; {h['max_radius_3d']:.3f} | {reg(h['regions_plate'])} | "
                f"{reg(h['regions_3d'])} |")
    lines += ["", "Costs: " + "; ".join(f"{n}: plate {i['plate_solve_s']:.1f} s, 3D {i['wall_3d_s']:.0f} + "
                                        f"{i['wall_3d_passive_s']:.0f} s at dt = {i['dt_3d_s']:g} s"
                                        for n, i in report["pairs"].items())]
    write_text_atomic(Path(out) / "plate_comparison.md", "\n".join(lines) + "\n")


def plot_plate_pair(info, maps, path):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    m = maps[-1]
    fig, ax = plt.subplots(2, 2, figsize=(7.5, 6.4))
    panels = ((m["h_plate"], "plate h~ - 1", True), (m["dh_3d"], "3D chemically driven h~", True),
              (m["c_plate"], "plate c~", False), (m["c_3d"], "3D c~ (depth average)", False))
    for a, (q, title, signed) in zip(ax.ravel(), panels):
        lim = float(np.abs(q).max()) or 1.0
        im = a.imshow(q.T, origin="lower", cmap="RdBu_r" if signed else "viridis",
                      vmin=-lim if signed else None, vmax=lim if signed else None)
        fig.colorbar(im, ax=a, shrink=0.8)
        a.set_title(title, fontsize=9)
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(f"{info['pair']}: t~ = {info['times'][-1]['t_tilde']:g} ({info['times'][-1]['time_s']:.1f} s); "
                 "sheet maps on the 16 x 16 nodes", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run_plate_comparison(out, pairs=("fig2b", "fig2c", "fig3b"), dt_factor=1.0, threads=1, command="", log=print):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    f = out / "plate_comparison.json"
    report = json.loads(f.read_text()) if f.is_file() else {"pairs": {}}   # a rerun of some pairs keeps the others
    for p in pairs:
        info, maps = compare_plate_pair(p, dt_factor, threads, log)
        info["png"] = f"plate_{p}.png"
        info["command"] = command
        plot_plate_pair(info, maps, out / info["png"])
        np.savez_compressed(out / f"plate_{p}_maps.npz", t_tilde=np.array([r["t_tilde"] for r in info["times"]]),
                            **{k: np.array([mp[k] for mp in maps]) for k in maps[0]})   # to redraw without rerunning
        report["pairs"][p] = info
        write_text_atomic(out / "plate_comparison.json", dumps(json.loads(dumps(report))))
        write_plate_report(report, out)
    return report

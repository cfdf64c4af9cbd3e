"""The depth profile of the depletion, and the drive the lubrication model assumes.

Eqn (23) drives the sheet by Ra c~_x (1 - e h): the pressure under a layer whose solute is mixed over
its depth.  In a long-wave layer with no-slip floor and lid and no net flux, a density anomaly
rho0 beta C'(x, z) gives the floor a pressure gradient

    P0_x = g rho0 beta  int_0^H C'_x(x, s) phi(s / H) ds,      phi(sigma) = 1 - 3 sigma^2 + 2 sigma^3,

so a depth-mixed anomaly of column total M gives g rho0 beta M_x / 2, and one held at the floor
gives g rho0 beta M_x, twice as much.  The reactant the sheet depletes diffuses H in H^2 / D (about
1600 s on the paper's box), so at the compared times (t~ = 0.004-0.012, 8-23 s) the 3D depletion
lies within a few cells of the sheet.

``drive_factor`` measures, on a 3D depletion field d(x, z), the floor drive of its depth profile
over the drive of the same column total mixed over the depth (the lubrication's): 1 for a mixed
column, 2 for one held at the floor.  ``python -m validation depth`` runs the H/L study's strips
(validation.aspect, reacting only) and writes depth.md and depth.json.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import write_text_atomic

from . import aspect
from .compare import PAPER_DT

__all__ = ["pressure_weight", "floor_pressure_gradient", "drive_factor", "depth_centroid", "CASES", "parse_case",
           "measure_case", "run_depth_study"]

# layout:length, the H/L study's strips (validation.aspect) at the paper's box and beside it
CASES = ("fig6:40", "fig6:80", "fig6:160", "fig8:50", "fig8:100", "fig8:200", "fig8s3:100", "fig8s5:100",
         "fig8s7:100", "fig8s13:100")


def pressure_weight(sigma):
    """phi(sigma), sigma = z / H: the floor pressure gradient per unit anomaly gradient at height z."""
    s = np.asarray(sigma, float)
    return 1.0 - 3.0 * s**2 + 2.0 * s**3


def floor_pressure_gradient(anomaly_x, z, H):
    """P0_x / (g rho0 beta) for a depth profile of the anomaly's x-gradient sampled at heights z (midpoint
    rule over cells of equal height, z the cell centres in 0 .. H)."""
    a = np.asarray(anomaly_x, float)
    dz = H / a.shape[-1]
    return (a * pressure_weight(np.asarray(z, float) / H)).sum(axis=-1) * dz


def depth_centroid(depletion):
    """The depletion's centroid height / H over the whole field d[x, z] (cell centres)."""
    d = np.asarray(depletion, float)
    nz = d.shape[-1]
    w = d.sum(axis=tuple(range(d.ndim - 1)))
    return float((w * (np.arange(nz) + 0.5) / nz).sum() / w.sum())


def drive_factor(depletion):
    """The floor drive of a depletion field d[x, z] (cells of equal height) over the drive of its depth
    average mixed over the column: the least-squares factor between the x-profiles (means removed) of
    int d phi and (1/2) int d."""
    d = np.asarray(depletion, float)
    if d.ndim != 2 or d.shape[1] < 2:
        raise ValueError(f"depletion has shape {d.shape}; need [nx, nz] with nz >= 2")
    nz = d.shape[1]
    weighted = (d * pressure_weight((np.arange(nz) + 0.5) / nz)).mean(axis=1)
    mixed = 0.5 * d.mean(axis=1)
    w, m = weighted - weighted.mean(), mixed - mixed.mean()
    if not np.dot(m, m) > 0:
        raise ValueError("the depletion's depth average does not vary in x: no drive to compare")
    return float(np.dot(w, m) / np.dot(m, m))


def parse_case(case: str):
    """'fig6:80', 'fig8:100', 'fig8s5:100' -> (layout, nx)."""
    try:
        name, nx = case.split(":")
        nx = int(nx)
    except ValueError:
        raise ValueError(f"case {case!r}: give LAYOUT:LENGTH, e.g. fig6:80 or fig8s5:100") from None
    if name in aspect.LAYOUTS:
        lay = aspect.LAYOUTS[name]
    elif name.startswith("fig8s") and name[5:].isdigit():
        lay = aspect.stripe_layout(int(name[5:]))
    else:
        raise ValueError(f"case {case!r}: layout {name!r} is not one of {sorted(aspect.LAYOUTS)} or fig8sN (N odd)")
    aspect.strip_geometry(nx, lay)
    return lay, nx


def measure_case(case: str, out: Path, t_tilde=aspect.T_TILDE, dt: float = PAPER_DT, threads: int = 1,
                 wall_r0_dx: float = aspect.WALL_R0_DX) -> dict:
    """The reacting 3D strip of one case stepped to each t~: the drive factor and centroid per time."""
    from fullsim.scene import load_scene, setup_run
    from lubrication.params import PhysicalParameters

    lay, nx = parse_case(case)
    scene = Path(out) / f"strip_{lay.name}_L{nx}.toml"
    write_text_atomic(scene, aspect.strip_scene_text(nx, dt, lay, wall_r0_dx))
    lcfg = aspect.lubrication_config(scene, nx, t_tilde, lay)
    tau = PhysicalParameters(**lcfg["physical"]).time_scale("Ra")
    cfg = load_scene(str(scene), sets=["scene.progress=false"])
    cfg["scene"]["threads"] = int(threads)
    sim, _ = setup_run(cfg)
    isp = sim.species["H2O2"]
    c_ini = float(cfg["species"]["H2O2"]["C_init"])
    t0 = time.perf_counter()
    rows = []
    for t in sorted(t_tilde):
        n = int(round(t * tau / sim.units.dt))
        if n > sim.time_step:
            sim.step(n - sim.time_step)
        d = c_ini - np.asarray(sim.conc[isp], float).mean(axis=1)     # uniform in y: the strip's mean
        rows.append({"t_tilde": t, "time_s": sim.units.time_si(sim.time_step), "drive_factor": drive_factor(d),
                     "centroid_z_over_H": depth_centroid(d)})
    return {"case": case, "layout": lay.name, "nx": nx, "L_over_H": nx / aspect.H_CELLS, "tau_s": tau,
            "H_squared_over_D_s": (aspect.H_CELLS * cfg["domain"]["dx"]) ** 2 / lcfg["physical"]["D"],
            "rows": rows, "wall_s": time.perf_counter() - t0}


def run_depth_study(out, cases=CASES, t_tilde=aspect.T_TILDE, dt: float = PAPER_DT, threads: int = 1,
                    command: str = "", wall_r0_dx: float = aspect.WALL_R0_DX) -> dict:
    """Every case (each checked before the first run); depth.json and depth.md in `out`."""
    for c in cases:
        parse_case(c)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = [measure_case(c, out, t_tilde, dt, threads, wall_r0_dx) for c in cases]
    report = {"command": command, "dt_3d_s": dt, "wall_r0_dx": float(wall_r0_dx), "cases": res,
              "wall_s": time.perf_counter() - t0}
    write_text_atomic(out / "depth.json", dumps(report))
    lines = ["# The depletion's depth profile against the lubrication's depth-mixed drive", "",
             f"`{command}` ({report['wall_s']:.0f} s); 3D dt = {dt:.3g} s, the H/L study's strips resting "
             f"{wall_r0_dx:g} dx over the floor, reacting. "
             "drive = the floor drive of the 3D depletion's depth profile over that of its column total mixed over "
             "the depth (validation/depth.py): 1 mixed, 2 held at the floor.", "",
             "| case | L/H | H^2/D (s) | t~ | t (s) | drive | centroid z/H |", "|---|---|---|---|---|---|---|"]
    for c in res:
        for r in c["rows"]:
            lines.append(f"| {c['case']} | {c['L_over_H']:.3g} | {c['H_squared_over_D_s']:.0f} | {r['t_tilde']:g} | "
                         f"{r['time_s']:.3g} | {r['drive_factor']:.3f} | {r['centroid_z_over_H']:.3f} |")
    write_text_atomic(out / "depth.md", "\n".join(lines) + "\n")
    return report

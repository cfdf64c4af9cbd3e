"""Run the two models at the same physical times and return their profiles.

Lubrication: ``lubrication.solvers.solve`` on a built-in scene (fig6, fig8) at the requested t~.
3D: a fullsim scene (fig2b, fig4b) set up by ``fullsim.scene.setup_run`` (as ``python -m
fullsim run`` does: the [sheet] coupler, the incompressible-advection correction), then
stepped to the step nearest each physical time; at each time the depth-averaged depletion in
the mid-plane and the sheet mid-line profile are taken (validation.extract).  No files are written by the 3D run.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import extract

__all__ = ["LubricationProfiles", "Profiles3D", "run_lubrication", "run_lubrication_config", "run_3d"]


@dataclass
class LubricationProfiles:
    scene: str
    t_tilde: list
    x_sheet: np.ndarray          # x/L of the sheet cells
    h: list                      # h~ per time
    x_chamber: np.ndarray        # x/L of the chamber cells
    c: list                      # c~ per time
    sheet_span: tuple
    wall_s: float
    stats: dict = field(default_factory=dict)


@dataclass
class Profiles3D:
    scene: str
    sets: list
    dt: float
    steps: list                  # time step of each snapshot
    time_s: list
    x_sheet: list                # x/L of the sheet mid-line per time
    h: list                      # h~ = z / h0 per time
    x_chamber: np.ndarray
    c: list                      # c~ per time
    c_ini: float
    h0_lu: float
    length_lu: float
    wall_s: float
    build_s: float
    meta: dict = field(default_factory=dict)
    flow: dict = field(default_factory=dict)   # extract.flow_plane at y = ny/2 at the last time


def run_lubrication(scene_name, t_tilde, overrides=()):
    """Solve a lubrication scene with its outputs at t_tilde (list of t~ > 0)."""
    from lubrication.scene import load_scene

    ts = sorted(float(t) for t in t_tilde)
    if not ts or ts[0] <= 0:
        raise ValueError(f"t_tilde = {t_tilde!r}; need at least one time t~ > 0")
    tl = ",".join(repr(t) for t in ts)
    return _solve_lubrication(scene_name, load_scene(scene_name, list(overrides) + [f"t_end={ts[-1]!r}",
                                                                                  f"outputs=[{tl}]"]), ts)


def run_lubrication_config(cfg):
    """Solve a lubrication scene given as a config dict (lubrication.scene.scene_from_config), with
    its outputs at cfg["outputs"]."""
    from lubrication.scene import scene_from_config

    ts = sorted(float(t) for t in cfg.get("outputs", ()))
    if not ts or ts[0] <= 0:
        raise ValueError(f"outputs = {cfg.get('outputs')!r}; need at least one time t~ > 0")
    return _solve_lubrication(str(cfg.get("name", "scene")), scene_from_config(cfg), ts)


def _solve_lubrication(scene_name, scene, ts):
    from lubrication.solvers import solve

    model = scene.runs[0][1]
    t0 = time.perf_counter()
    sol = solve(model, scene.n_chamber, scene.times, scene.solver)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"lubrication scene {scene_name}: solver failed: {sol.message}")
    idx = [int(np.argmin(np.abs(sol.t - t))) for t in ts]
    for t, k in zip(ts, idx):
        if abs(sol.t[k] - t) > 1e-9 * max(1.0, t):
            raise RuntimeError(f"lubrication scene {scene_name}: no output at t~ = {t} (have {list(sol.t)})")
    return LubricationProfiles(scene_name, ts, np.asarray(sol.x), [np.asarray(sol.h[k]) for k in idx],
                               np.asarray(sol.xc), [np.asarray(sol.c[k]) for k in idx],
                               (model.sheet_start, model.sheet_end), wall,
                               {k: v for k, v in sol.stats.items() if isinstance(v, (int, float, str))})


def run_3d(scene_name, times_s, sets=(), species="H2O2", threads=1):
    """Run a fullsim scene to each physical time (s) and extract the comparison profiles."""
    from fullsim.scene import load_scene, setup_run
    from fullsim.sheet.coupler import SheetCoupler

    ts = sorted(float(t) for t in times_s)
    if not ts or ts[0] <= 0:
        raise ValueError(f"times_s = {times_s!r}; need at least one physical time > 0 s")
    sets = list(sets) + ["scene.progress=false"]
    t0 = time.perf_counter()
    cfg = load_scene(scene_name, sets=sets)
    cfg["scene"]["threads"] = int(threads)
    sim, _ = setup_run(cfg)
    build = time.perf_counter() - t0
    sheets = [c for c in sim.couplers if isinstance(c, SheetCoupler)]
    if len(sheets) != 1:
        raise ValueError(f"3D scene {scene_name!r} has {len(sheets)} sheets; the comparison needs exactly one")
    sheet = sheets[0]
    if sim.species is None or species not in sim.species:
        raise ValueError(f"3D scene {scene_name!r} has no species {species!r} (has {list(sim.species or [])})")
    isp = sim.species[species]
    c_ini = float(cfg["species"][species]["C_init"])
    nx, ny, _ = sim.shape
    h0 = float(sheet.lat.origin[2])
    y_mid_sheet = float(sheet.lat.origin[1] + 0.5 * (sheet.spec.nodes[1] - 1) * sheet.lat.b0)
    dt = sim.units.dt
    steps = [int(round(t / dt)) for t in ts]
    if steps[0] < 1:
        raise ValueError(f"times_s = {ts}: the first time is below one 3D step (dt = {dt} s)")
    out = Profiles3D(scene_name, sets, dt, [], [], [], [], np.zeros(0), [], c_ini, h0, float(nx), 0.0, build,
                     meta={"shape": list(sim.shape), "dx_m": sim.units.dx, "tau": sim.tau, "collision": sim.collision,
                           "nodes": list(sheet.spec.nodes), "y_mid_conc_lu": 0.5 * ny,
                           "y_mid_sheet_lu": y_mid_sheet, "sheet_x_lu": [float(sheet.positions[:, 0].min()),
                                                                        float(sheet.positions[:, 0].max())]})
    t1 = time.perf_counter()
    for n in steps:
        if n > sim.time_step:
            sim.step(n - sim.time_step)
        xs, hs = extract.sheet_midline_profile(sheet.positions, sheet.spec.nodes, h0, nx, y_mid_sheet)
        xc, cs = extract.depth_averaged_depletion(sim.conc[isp], c_ini, 1.0, 0.5 * ny)
        out.steps.append(sim.time_step)
        out.time_s.append(sim.units.time_si(sim.time_step))
        out.x_sheet.append(xs)
        out.h.append(hs)
        out.x_chamber = xc
        out.c.append(cs)       # (c_ini - c) in mol/m^3 (C0 = 1): scaled by the lubrication C0 by the caller
    out.wall_s = time.perf_counter() - t1
    out.flow = extract.flow_plane(sim.u, sim.conc[isp], c_ini, 0.5 * ny, sim.units.dx / dt)
    out.meta["steps_per_s"] = (steps[-1]) / max(out.wall_s, 1e-12)
    return out

"""Wall time per simulated minute of a sheet scene and where it goes.

python -m fullsim.tools.perf [SCENE] [--steps N] [--set KEY=VALUE ...] [--lbmpy] [--python-step]
                             [--versus KEY=VALUE ...]

Times N coupled steps as the run loop takes them (`Simulation.step` in strides of at most 1000
steps, i.e. the jitted driver of fullsim.stepper), after a warm-up whose time (Numba compilation
or cache loading) is reported apart.  Then each part alone, on the same arrays, in a compiled loop
of the same kernels the driver calls:

  lbm        fused halo + stream-collide (Guo forcing, writes rho and u)
  adr        adr.species_pass: ADR of every species, the incompressible correction, the buoyancy
             (per step: the pass's time / domain.species_every)
  ibm        kernel weights, interpolation of u, elastic / steric / gravity forces, spreading
  chemistry  node reactions (interpolate the substrate, Michaelis-Menten, spread the source), per step:
             the time of one update / domain.species_every, as adr
  walls      enzyme-coated wall fluxes (the same)
  other      the rest: the coupled step minus the parts

--python-step also times the step from Python (`sim.jitted = False`, the _one_step loop).
--lbmpy times a bare lbmpy D3Q19 TRT kernel with Guo forcing (the optional `bench` extra) on the
scene's own box with the same thread count, in a subprocess alternated `--rounds` times with the
timing of the coupled step (so both see the same machine load), and prints the ratio of the coupled
step's cell-update rate to lbmpy's: of the medians, and the median over the rounds of each round's
ratio to the mean of the lbmpy runs before and after it (paired: robust to a machine whose speed
drifts over minutes).  Medians of the timed repetitions.

--versus KEY=VALUE ... builds a second run with those settings added and alternates the two, one
repetition each, `--repeats` times: the median ms per step of each and the median of the paired
ratios (A / B).  A lever's speed-up is measured so, side by side, not across runs minutes apart.
"""
import argparse
import json
import os
import time

import numba
import numpy as np
from numba import njit

from .. import adr, stepper
from ..scene import load_scene, setup_run, total_steps
from ..sheet import kernel, network, reactions

PAPER_CAPTION_MINUTES = 390.0


@njit(cache=True)
def _lbm_loop(n, fs, fd, rho, u, F, wp, wm, px, py, pz, nblock):
    nx, ny, nz = rho.shape
    N = nx * ny * nz
    for _ in range(n):
        stepper.fluid_kernel(fs, fd, rho.reshape(N), u.reshape((3, N)), F.reshape((3, N)), nx, ny, nz, wp, wm,
                             px, py, pz, nblock)
        fs, fd = fd, fs


@njit(cache=True)
def _species_loop(n, C, Cn, u, src, D, scheme, kinds, cw, inc, px, py, pz, buoyancy, beta, C_ref, g, mean, F,
                  ext, has_ext, P):
    for _ in range(n):
        adr.species_pass(C, Cn, u, src, D, scheme, kinds, cw, inc, px, py, pz, buoyancy, beta, C_ref, g, mean, F,
                         ext, has_ext, P)
        C, Cn = Cn, C


@njit(cache=True)
def _ibm_loop(n, u, pos, I0, W, fnode, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0, r0w,
              weight, nbr_ref, nbr_keys, es, eb, energies, S, nblock):
    nx, ny, nz = u.shape[1], u.shape[2], u.shape[3]
    for _ in range(n):
        kernel.interpolate_weighted(u, I0, W, fnode)
        kernel.node_weights(pos, nx, ny, nz, periodic, I0, W)
        network.sheet_forces(pos, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0, r0w, weight,
                             nbr_ref, nbr_keys, fnode, es, eb, energies)
        kernel.spread_weighted(fnode, I0, W, S, nblock)


@njit(cache=True)
def _chem_loop(n, C, I0, W, r_nodes, r_ptr, r_species, r_nspec, r_coeffs, r_rmax, r_KM, area, to_conc, src):
    for _ in range(n):
        for r in range(r_ptr.shape[0] - 1):
            reactions.react_weighted(C, I0, W, r_nodes[r_ptr[r]:r_ptr[r + 1]], r_species[r, 0],
                                     r_species[r, :r_nspec[r]], r_coeffs[r, :r_nspec[r]], area, r_rmax[r], r_KM[r],
                                     to_conc, src)


@njit(cache=True)
def _walls_loop(n, C, src, wr_face, wr_sub, wr_prod, wr_yield, wr_nprod, wr_rmax, wr_KM, wr_first):
    for _ in range(n):
        for r in range(wr_face.shape[0]):
            adr.wall_reaction(C, src, wr_face[r], wr_sub[r], wr_prod[r, :wr_nprod[r]], wr_yield[r, :wr_nprod[r]],
                              wr_rmax[r], wr_KM[r], wr_first[r])


def _median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def _run_steps(sim, n):
    """n steps the way the run loop takes them (strides of at most 1000)."""
    end = sim.time_step + n
    while sim.time_step < end:
        sim.step(min(1000, end - sim.time_step))


def measure(scene, steps, sets=(), repeats=5, python_step=False, lbmpy=False, rounds=3, parts=True):
    """Time the coupled step of `scene` (median of the repeats); parts=False skips the timing of each
    part alone (the breakdown), which the caption table does not use."""
    cfg = load_scene(scene, list(sets))
    sim, _ = setup_run(cfg)
    threads = numba.get_num_threads()
    ncell = int(np.prod(sim.shape))
    out = {"scene": scene, "dt": sim.units.dt, "tau": sim.tau, "cells": ncell, "shape": list(sim.shape),
           "species": list(sim.species),
           "species_every": sim.species_every, "threads": threads, "precision": sim.precision, "steps": steps,
           "repeats": repeats, "loadavg_before": os.getloadavg()}
    sheet = next((cp for cp in sim.couplers if hasattr(cp, "jit_args")), None)
    out["nodes"] = int(sheet.positions.shape[0]) if sheet is not None else 0
    out["caption_steps"] = total_steps(cfg, sim.units)             # the scene's own duration
    out["caption_minutes"] = out["caption_steps"] * sim.units.dt / 60.0
    out["jitted"] = sim._jit_couplers() is not None
    t0 = time.perf_counter()
    sim.step(5)
    out["warmup_s"] = time.perf_counter() - t0   # compilation or cache loading
    lb, ts = [], []
    for _ in range(rounds if lbmpy else 1):   # alternated with lbmpy, so both see the same load
        if lbmpy:
            lb.append(_lbmpy_mlups(sim.shape, sim.precision, threads))
        for _ in range(repeats):
            t = time.perf_counter()
            _run_steps(sim, steps)
            ts.append((time.perf_counter() - t) / steps)
    if lbmpy:
        lb.append(_lbmpy_mlups(sim.shape, sim.precision, threads))
        paired = [ncell / float(np.median(ts[i * repeats:(i + 1) * repeats])) / 1e6 / (0.5 * (lb[i] + lb[i + 1]))
                  for i in range(rounds)]
        out["ratio_to_lbmpy_paired"] = float(np.median(paired))
        out["ratio_to_lbmpy_rounds"] = paired
    t_step = float(np.median(ts))
    out["ms_per_step"] = 1e3 * t_step
    out["ms_per_step_runs"] = [1e3 * t for t in ts]
    out["coupled_mlups"] = ncell / t_step / 1e6
    if lbmpy:
        from .bench import simd_target
        out["lbmpy_mlups"] = float(np.median(lb))
        out["lbmpy_simd"] = simd_target()
        out["lbmpy_mlups_runs"] = lb
        out["ratio_to_lbmpy"] = out["coupled_mlups"] / out["lbmpy_mlups"]
    if python_step:
        sim.jitted = False
        sim.step(2)
        out["python_ms_per_step"] = 1e3 * _median_time(lambda: sim.step(steps), repeats) / steps
        sim.jitted = True
    sim_min = sim.units.dt / 60.0          # simulated minutes per step
    if parts:
        part_s = _parts(sim, sheet, steps, repeats)
        per_min = {k: v / sim_min for k, v in part_s.items()}
        per_min["other"] = t_step / sim_min - sum(per_min.values())
        out["parts_ms_per_step"] = {k: 1e3 * v for k, v in part_s.items()}
        out["breakdown_s_per_sim_min"] = per_min
        out["mlups_lbm"] = ncell / part_s["lbm"] / 1e6
    out["wall_s_per_sim_min"] = t_step / sim_min
    out["projected_wall_min_per_390_sim_min"] = t_step / sim_min * PAPER_CAPTION_MINUTES / 60.0
    out["projected_caption_wall_min"] = t_step * out["caption_steps"] / 60.0
    out["loadavg_after"] = os.getloadavg()
    return out


def _parts(sim, sheet, steps, repeats):
    """Seconds per step of each part alone (same arrays, compiled loops; the state is not advanced
    consistently, so this comes after the coupled timing)."""
    n = max(1, steps // 2)
    j = sim._jit_static()
    nx, ny, nz = sim.shape
    fs, fd = sim._f.reshape(19, -1), sim._f_new.reshape(19, -1)
    wp, wm = sim.dtype(sim.omega_plus), sim.dtype(sim.omega_minus)
    args = (fs, fd, sim.rho, sim.u, sim.body_force, wp, wm, *sim._step_fluid.periodic, numba.get_num_threads())
    _lbm_loop(1, *args)
    parts = {"lbm": _median_time(lambda: _lbm_loop(n, *args), repeats) / n}
    if sim.conc is not None:
        inc = any(type(cp).__name__ == "IncompressibleAdvection" for cp in sim.couplers)
        ext = sim.external_force.astype(float)
        a = (sim.conc, sim._conc_new, sim.u, sim.source, j["D"], j["scheme"], j["kinds"], j["cw"], inc, *sim.periodic,
             j["buoyancy"], j["beta"], j["C_ref"], float(sim.gravity_lu), j["mean"], sim.body_force, ext,
             bool(ext.any()), j["P"])
        _species_loop(1, *a)
        # one pass every species_every steps: its cost per step
        parts["adr"] = _median_time(lambda: _species_loop(n, *a), repeats) / n / sim.species_every
        if sim.wall_reactions:
            w = (sim.conc, sim.source, *j["walls"])
            _walls_loop(1, *w)
            parts["walls"] = _median_time(lambda: _walls_loop(n, *w), repeats) / n / sim.species_every
    if sheet is not None:
        sa = sheet.jit_args()
        (pos, _, _, _, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0, r0w, weight, nbr_ref,
         nbr_keys, I0, W, fnode, es, eb, energies, r_nodes, r_ptr, r_species, r_nspec, r_coeffs, r_rmax, r_KM, area,
         to_conc) = sa[:33]
        S = np.zeros_like(sim.body_force)
        b = (sim.u, pos.copy(), I0, W, fnode, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0,
             r0w, weight, nbr_ref.copy(), nbr_keys.copy(), es, eb, energies, S, numba.get_num_threads())
        _ibm_loop(1, *b)
        parts["ibm"] = _median_time(lambda: _ibm_loop(n, *b), repeats) / n
        if sheet._react is not None:
            c = (sim.conc, I0, W, r_nodes, r_ptr, r_species, r_nspec, r_coeffs, r_rmax, r_KM, area, to_conc,
                 sim.source)
            _chem_loop(1, *c)
            # at the species updates only, as the adr part
            parts["chemistry"] = _median_time(lambda: _chem_loop(n, *c), repeats) / n / sim.species_every
    return parts


def _lbmpy_mlups(shape, precision, threads):
    from .bench import LBMPY_SCRIPT, _subprocess_json, simd_target
    return _subprocess_json(LBMPY_SCRIPT, [json.dumps(list(shape)), precision, "trt", str(threads), simd_target()],
                            threads)["mlups"]


def report(r):
    lines = [f"{r['scene']}: {'x'.join(map(str, r['shape']))} = {r['cells']} cells, {r['nodes']} nodes, species "
             f"{r['species']} (updated every {r.get('species_every', 1)} steps), dt = {r['dt']:.4g} s "
             f"(tau = {r['tau']:.2f}), {r['precision']}, {r['threads']} threads",
             f"  warm-up (compile / load caches) {r['warmup_s']:.1f} s; "
             f"{'jitted driver' if r['jitted'] else 'Python step (a coupler the driver does not know)'}",
             f"  coupled step {r['ms_per_step']:.3f} ms = {r['coupled_mlups']:.1f} cell-MLUPS; "
             f"{r['wall_s_per_sim_min']:.3g} s wall per simulated minute; "
             f"{r['projected_wall_min_per_390_sim_min']:.1f} wall min per 390 simulated min",
             f"  the scene's run ({r['caption_minutes']:.0f} simulated min, {r['caption_steps']} steps): "
             f"{r['projected_caption_wall_min']:.1f} wall min at this rate"]
    if "python_ms_per_step" in r:
        speedup = r["python_ms_per_step"] / r["ms_per_step"]
        lines.append(f"  Python step {r['python_ms_per_step']:.3f} ms (jitted driver {speedup:.2f}x faster)")
    b = r["breakdown_s_per_sim_min"]
    lines.append("  breakdown (s wall per simulated minute): " + ", ".join(f"{k} {v:.3g}" for k, v in b.items()))
    lines.append("  parts (ms per step): " + ", ".join(f"{k} {v:.3f}" for k, v in r["parts_ms_per_step"].items())
                 + f"; LBM alone {r['mlups_lbm']:.1f} MLUPS")
    if "lbmpy_mlups" in r:
        lines.append(f"  lbmpy D3Q19 TRT (bare kernel, {r.get('lbmpy_simd', '?')} SIMD, same box and threads) "
                     f"{r['lbmpy_mlups']:.1f} MLUPS "
                     f"(runs {', '.join(f'{v:.1f}' for v in r['lbmpy_mlups_runs'])}); coupled step / lbmpy = "
                     f"{r['ratio_to_lbmpy']:.2f}; paired by round {r['ratio_to_lbmpy_paired']:.2f} "
                     f"({', '.join(f'{v:.2f}' for v in r['ratio_to_lbmpy_rounds'])})")
    lines.append(f"  load average (1 min) before / after: {r['loadavg_before'][0]:.2f} / {r['loadavg_after'][0]:.2f} "
                 f"on {os.cpu_count()} cores")
    return "\n".join(lines)


def versus(scene, steps, sets=(), extra=(), repeats=9):
    """A: the scene with `sets`; B: with `extra` added.  Alternated one repetition each (A first in
    odd rounds, B first in even ones), after a warm-up of both; medians and the paired A / B ratio."""
    sims = []
    for add in ((), tuple(extra)):
        sim, _ = setup_run(load_scene(scene, list(sets) + list(add)))
        t0 = time.perf_counter()
        sim.step(5)
        sims.append((sim, time.perf_counter() - t0))
    ta, tb = [], []
    for i in range(repeats):
        order = (0, 1) if i % 2 == 0 else (1, 0)
        for k in order:
            t = time.perf_counter()
            _run_steps(sims[k][0], steps)
            (ta if k == 0 else tb).append((time.perf_counter() - t) / steps)
    ratio = [a / b for a, b in zip(ta, tb)]
    return {"scene": scene, "sets": list(sets), "extra": list(extra), "steps": steps, "repeats": repeats,
            "threads": numba.get_num_threads(), "warmup_s": [w for _, w in sims],
            "a_ms_per_step": 1e3 * float(np.median(ta)), "b_ms_per_step": 1e3 * float(np.median(tb)),
            "a_runs": [1e3 * t for t in ta], "b_runs": [1e3 * t for t in tb],
            "speedup_paired": float(np.median(ratio)), "loadavg": os.getloadavg()}


def versus_report(r):
    return (f"{r['scene']} ({', '.join(r['sets']) or 'scene settings'}), {r['threads']} threads, {r['steps']} steps "
            f"x {r['repeats']} alternated:\n  A {r['a_ms_per_step']:.3f} ms / step; B (+ {', '.join(r['extra'])}) "
            f"{r['b_ms_per_step']:.3f} ms / step; A / B paired median {r['speedup_paired']:.2f}\n"
            f"  A runs {', '.join(f'{v:.3f}' for v in r['a_runs'])}\n"
            f"  B runs {', '.join(f'{v:.3f}' for v in r['b_runs'])}\n"
            f"  load average (1 min) after {r['loadavg'][0]:.2f} on {os.cpu_count()} cores")


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.perf")
    p.add_argument("scene", nargs="?", default="fig2b")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--lbmpy", action="store_true", help="time a bare lbmpy kernel on the same box (extra 'bench')")
    p.add_argument("--python-step", action="store_true", help="also time the step from Python (sim.jitted = False)")
    p.add_argument("--rounds", type=int, default=3, help="with --lbmpy: lbmpy runs alternated with the timing")
    p.add_argument("--json", help="write the measurement to this file")
    p.add_argument("--versus", nargs="+", metavar="KEY=VALUE",
                   help="alternate the scene with and without these settings (a lever's paired speed-up)")
    p.add_argument("--caption-table", action="store_true",
                   help="SCENE is a comma-separated list: one markdown row per scene (its run's projected wall time)")
    a = p.parse_args(argv)
    if a.versus:
        res = versus(a.scene, a.steps, a.set, a.versus, max(a.repeats, 1))
        print(versus_report(res))
    elif a.caption_table:
        rows = [measure(s, a.steps, a.set, a.repeats, parts=False) for s in a.scene.split(",")]
        print(caption_table(rows))
        res = rows
    else:
        res = measure(a.scene, a.steps, a.set, a.repeats, a.python_step, a.lbmpy, a.rounds)
        print(report(res))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    return 0


def caption_table(rows):
    """Markdown: per scene its box, dt, steps of its own run, ms per step and the projected wall time."""
    lines = ["| scene | box | dt (s) | simulated min | steps | ms / step | wall min (projected) | threads |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {'x'.join(map(str, r['shape']))} | {r['dt']:.3g} | "
                     f"{r['caption_minutes']:.0f} | {r['caption_steps']} | {r['ms_per_step']:.3f} | "
                     f"{r['projected_caption_wall_min']:.1f} | {r['threads']} |")
    la = [r["loadavg_before"][0] for r in rows] + [r["loadavg_after"][0] for r in rows]
    lines.append(f"\nload average (1 min) {min(la):.2f}-{max(la):.2f} on {os.cpu_count()} cores")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())

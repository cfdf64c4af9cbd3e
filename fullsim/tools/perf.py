"""Wall time per simulated minute of a sheet scene and where it goes (LBM, ADR, IBM, chemistry).

python -m fullsim.tools.perf [SCENE] [--steps N] [--set KEY=VALUE ...]

Times N steps of the full coupled step, then the parts on their own with the same
arrays: the LBM stream+collide, the ADR update of every species (with its wall
reactions and buoyancy), and the sheet coupler's IBM (interpolate, forces, spread) and
node chemistry (timed inside the coupler).
"""
import argparse
import time

import numpy as np

from .. import adr
from ..scene import load_scene, setup_run


def measure(scene, steps, sets=()):
    sim, _ = setup_run(load_scene(scene, list(sets)))
    cp = sim.couplers[0]
    sim.step(5)                                          # compile / load caches
    for k in cp.timers:
        cp.timers[k] = 0.0
    t0 = time.perf_counter()
    sim.step(steps)
    total = time.perf_counter() - t0
    ibm, chem = cp.timers["ibm"], cp.timers["chemistry"]
    # LBM alone, same arrays
    t0 = time.perf_counter()
    for _ in range(steps):
        sim._step_fluid(sim._f, sim._f_new, sim.rho, sim.u, sim.body_force, sim.omega_plus, sim.omega_minus)
    lbm = time.perf_counter() - t0
    # ADR alone (every species)
    t0 = time.perf_counter()
    if sim.conc is not None:
        for _ in range(steps):
            for k, s in enumerate(sim.species_specs):
                adr.adr_update(sim.conc[k], sim._conc_new[k], sim.u, sim.source[k], s.D_lu,
                               s.advection == "upwind", sim._face_kinds[k], sim._face_values[k])
    adr_t = time.perf_counter() - t0
    sim_min = steps * sim.units.dt / 60.0
    per = lambda t: t / sim_min  # noqa: E731
    rest = total - ibm - chem - lbm - adr_t
    return {"scene": scene, "dt": sim.units.dt, "tau": sim.tau, "steps": steps, "cells": int(np.prod(sim.shape)),
            "species": list(sim.species), "nodes": int(cp.positions.shape[0]),
            "ms_per_step": 1e3 * total / steps, "wall_s_per_sim_min": per(total),
            "breakdown_s_per_sim_min": {"lbm": per(lbm), "adr": per(adr_t), "ibm": per(ibm),
                                        "sheet_chemistry": per(chem), "other": per(rest)},
            "mlups_lbm": np.prod(sim.shape) * steps / lbm / 1e6}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.perf")
    p.add_argument("scene", nargs="?", default="fig2b")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--set", action="append", default=[])
    a = p.parse_args(argv)
    r = measure(a.scene, a.steps, a.set)
    b = r["breakdown_s_per_sim_min"]
    print(f"{r['scene']}: dt = {r['dt']:.4g} s (tau = {r['tau']:.2f}), {r['cells']} cells, {r['nodes']} nodes, "
          f"species {r['species']}")
    print(f"  {r['ms_per_step']:.3f} ms per step, {r['wall_s_per_sim_min']:.3g} s wall per simulated minute")
    print("  breakdown (s wall per simulated minute): " + ", ".join(f"{k} {v:.3g}" for k, v in b.items()))
    print(f"  LBM alone {r['mlups_lbm']:.1f} MLUPS")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

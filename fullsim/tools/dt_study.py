"""Larger time step at the same physics: error against the paper's dt on a short run.

python -m fullsim.tools.dt_study [SCENE] [--seconds T] [--factors 1 5 10 20 40] [--out DIR]
                                 [--from RUN] [--species-every 1 2 5 10]

Runs SCENE for T simulated seconds with dt = factor x 1.67e-3 s (tau = 0.5 + 0.5 factor,
TRT) and compares with factor 1 (the paper's dt, tau = 1) at the same physical time:
  sheet:  RMS over nodes of (X(T) - X_1(T)) / RMS of the factor-1 displacement X_1(T) - X(0)
  flow:   |u - u_1| / |u_1| (L2 over the box, SI velocities)
  conc:   |dC - dC_1| / |dC_1| with dC = C(T) - C_init of every species (L2)
and the wall time per simulated minute of each run.  Prints a table and writes DIR/dt_study.json.

--species-every K1 K2 ... keeps one dt (a single --factors value) and varies domain.species_every
instead (the species updated every K steps by K dt): the errors are then against the first K (give 1).

--from RUN starts every run from RUN/checkpoint.npz instead of the scene's initial state (the sheet's
node positions and the concentrations as they are there, the fluid at rest): the error of the slow
growth of a fold in mid-run, which the settling transient of a run from t = 0 hides.  The flow is
creeping and its momentum diffusion time H^2/nu is ~2 s, so it is re-established from the
concentrations and the sheet long before T (starting from the checkpoint's own flow would carry
over whatever pressure field the checkpoint's buoyancy reference built up).  The table then
also gives the change of the centre and mean corner heights over T.
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import write_text_atomic

from ..scene import load_scene, setup_run

PAPER_DT = 1.67e-3


def load_seed(run_dir):
    """The state a seeded study starts from: RUN/checkpoint.npz and the dt it was written at."""
    run_dir = Path(run_dir)
    meta = json.loads((run_dir / "meta.json").read_text())
    d = np.load(run_dir / "checkpoint.npz")
    return {"dt": float(meta["units"]["dt"]), "conc": d["conc"],
            "positions": d["coupler0.positions"], "time_s": float(d["time_step"]) * float(meta["units"]["dt"])}


def apply_seed(sim, cp, seed):
    """Put the seed's sheet and concentrations into sim (built at its own dt), the fluid at rest.
    Positions are in dx and concentrations in SI: both independent of dt."""
    if seed["positions"].shape != cp.positions.shape:
        raise ValueError(f"--from: checkpoint sheet has {seed['positions'].shape[0]} nodes, scene has "
                         f"{cp.positions.shape[0]}")
    if seed["conc"].shape != sim.conc.shape:
        raise ValueError(f"--from: checkpoint concentrations {seed['conc'].shape}, scene {sim.conc.shape}")
    sim.set_equilibrium()
    sim.conc[:] = seed["conc"]
    cp.positions[:] = seed["positions"]


def run_one(scene, factor, seconds, sets=(), seed=None, every=1):
    dt = PAPER_DT * factor
    cfg = load_scene(scene, [f"domain.dt={dt!r}", f"domain.species_every={int(every)}", *sets])
    sim, _ = setup_run(cfg)
    cp = sim.couplers[0]
    if seed is not None:
        apply_seed(sim, cp, seed)
    x0 = cp.positions.copy()
    h0 = cp.heights()
    n = int(round(seconds / dt))
    sim.step(1)
    t0 = time.perf_counter()
    try:
        sim.step(n - 1)
    except (ZeroDivisionError, FloatingPointError, ValueError) as e:   # node left the box / blew up
        return {"factor": factor, "every": every, "dt": dt, "tau": sim.tau, "steps": n,
                "failed": f"step {sim.time_step}: {e!r}"}
    wall = time.perf_counter() - t0
    u_si = sim.units.velocity_si(sim.u.astype(float))
    dC = sim.conc - np.array([s.C_init for s in sim.species_specs]).reshape(-1, 1, 1, 1)
    h1 = cp.heights()
    return {"factor": factor, "every": every, "dt": dt, "tau": sim.tau, "steps": n, "x0": x0,
            "x": cp.positions.copy(),
            "d_centre": float(h1[0] - h0[0]), "d_corners": float(np.mean(h1[1]) - np.mean(h0[1])),
            "u": u_si, "dC": dC, "wall_per_sim_min": wall / ((n - 1) * dt / 60.0),
            "umax_um_s": float(np.sqrt((u_si ** 2).sum(0)).max() * 1e6)}


def compare(ref, r):
    disp = ref["x"] - ref["x0"]
    e_sheet = np.sqrt(((r["x"] - ref["x"]) ** 2).sum(1).mean()) / np.sqrt((disp ** 2).sum(1).mean())
    e_u = np.linalg.norm(r["u"] - ref["u"]) / np.linalg.norm(ref["u"])
    e_c = np.linalg.norm(r["dC"] - ref["dC"]) / np.linalg.norm(ref["dC"])
    return {"sheet_error": float(e_sheet), "flow_error": float(e_u), "conc_error": float(e_c)}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.dt_study")
    p.add_argument("scene", nargs="?", default="fig2b")
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--factors", type=float, nargs="+", default=[1, 5, 10, 20, 40])
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--out", default=None)
    p.add_argument("--from", dest="seed", default=None, metavar="RUN",
                   help="start every run from RUN/checkpoint.npz (a run of the same scene)")
    p.add_argument("--species-every", type=int, nargs="+", default=None, metavar="K",
                   help="one dt (a single --factors value), domain.species_every = each K; errors against the first")
    a = p.parse_args(argv)
    if a.species_every is not None:
        if len(a.factors) != 1:
            p.error("--species-every needs a single --factors value (the dt of every run)")
        if min(a.species_every) < 1:
            p.error(f"--species-every {a.species_every}: each K must be an integer >= 1")
        cases = [(a.factors[0], k) for k in a.species_every]
    else:
        cases = [(f, 1) for f in a.factors]
    seed = load_seed(a.seed) if a.seed else None
    if seed is not None:
        print(f"seeded from {a.seed}/checkpoint.npz at t = {seed['time_s'] / 60:.2f} min (written at dt = "
              f"{seed['dt']:.4g} s)")
    runs = [run_one(a.scene, f, a.seconds, a.set, seed, every) for f, every in cases]
    ref = runs[0]
    rows = []
    print(f"{a.scene}: T = {a.seconds} s; errors relative to dt = {ref['dt']:.4g} s, species every {ref['every']} "
          f"(RMS sheet displacement {np.sqrt(((ref['x'] - ref['x0']) ** 2).sum(1).mean()):.3g} dx, "
          f"max |u| {ref['umax_um_s']:.3g} um/s)")
    print(f"{'factor':>6} {'every':>5} {'dt (s)':>9} {'tau':>6} {'steps':>7} {'sheet':>9} {'flow':>9} {'conc':>9} "
          f"{'wall s/sim min':>14} {'d centre':>9} {'d corners':>9}")
    for r in runs:
        if "failed" in r:
            rows.append(r)
            print(f"{r['factor']:6g} {r['every']:5d} {r['dt']:9.4g} {r['tau']:6.2f} {r['steps']:7d}   "
                  f"unstable: {r['failed']}")
            continue
        c = compare(ref, r)
        row = {k: r[k] for k in ("factor", "every", "dt", "tau", "steps", "wall_per_sim_min", "umax_um_s",
                                 "d_centre", "d_corners")} | c
        rows.append(row)
        print(f"{r['factor']:6g} {r['every']:5d} {r['dt']:9.4g} {r['tau']:6.2f} {r['steps']:7d} "
              f"{c['sheet_error']:9.2e} {c['flow_error']:9.2e} {c['conc_error']:9.2e} {r['wall_per_sim_min']:14.3g} "
              f"{r['d_centre']:9.4f} {r['d_corners']:9.4f}")
    if a.out:
        Path(a.out).mkdir(parents=True, exist_ok=True)
        write_text_atomic(Path(a.out) / "dt_study.json",
                          dumps({"scene": a.scene, "seconds": a.seconds, "seed": a.seed, "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

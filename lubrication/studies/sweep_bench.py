"""Throughput of ``python -m lubrication sweep``: runs per second on 1 and 2 Dask workers.

``python -m lubrication.studies.sweep_bench [--side 16] [--workers 1,2] [--out DIR]``

The points: the work-precision study's "long" case (lubrication.studies.bench: fig6 to
t~ = 1, outputs 0.25, 0.5, 0.75, 1) on a side x side grid of Ra x cini_over_C0 in
lin:0.9:1.1 (16 x 16 = 256 points by default; every point completes).  For each worker
count: a fresh LocalCluster (processes, one thread each), the workers warmed (Numba
kernels, scikit-sundae, scipy.signal), then the whole sweep through the same code as the
command line, results files and all.  Runs per second = points / wall seconds from the
first submit to the last row written (cluster start and warm-up excluded, reported apart).
Also a plain loop in this process over the same points (no Dask) for the per-point cost.
Parallel efficiency = rate(N workers) / (N x rate(1 worker)).  The machine's other load
counts: the numbers are what this machine gave at the time, written to DIR/bench.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

LONG = ["t_end=1.0", "outputs=[0.25,0.5,0.75,1.0]"]


def grids(side: int) -> list[str]:
    return [f"Ra=lin:0.9:1.1:{side}", f"cini_over_C0=lin:0.9:1.1:{side}"]


def serial(side: int, limit: int | None = None) -> dict:
    """The same points in a plain loop in this process (solve + write, as a worker does)."""
    from chemomorph import sweep as engine

    from .. import sweeps as S

    S.warm()
    pts = engine.expand([engine.parse_grid(g) for g in grids(side)])[:limit]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        rows = [S._one("fig6", dict(id=str(k), sets=LONG + engine.assignments(p),
                                    run_dir=str(Path(tmp) / str(k)))) for k, p in enumerate(pts)]
        wall = time.perf_counter() - t0
    solve = sum(float(r["solve_seconds"]) for r in rows)
    return dict(points=len(rows), wall_s=wall, runs_per_s=len(rows) / wall,
                mean_solve_s=solve / len(rows), mean_point_s=wall / len(rows))


def on_cluster(side: int, workers: int, batch: int | None = None) -> dict:
    from .. import sweeps as S

    tmp = Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    try:
        t0 = time.perf_counter()
        res = S.sweep("fig6", grids(side), LONG, out=tmp, workers=workers, batch=batch,
                      progress=False, plots=False, log=lambda *a: None)
        total = time.perf_counter() - t0
        rows = list(res.results.rows.values())
        solve = sum(float(r["solve_seconds"]) for r in rows if r.get("solve_seconds"))
        statuses = sorted({r["status"] for r in rows})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dict(workers=workers, points=res.n_run, run_s=res.run_seconds,
                runs_per_s=res.n_run / res.run_seconds, warm_s=res.warm_seconds,
                total_s=total, mean_solve_s=solve / max(len(rows), 1), statuses=statuses)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubrication.studies.sweep_bench",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--side", type=int, default=16, help="grid side (points = side^2; default 16)")
    ap.add_argument("--workers", default="1,2", help="worker counts, comma separated")
    ap.add_argument("--batch", type=int, default=None, help="points per task (default: auto)")
    ap.add_argument("--no-serial", action="store_true", help="skip the in-process loop")
    ap.add_argument("--out", type=Path, default=Path("out/sweep_bench"))
    a = ap.parse_args(argv)
    out = dict(points=a.side ** 2, scene="fig6 " + " ".join(LONG), grids=grids(a.side),
               cpu_count=os.cpu_count(), load_average_start=os.getloadavg())
    if not a.no_serial:
        out["serial"] = serial(a.side)
        s = out["serial"]
        print(f"in-process loop: {s['runs_per_s']:.2f} runs/s ({s['mean_point_s'] * 1e3:.0f} ms a "
              f"point, {s['mean_solve_s'] * 1e3:.0f} ms of it solve)")
    out["cluster"] = []
    for w in (int(x) for x in a.workers.split(",")):
        r = on_cluster(a.side, w, a.batch)
        out["cluster"].append(r)
        print(f"{w} worker(s): {r['runs_per_s']:.2f} runs/s ({r['points']} points in "
              f"{r['run_s']:.1f} s; warm-up {r['warm_s']:.1f} s; status {r['statuses']})")
    base = next((r for r in out["cluster"] if r["workers"] == 1), None)
    if base:
        for r in out["cluster"]:
            r["efficiency"] = r["runs_per_s"] / (r["workers"] * base["runs_per_s"])
            if r["workers"] > 1:
                print(f"parallel efficiency on {r['workers']} workers: {100 * r['efficiency']:.0f} %")
    out["load_average_end"] = os.getloadavg()
    print(f"load average (1, 5, 15 min) at the start {out['load_average_start']}, "
          f"at the end {out['load_average_end']} on {os.cpu_count()} cores")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "bench.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Work-precision study: error against run time, methods side by side in one run.

``python -m lubrication bench [--quick] [--out DIR]`` writes

* ``DIR/points.csv``: every (case, method, grid, tolerance) point: time-integration error of
  h~ - 1 (relative to its amplitude) and of c~ (relative to its maximum) at the output
  times, median solve seconds over the repeats, the spread, and the solver counters;
* ``DIR/spatial.csv``: the grid sequence of each case with the observed order and the
  Richardson estimate of the spatial error;
* ``DIR/work_precision.png``: log-log error vs seconds, one curve per method and case;
* ``DIR/summary.md``: the fastest method at each error level and the speed-up ratios.

Time-integration error: against the same grid at a tolerance near round-off (CVODE,
rtol 1e-11).  Spatial error: Richardson on grids N, 2N, 4N at that tolerance.  Run time:
``solve_seconds`` (the integration alone), median of ``repeats`` runs after one warm-up
run; the Numba compile (or cache-load) time is reported separately.
"""

from __future__ import annotations

import csv
import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import SheetModel
from ..options import SolverOptions
from ..scene import load_scene
from ..solvers import compile_kernels, solve
from .pypde_model import solve_pypde

__all__ = ["main", "run_bench"]


@dataclass(frozen=True)
class Case:
    name: str
    model: SheetModel
    n_chamber: int
    times: tuple


def cases() -> list[Case]:
    f6, f8 = load_scene("fig6"), load_scene("fig8")
    return [Case("fig6", f6.runs[0][1], f6.n_chamber, f6.times),
            Case("fig8", f8.runs[0][1], f8.n_chamber, f8.times),
            Case("long", f6.runs[0][1], f6.n_chamber, (0.25, 0.5, 0.75, 1.0))]


METHODS = {
    "cvode-band": dict(method="cvode", linsolver="band"),
    "cvode-sparse": dict(method="cvode", linsolver="sparse"),
    "ida-band": dict(method="ida", linsolver="band"),
    "scipy-bdf": dict(method="scipy-bdf"),
    "scipy-radau": dict(method="scipy-radau"),
    "py-pde-bdf": dict(method="py-pde"),
    "cvode-plain": dict(method="cvode-plain", linsolver="sparse"),
}


OURS = ("cvode-band", "cvode-sparse", "ida-band")


def _run(case: Case, method: str, n_chamber: int, rtol: float):
    atol = rtol * 1e-3
    spec = METHODS[method]
    if spec["method"] == "py-pde":
        return solve_pypde(case.model, n_chamber, case.times, rtol=rtol, atol=atol)
    opts = SolverOptions(method=spec["method"], linsolver=spec.get("linsolver", "band"),
                         rtol=rtol, atol=atol)
    return solve(case.model, n_chamber, case.times, opts)


def _errors(sol, ref) -> tuple[float, float]:
    if sol.t.size != ref.t.size or not sol.success:
        return math.nan, math.nan
    eh = np.abs(sol.h[1:] - ref.h[1:]).max() / np.abs(ref.h[1:] - 1).max()
    ec = np.abs(sol.c[1:] - ref.c[1:]).max() / np.abs(ref.c[1:]).max()
    return float(eh), float(ec)


def _reference(case: Case, n_chamber: int):
    for rtol in (1e-11, 1e-10, 1e-9):
        ref = solve(case.model, n_chamber, case.times, SolverOptions(rtol=rtol, atol=rtol * 1e-4))
        if ref.success:
            return ref, rtol
    raise RuntimeError(f"no reference solution for {case.name} on {n_chamber} cells: {ref.message}")


def _timed(case, method, n, rtol, repeats, budget):
    sols = [_run(case, method, n, rtol)]                 # warm-up (not timed)
    if sols[0].stats["solve_seconds"] * repeats > budget:
        return sols[0], [sols[0].stats["solve_seconds"]], True
    times = []
    for _ in range(repeats):
        s = _run(case, method, n, rtol)
        times.append(s.stats["solve_seconds"])
    return s, times, False


def run_bench(out: Path, quick: bool = False, repeats: int = 5, log=print) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    compile_seconds = compile_kernels()
    # quick (a smoke run, under a minute): the two paper cases, our three solvers and scipy's BDF as the
    # baseline, two tolerances, two repeats, three grids for the observed order
    tols = [1e-4, 1e-7] if quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
    budget = 2.0 if quick else 60.0      # seconds for the repeats of one point
    repeats = min(repeats, 2) if quick else repeats
    methods = (*OURS, "scipy-bdf") if quick else tuple(METHODS)
    points, spatial = [], []
    for case in cases()[:2] if quick else cases():
        ref, ref_rtol = _reference(case, case.n_chamber)
        log(f"[{case.name}] reference: n_chamber {case.n_chamber}, rtol {ref_rtol:g}")
        for method in methods:
            for rtol in tols:
                sol, times, single = _timed(case, method, case.n_chamber, rtol, repeats, budget)
                eh, ec = _errors(sol, ref)
                rec = dict(case=case.name, method=method, n_chamber=case.n_chamber, rtol=rtol,
                           err_h=eh, err_c=ec, err=max(eh, ec),
                           seconds=statistics.median(times), seconds_min=min(times),
                           seconds_max=max(times), repeats=len(times), status=sol.status,
                           nfev=sol.stats.get("nfev"), njev=sol.stats.get("njev"),
                           steps=sol.stats.get("steps"))
                points.append(rec)
                log(f"  {method:13s} rtol {rtol:7.0e}: err_h {eh:9.2e} err_c {ec:9.2e} "
                    f"{rec['seconds']:9.4f} s ({len(times)} runs{', over budget: 1 run' if single else ''})")
                if single and rtol < 1e-5:
                    break      # tighter tolerances only cost more
        spatial.extend(_spatial(case, ref_rtol, log, quick))
    _write(out, points, spatial, compile_seconds)
    return dict(points=points, spatial=spatial, compile_seconds=compile_seconds)


def _spatial(case: Case, rtol: float, log, quick: bool = False) -> list[dict]:
    grids = [case.n_chamber // 2, case.n_chamber, 2 * case.n_chamber] + ([] if quick else [4 * case.n_chamber])
    grids = [g for g in grids if _aligned(case.model, g)]
    sols = {}
    for g in grids:
        t0 = time.perf_counter()
        sols[g] = solve(case.model, g, case.times, SolverOptions(rtol=rtol, atol=rtol * 1e-4))
        sols[g].stats["wall"] = time.perf_counter() - t0

    def coarsen(a):
        return 0.5 * (a[..., 0::2] + a[..., 1::2])

    diffs = {}
    for a, b in zip(grids, grids[1:]):
        if sols[a].success and sols[b].success:
            amp = np.abs(sols[b].h[1:] - 1).max()
            diffs[a] = np.abs(sols[a].h[1:] - coarsen(sols[b].h[1:])).max() / amp
    rows = []
    for a, b in zip(grids, grids[1:]):
        if a in diffs and b in diffs:
            p = math.log2(diffs[a] / diffs[b])
            est = diffs[a] / (1 - 2.0**-p) if p > 0 else math.nan
            rows.append(dict(case=case.name, n_chamber=a, observed_order=p,
                             richardson_error_h=est, seconds=sols[a].stats["solve_seconds"]))
            log(f"  spatial: n_chamber {a}: observed order {p:.2f}, error(h) ~ {est:.2e}")
    return rows


def _aligned(model, n):
    return all(abs(v * n - round(v * n)) < 1e-9 * n for v in (model.sheet_start, model.sheet_end))


def _fastest(points, case, level):
    best = {}
    for p in points:
        if p["case"] == case and p["err"] <= level and p["status"] == "completed" and \
                (p["method"] not in best or p["seconds"] < best[p["method"]]):
            best[p["method"]] = p["seconds"]
    return best


def _write(out: Path, points, spatial, compile_seconds):
    with open(out / "points.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(points[0]))
        w.writeheader()
        w.writerows(points)
    if spatial:
        with open(out / "spatial.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(spatial[0]))
            w.writeheader()
            w.writerows(spatial)
    _plot(out / "work_precision.png", points)
    lines = ["# Work-precision summary", "",
             f"Numba compile/cache-load time (excluded from the timings): {compile_seconds:.2f} s.",
             "Time: median solve seconds of the repeats after a warm-up. Error: max over the "
             "output times of |h - h_ref| / max|h_ref - 1| and |c - c_ref| / max|c_ref| "
             "(the larger of the two), against the same grid at rtol 1e-11.", ""]
    for case in sorted({p["case"] for p in points}, key=[p["case"] for p in points].index):
        lines += [f"## {case}", "", "Ratios: the cheapest run of each method whose error is at or "
                  "below the level, over the cheapest of ours (cvode-band, cvode-sparse, ida-band).", "",
                  "| error level | fastest | seconds | ours | scipy-bdf / ours | "
                  "scipy-radau / ours | cvode-plain / ours | py-pde / ours |",
                  "|---|---|---|---|---|---|---|---|"]
        for level in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
            best = _fastest(points, case, level)
            if not best:
                continue
            name = min(best, key=best.get)
            mine = [m for m in OURS if m in best]
            ours = min(mine, key=best.get) if mine else None

            def ratio(m, best=best, ours=ours):
                return f"{best[m] / best[ours]:.1f}" if ours and m in best else "n/a"
            lines.append(f"| {level:.0e} | {name} | {best[name]:.4f} | {ours or 'n/a'} | "
                         f"{ratio('scipy-bdf')} | {ratio('scipy-radau')} | {ratio('cvode-plain')} | "
                         f"{ratio('py-pde-bdf')} |")
        lines.append("")
    if spatial:
        lines += ["## Spatial error (Richardson, CVODE at the reference tolerance)", "",
                  "| case | n_chamber | observed order | error(h) estimate | seconds |",
                  "|---|---|---|---|---|"]
        for r in spatial:
            lines.append(f"| {r['case']} | {r['n_chamber']} | {r['observed_order']:.2f} | "
                         f"{r['richardson_error_h']:.2e} | {r['seconds']:.4f} |")
    (out / "summary.md").write_text("\n".join(lines) + "\n")


def _plot(path: Path, points):
    from matplotlib.figure import Figure

    cases_ = list(dict.fromkeys(p["case"] for p in points))
    fig = Figure(figsize=(4.2 * len(cases_), 4.0), layout="constrained")
    axes = fig.subplots(1, len(cases_), squeeze=False)[0]
    for ax, case in zip(axes, cases_):
        for method in METHODS:
            pts = [p for p in points if p["case"] == case and p["method"] == method
                   and np.isfinite(p["err"]) and p["err"] > 0]
            if pts:
                ax.loglog([p["seconds"] for p in pts], [p["err"] for p in pts], "o-",
                          label=method, ms=4)
        ax.set_title(case)
        ax.set_xlabel("solve seconds (median)")
        ax.set_ylabel("relative error at the output times")
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)


def main(out: Path, quick: bool = False) -> int:
    from .plate_bench import run_plate_bench

    run_bench(out, quick=quick)
    run_plate_bench(out, quick=quick)   # the 2D solver: plate_bench.csv, .md, .png
    print((out / "summary.md").read_text())
    return 0

"""Work-precision of the plate solver (2D lubrication on IDA): error against run time.

    python -m lubrication.studies.plate_bench [--quick] [--out DIR]     (also part of ``lubrication bench``)

Case: fig2b-2d (Fig 2b's catalase centre) at t~ = 0.004.

* Grids n = 32, 64, 128 cells per chamber length at rtol 1e-8, with the default block-preconditioned
  GMRES and with the direct LU of the coupled Jacobian (linsolver "sparse"): the error of each against the finest,
  its cells averaged onto the coarser grid (the grids nest: the sheet's edges are on faces of all
  three), and the observed order from the three.
* Tolerances rtol = 1e-4, 1e-6, 1e-8 on n = 64: the error against rtol = 1e-10 on the same grid.

Errors: max |h~ - h~_ref| / max |h~_ref - 1| on the sheet, max |c~ - c~_ref| / max |c~_ref| on the chamber.
Each time is the median of ``repeats`` solves (after one untimed solve).  DIR/plate_bench.csv, .md, .png.
"""
from __future__ import annotations

import argparse
import csv
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

__all__ = ["run_plate_bench", "main"]


def _coarsen(a, k):
    """Mean over k x k blocks of the last two axes."""
    *lead, nx, ny = a.shape
    return a.reshape(*lead, nx // k, k, ny // k, k).mean(axis=(-3, -1))


def _solve(model, n, t, rtol, linsolver="gmres"):
    from lubrication.options import SolverOptions
    from lubrication.plate_solver import solve_plate

    opts = SolverOptions(method="ida", linsolver=linsolver, rtol=rtol, atol=rtol * 1e-3)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Custom sparse Jacobian")
        sol = solve_plate(model, n, [t], opts)
    if not sol.success:
        raise RuntimeError(f"plate bench: n = {n}, rtol = {rtol:g} did not complete: {sol.message}")
    return sol


def _timed(model, n, t, rtol, repeats, linsolver="gmres"):
    _solve(model, n, t, rtol, linsolver)   # imports, first SuperLU set-up
    sols, secs = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sols.append(_solve(model, n, t, rtol, linsolver))
        secs.append(time.perf_counter() - t0)
    return sols[-1], statistics.median(secs), secs


def _errors(sol, ref, k=1):
    h_ref, c_ref = _coarsen(ref.h[-1], k), _coarsen(ref.c[-1], k)
    eh = np.abs(sol.h[-1] - h_ref).max() / np.abs(h_ref - 1).max()
    ec = np.abs(sol.c[-1] - c_ref).max() / np.abs(c_ref).max()
    return float(eh), float(ec)


def run_plate_bench(out: Path, quick: bool = False, repeats: int = 3, log=print) -> list[dict]:
    from lubrication.scene import load_scene

    model = load_scene("fig2b-2d").runs[0][1]
    t = 0.004
    grids = (32,) if quick else (32, 64, 128)
    repeats = 1 if quick else repeats
    rows = []
    sols = {}
    for n in grids:
        for lin in ("gmres", "sparse"):
            sol, med, _ = _timed(model, n, t, 1e-8, 1 if n >= 128 else repeats, lin)
            if lin == "gmres":
                sols[n] = sol
            rows.append(dict(study="grid" if lin == "gmres" else "grid, direct LU", n=n, rtol=1e-8,
                             n_state=sol.stats["n_state"], steps=sol.stats["steps"], njev=sol.stats["njev"],
                             seconds=med))
            log(f"  plate n = {n} ({lin}): {med:.3g} s ({sol.stats['n_state']} unknowns, {sol.stats['steps']} steps)")
    finest = grids[-1]
    for r in rows:
        r["err_h"], r["err_c"] = _errors(sols[r["n"]], sols[finest], finest // r["n"]) \
            if r["n"] != finest and r["study"] == "grid" else (float("nan"), float("nan"))
    if len(grids) == 3:
        a, b = _errors(sols[grids[0]], sols[grids[1]], 2), _errors(sols[grids[1]], sols[grids[2]], 2)
        for r in rows:
            r["order_h"], r["order_c"] = np.log2(a[0] / b[0]), np.log2(a[1] / b[1])
    n = 64 if not quick else 32
    ref = _solve(model, n, t, 1e-10)
    for rtol in (1e-4, 1e-8) if quick else (1e-4, 1e-6, 1e-8):
        sol, med, _ = _timed(model, n, t, rtol, repeats)
        eh, ec = _errors(sol, ref)
        rows.append(dict(study="rtol", n=n, rtol=rtol, n_state=sol.stats["n_state"], steps=sol.stats["steps"],
                         njev=sol.stats["njev"], seconds=med, err_h=eh, err_c=ec))
        log(f"  plate rtol = {rtol:g} on n = {n}: {med:.3g} s, error h {eh:.2e}, c {ec:.2e}")
    out.mkdir(parents=True, exist_ok=True)
    _write(out, rows)
    return rows


def _write(out, rows):
    cols = ["study", "n", "rtol", "n_state", "steps", "njev", "seconds", "err_h", "err_c", "order_h", "order_c"]
    with open(out / "plate_bench.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})
    fmt = lambda v: "" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.3g}"   # noqa: E731
    lines = ["# Plate solver: error against run time (fig2b-2d, t~ = 0.004)", "",
             "| study | n | rtol | unknowns | steps | Jacobians | seconds | error h~ | error c~ |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['study']} | {r['n']} | {r['rtol']:g} | {r['n_state']} | {r['steps']} | {r['njev']} | "
                     f"{r['seconds']:.3g} | {fmt(r.get('err_h'))} | {fmt(r.get('err_c'))} |")
    g = [r for r in rows if "order_h" in r]
    if g:
        lines += ["", f"Observed order in the grid (three grids): h~ {g[0]['order_h']:.2f}, c~ {g[0]['order_c']:.2f}."]
    (out / "plate_bench.md").write_text("\n".join(lines) + "\n")
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    for study, mark in (("grid", "o-"), ("rtol", "s--")):
        rs = [r for r in rows if r["study"] == study and np.isfinite(r.get("err_h", np.nan))]
        if rs:
            ax.loglog([r["seconds"] for r in rs], [r["err_h"] for r in rs], mark, label=f"{study} (h~)")
            for r in rs:
                ax.annotate(f"n={r['n']}" if study == "grid" else f"{r['rtol']:g}", (r["seconds"], r["err_h"]),
                            fontsize=7)
    ax.set_xlabel("solve time (s)")
    ax.set_ylabel("relative error")
    ax.set_title("plate solver, fig2b-2d at t~ = 0.004", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "plate_bench.png", dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubrication.studies.plate_bench", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("out/bench"))
    a = ap.parse_args(argv)
    run_plate_bench(a.out, quick=a.quick)
    print(f"wrote {a.out}/plate_bench.csv, .md, .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

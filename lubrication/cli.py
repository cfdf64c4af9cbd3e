"""Command line: ``python -m lubrication {run, params, bench, stability}``."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from dataclasses import asdict
from importlib import metadata
from pathlib import Path

import numpy as np

__all__ = ["main", "run_scene", "write_solution"]


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for pkg in ("numpy", "scipy", "numba", "scikit-sundae", "py-pde", "matplotlib", "chemomorph"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return o


def write_solution(sol, model, scene, out: Path, flow=None) -> None:
    """DIR/solution.npz (t, x, h, xc, c [+ flow]), DIR/meta.json, and the PNG panels."""
    from .plotting import plot_flow, plot_profiles

    out.mkdir(parents=True, exist_ok=True)
    arrays = sol.arrays()
    if flow is not None:
        arrays.update(flow.arrays())
    np.savez(out / "solution.npz", **arrays)
    meta = dict(scene=scene.name, description=scene.description, status=sol.status,
                message=sol.message, method=sol.method,
                event=asdict(sol.event) if sol.event else None,
                solve_seconds=sol.stats["solve_seconds"], stats=sol.stats,
                model=asdict(model), n_chamber=scene.n_chamber, times=list(scene.times),
                solver=asdict(scene.solver), config=scene.config, versions=_versions(),
                sign_convention="eqn (24) with +Q (depletion grows where the enzyme works)")
    (out / "meta.json").write_text(json.dumps(_jsonable(meta), indent=2))
    plot_profiles(sol, out / "profiles.png", title=scene.name)
    if flow is not None:
        plot_flow(flow, model.h0_over_H, out / "flow.png",
                  title=f"{scene.name}: flow at t~ = {sol.t[-1]:.4g}")


def run_scene(scene, out: Path | None, progress: bool = True) -> list:
    """Run every model of a scene; write results under ``out`` when given."""
    from .discretisation import Discretisation
    from .flow import reconstruct_flow
    from .plotting import plot_sweep
    from .solvers import solve

    results = []
    for label, model in scene.runs:
        Discretisation(model, scene.n_chamber)   # geometry errors before any work
    for label, model in scene.runs:
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=scene.times[-1], desc=f"{scene.name} {label}", unit="t~", mininterval=0.5,
                       bar_format="{l_bar}{bar}| t~ {n:.4g}/{total:.4g} [{elapsed}<{remaining}]",
                       file=sys.stderr)

            def tick(t, bar=bar):
                bar.update(t - bar.n)   # update() honours tqdm's refresh interval
        sol = solve(model, scene.n_chamber, scene.times, scene.solver,
                    progress=tick if bar else None)
        if bar:
            bar.close()
        flow = None
        if scene.flow:
            disc = Discretisation(model, scene.n_chamber)
            flow = reconstruct_flow(disc, sol.h[-1], sol.c[-1])
        print(sol.summary())
        if out is not None:
            target = out if len(scene.runs) == 1 else out / label
            write_solution(sol, model, scene, target, flow)
        results.append((label, sol))
    if out is not None and len(scene.runs) > 1:
        plot_sweep(results, out / "sweep.png", title=scene.name)
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubrication",
                                 description="Lubrication model of a chemically driven sheet")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a scene (built-in name or TOML path)")
    r.add_argument("scene")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    r.add_argument("--out", type=Path, default=None)
    r.add_argument("--no-progress", action="store_true")
    p = sub.add_parser("params", help="print Table 4 (dimensionless numbers per time scale)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="physical parameter in SI units, e.g. h0=0.1e-3")
    b = sub.add_parser("bench", help="work-precision study (error against run time)")
    b.add_argument("--quick", action="store_true")
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    s = sub.add_parser("stability", help="stiff and extreme cases suite")
    s.add_argument("--out", type=Path, default=Path("out/stability"))
    s.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)

    try:
        if args.cmd == "run":
            from .scene import load_scene
            scene = load_scene(args.scene, args.set)
            results = run_scene(scene, args.out, progress=not args.no_progress)
            return 3 if any(s.status == "failed" for _, s in results) else 0
        if args.cmd == "params":
            from .params import PhysicalParameters, table4
            from .scene import parse_assignment
            kw = dict(parse_assignment(a) for a in args.set)
            print(table4(PhysicalParameters(**kw)))
            return 0
        if args.cmd == "bench":
            from .studies.bench import main as bench_main
            return bench_main(args.out, quick=args.quick)
        if args.cmd == "stability":
            from .studies.stability import main as stability_main
            return stability_main(args.out, quick=args.quick)
    except (ValueError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 1

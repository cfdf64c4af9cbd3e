"""Command line: ``python -m lubrication {run, sweep, params, bench, stability}``."""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, fields
from pathlib import Path

from chemomorph.config import dumps
from chemomorph.io import savez_atomic, write_text_atomic
from chemomorph.provenance import versions
from chemomorph.trackers import ProgressTracker

__all__ = ["main", "run_scene", "write_solution", "write_plate_solution"]


def _versions() -> dict:
    return versions(("numpy", "scipy", "numba", "scikit-sundae", "py-pde", "matplotlib", "chemomorph"))


def write_solution(sol, model, scene, out: Path, flow=None, plots: bool = True, netcdf: bool = False) -> None:
    """DIR/solution.npz (t, x, h, xc, c [+ flow]), DIR/meta.json, (``plots``) the PNG panels, and
    (``netcdf``) DIR/solution.nc beside the npz: Solution.to_xarray with the model and solver."""
    out.mkdir(parents=True, exist_ok=True)
    arrays = sol.arrays()
    if flow is not None:
        arrays.update(flow.arrays())
    savez_atomic(out / "solution.npz", **arrays)
    meta = dict(scene=scene.name, description=scene.description, status=sol.status,
                message=sol.message, method=sol.method,
                event=asdict(sol.event) if sol.event else None,
                solve_seconds=sol.stats["solve_seconds"], stats=sol.stats,
                model=asdict(model), n_chamber=scene.n_chamber, times=list(scene.times),
                solver=asdict(scene.solver), config=scene.config, versions=_versions(),
                sign_convention="eqn (24) with +Q (depletion grows where the enzyme works)")
    write_text_atomic(out / "meta.json", dumps(meta))
    if netcdf:
        sol.to_netcdf(out / "solution.nc", model=model, solver=scene.solver, scene=scene.name,
                      n_chamber=scene.n_chamber)
    if not plots:
        return
    from .plotting import plot_flow, plot_profiles
    plot_profiles(sol, out / "profiles.png", title=scene.name)
    if flow is not None:
        plot_flow(flow, model.h0_over_H, out / "flow.png",
                  title=f"{scene.name}: flow at t~ = {sol.t[-1]:.4g}")


def write_plate_solution(sol, model, scene, out: Path, plots: bool = True, netcdf: bool = False) -> None:
    """A plate run: DIR/solution.npz (t, x, y, h, xc, yc, c, P), DIR/meta.json, (``netcdf``) DIR/solution.nc,
    (``plots``) DIR/maps.png."""
    out.mkdir(parents=True, exist_ok=True)
    savez_atomic(out / "solution.npz", **sol.arrays())
    meta = dict(scene=scene.name, description=scene.description, kind="plate", status=sol.status,
                message=sol.message, method=sol.method, event=asdict(sol.event) if sol.event else None,
                solve_seconds=sol.stats["solve_seconds"], stats=sol.stats, model=asdict(model), n=scene.n,
                times=list(scene.times), solver=asdict(scene.solver), config=scene.config, versions=_versions(),
                sign_convention="eqn (24) with +Q (depletion grows where the enzyme works)")
    if "layout" in scene.config:   # the sheet in the 3D words, on the layout scene's nodes (lubrication.plate_shape)
        from .plate_shape import shape_of
        meta["shape_3d_words"] = {f"{t:g}": shape_of(sol, scene.config["layout"], k)["label"]
                                  for k, t in enumerate(sol.t)}
        if scene.config.get("inputs") == "3d":   # the physical times of the outputs
            tau = scene.physical.time_scale(scene.config.get("time_scale", "Ra"))
            meta["t_minutes"] = [float(t * tau / 60.0) for t in sol.t]
    write_text_atomic(out / "meta.json", dumps(meta))
    if netcdf:
        sol.to_netcdf(out / "solution.nc", model=model, scene=scene.name, n=scene.n)
    if plots:
        from .plotting import plot_plate
        plot_plate(sol, out / "maps.png", title=scene.name)


def run_plate_scene(scene, out: Path | None, progress: bool = True, netcdf: bool = False) -> list:
    from .plate_discretisation import PlateDiscretisation
    from .plate_solver import solve_plate

    (label, model), = scene.runs
    PlateDiscretisation(model, scene.n)   # geometry errors before any work
    trackers = [ProgressTracker(scene.times[-1], desc=scene.name, unit="t~",
                                bar_format="{l_bar}{bar}| t~ {n:.4g}/{total:.4g} [{elapsed}<{remaining}]")
                ] if progress else []
    sol = solve_plate(model, scene.n, scene.times, scene.solver, trackers=trackers)
    print(sol.summary())
    if out is not None:
        write_plate_solution(sol, model, scene, out, netcdf=netcdf)
    return [(label, sol)]


def run_scene(scene, out: Path | None, progress: bool = True, netcdf: bool = False) -> list:
    """Run every model of a scene; write results under ``out`` when given."""
    from .plate_scene import PlateScene

    if isinstance(scene, PlateScene):
        return run_plate_scene(scene, out, progress, netcdf)
    from .discretisation import Discretisation
    from .flow import reconstruct_flow
    from .plotting import plot_sweep
    from .solvers import solve

    results = []
    for _, model in scene.runs:
        Discretisation(model, scene.n_chamber)   # geometry errors before any work
    for label, model in scene.runs:
        trackers = [ProgressTracker(scene.times[-1], desc=f"{scene.name} {label}", unit="t~",
                                    bar_format="{l_bar}{bar}| t~ {n:.4g}/{total:.4g} [{elapsed}<{remaining}]")
                    ] if progress else []
        sol = solve(model, scene.n_chamber, scene.times, scene.solver, trackers=trackers)
        flow = None
        if scene.flow:
            disc = Discretisation(model, scene.n_chamber)
            flow = reconstruct_flow(disc, sol.h[-1], sol.c[-1])
        print(sol.summary())
        if out is not None:
            target = out if len(scene.runs) == 1 else out / label
            write_solution(sol, model, scene, target, flow, netcdf=netcdf)
        results.append((label, sol))
    if out is not None and len(scene.runs) > 1:
        plot_sweep(results, out / "sweep.png", title=scene.name)
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubrication",
                                 description="Lubrication model of a chemically driven sheet")
    sub = ap.add_subparsers(dest="cmd", required=True)
    from .scene import MODEL_KEYS, SOLVER_KEYS, TOP_KEYS, builtin_scenes
    r = sub.add_parser("run", help="run a scene (built-in name or TOML path)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Run every model of a scene; DIR/solution.npz, meta.json and plots.",
                       epilog="built-in scenes: " + ", ".join(builtin_scenes()) + "\n\n--set keys (bare, or as "
                              "model.KEY / solver.KEY / physical.KEY):\n  scene: " + ", ".join(sorted(
                                  TOP_KEYS - {"model", "solver", "physical", "sweep"})) + "\n  model: "
                              + ", ".join(sorted(MODEL_KEYS)) + "\n  solver: " + ", ".join(sorted(SOLVER_KEYS))
                              + "\n  physical (SI): see `python -m lubrication params --help`")
    r.add_argument("scene", help="a built-in scene (listed below) or a TOML path")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene value (keys below), e.g. --set Ra=2 --set patches=[[0.3,0.7]]")
    r.add_argument("--out", type=Path, default=None, help="results folder (made if missing)")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--format", choices=("npz", "netcdf"), default="npz",
                   help="netcdf: also DIR/solution.nc (xarray, netCDF3) beside solution.npz")
    from .sweeps import add_arguments as sweep_arguments
    w = sub.add_parser("sweep", help="parameter sweep on Dask (every combination of --grid values)",
                       description="Run SCENE at every combination of the --grid values on a Dask "
                                   "cluster; DIR/results.csv, phase.png (docs/sweeps.md).")
    sweep_arguments(w)
    p = sub.add_parser("params", help="print Table 4 (dimensionless numbers per time scale)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="physical parameter in SI units, e.g. h0=0.1e-3")
    p.add_argument("--from-3d", metavar="SCENE", default=None,
                   help="start from a fullsim scene's own inputs (box, sheet, rates, species; "
                        "lubrication.params.from_3d_scene) instead of the Methods' list; --set then overrides")
    p.add_argument("--set-3d", action="append", default=[], metavar="KEY=VALUE",
                   help="with --from-3d: a fullsim --set of that scene, e.g. sheet.wall_r0_dx=3.0")
    p.add_argument("--enzyme", default=None, help="with --from-3d: the sheet enzyme that drives the model")
    b = sub.add_parser("bench", help="work-precision study (error against run time)")
    b.add_argument("--quick", action="store_true")
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    s = sub.add_parser("stability", help="stiff and extreme cases suite")
    s.add_argument("--out", type=Path, default=Path("out/stability"))
    s.add_argument("--quick", action="store_true")
    d = sub.add_parser("design", help="inverse design: the patch layout (and free keys) that make a target h~",
                       description="Search the patch layout of a 1D scene (and the --free keys), or the painted "
                                   "blocks of a plate scene, whose sheet at the scene's t_end matches --target; "
                                   "DIR/design.json, design.toml, design.png.")
    d.add_argument("scene", help="a built-in 1D or plate scene or a TOML path (its t_end is the target's time)")
    d.add_argument("--target", required=True,
                   help="FILE.npz with h and x (and y, a plate) on the scene's sheet grid; a plate scene also takes "
                        "dome:A, saddle:A or wave:N:A")
    d.add_argument("--out", type=Path, required=True)
    d.add_argument("--patches", type=int, default=1, help="number of patches (1-8, default 1)")
    d.add_argument("--free", action="append", default=[], metavar="KEY=LO:HI", help="a free model key and bounds")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a scene override")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--maxiter", type=int, default=60,
                   help="differential evolution's generations (1D) or Gauss-Newton iterations (plate); default 60")
    d.add_argument("--goal", type=float, default=1e-3, help="stop the global search at this rms (default 1e-3)")
    d.add_argument("--blocks", default="4",
                   help="a plate scene: NB (NB x NB) or NBXxNBY blocks of the sheet, each a divisor of the 3D "
                        "sheet's nodes along its axis (default 4)")
    d.add_argument("--workers", type=int, default=1, help="a plate scene: Dask worker processes (default 1)")
    d.add_argument("--halftone", action="store_true",
                   help="a plate scene with a 3D layout: paint each block at a whole number of its nodes (the "
                        "relaxation's fraction rounded, then single-node moves) instead of all or none")
    d.add_argument("--to-3d", default=None, metavar="SCENE3D",
                   help="a plate scene: also write DIR/design-3d.toml, the 3D scene with the design painted on "
                        "its sheet")
    c = sub.add_parser("design-check", help="a plate design's 3D run against its target; the re-aimed target",
                       description="Read DIR/design.npz and the 3D run's snapshot at the design's time; write "
                                   "DIR/check-3d.json (rms of the 3D and the plate against the target), "
                                   "DIR/target-next.npz (the target re-aimed by the 3D's mismatch, the next "
                                   "design's --target) and DIR/check-3d.png.")
    c.add_argument("design", type=Path, help="the design's --out folder")
    c.add_argument("run3d", type=Path, help="the folder of python -m fullsim run DIR/design-3d.toml")
    c.add_argument("--target", type=Path, default=None,
                   help="the user's target (.npz, h on the design's cells); default the design's own")
    args = ap.parse_args(argv)

    try:
        if args.cmd == "design":
            from .design_cli import main as design_main
            return design_main(args)
        if args.cmd == "design-check":
            from .design_check import check_3d
            r = check_3d(args.design, args.run3d, args.target)
            print(f"3D at {r['minutes']:g} min: rms {r['rms_3d']:.2%} of the target's signal (the plate's "
                  f"{r['rms_plate']:.2%}, the mismatch 3D - plate {r['rms_mismatch']:.2%}); wrote "
                  f"{args.design / 'check-3d.json'}, target-next.npz, check-3d.png")
            return 0
        if args.cmd == "run":
            from chemomorph.io import check_out_dir

            from .scene import load_scene
            check_out_dir(args.out)
            scene = load_scene(args.scene, args.set)
            results = run_scene(scene, args.out, progress=not args.no_progress,
                                netcdf=args.format == "netcdf")
            return 3 if any(s.status == "failed" for _, s in results) else 0
        if args.cmd == "sweep":
            from .sweeps import main as sweep_main
            return sweep_main(args)
        if args.cmd == "params":
            from chemomorph.config import parse_assignment

            from .model import replace_checked
            from .params import PhysicalParameters, from_3d_scene, table4
            kw = dict(parse_assignment(a) for a in args.set)
            known = {f.name for f in fields(PhysicalParameters)}
            if set(kw) - known:
                raise ValueError(f"params --set {sorted(set(kw) - known)}: not a physical parameter; allowed: "
                                 f"{sorted(known)} (SI units)")
            if args.from_3d is None:
                print(table4(PhysicalParameters(**kw)))
                return 0
            phys, where = from_3d_scene(args.from_3d, args.set_3d, args.enzyme)
            phys = replace_checked(phys, kw) if kw else phys
            for k, src in where.items():
                print(f"{k:>6} = {getattr(phys, k):.4g}   ({'--set' if k in kw else src})")
            print(table4(phys))
            return 0
        if args.cmd in ("bench", "stability"):
            from chemomorph.io import check_out_dir
            check_out_dir(args.out)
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

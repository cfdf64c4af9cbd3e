"""python -m fullsim run SCENE [--out DIR] [--set KEY=VALUE ...] [--until MINUTES] [--resume DIR]
python -m fullsim bench [--out DIR] [--quick]
python -m fullsim export RUN --vtk [--out DIR] [--scene SCENE --set KEY=VALUE ...]
python -m fullsim sweep SCENE --grid KEY=V1,V2,... [--set ...] [--out DIR] [--workers N]
                        [--threads-per-run T] [--scheduler ADDRESS] [--until MINUTES]"""
import argparse
import sys


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim", description="3D lattice-Boltzmann fluid + chemistry")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a TOML scene (built-in name or path)",
                       description="Run a scene to its simulated end: scene.duration (simulated seconds; "
                                   "--set scene.duration=23400 for 390 minutes) or scene.steps. --until "
                                   "ends it earlier after a wall-clock time; the run writes DIR/checkpoint.npz "
                                   "at its end either way, and --resume DIR continues it.")
    from .api import builtin_scenes
    r.epilog = ("built-in scenes: " + ", ".join(builtin_scenes()) + ". --set takes TABLE.KEY of the scene's TOML "
                "tables (domain, fluid, species.NAME, sheet, walls, scene, ...), e.g. --set domain.dt=3.34e-2 "
                "--set species.H2O2.C_init=40 --set 'species.\"(NH2)2CO\".C_init=1.3'; the tables and keys: "
                "fullsim/README.md, 'Scene tables'.")
    r.add_argument("scene", help="a built-in scene (listed below) or a TOML path")
    r.add_argument("--out", default=None, help="output directory (meta.json, requested fields; made if missing)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene value")
    r.add_argument("--until", type=float, default=None, metavar="MINUTES",
                   help="wall-clock minutes after which the run stops (with DIR/checkpoint.npz); "
                        "the simulated end is scene.duration (s) or scene.steps")
    r.add_argument("--resume", default=None, metavar="DIR",
                   help="continue from DIR/checkpoint.npz (refused if another configuration made it)")
    r.add_argument("--no-progress", action="store_true")
    b = sub.add_parser("bench", help="MLUPS of the fused kernel next to the same-run memory roofline")
    b.add_argument("--out", default=None)
    b.add_argument("--quick", action="store_true", help="fewer repetitions (for tests)")
    b.add_argument("--lbmpy", action="store_true", help="also time an lbmpy-generated kernel (optional extra)")
    x = sub.add_parser("export", help="convert a run directory for ParaView (RUN/vtk/: .vti, .vtp, run.pvd)")
    x.add_argument("run_dir", metavar="RUN")
    x.add_argument("--vtk", action="store_true", help="VTK XML files and a .pvd time collection")
    x.add_argument("--out", default=None, help="output directory (default RUN/vtk)")
    x.add_argument("--scene", default=None, help="the scene RUN was run with, for a run without meta.json")
    x.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="with --scene: as in run")
    from .sweep import add_arguments as sweep_arguments
    w = sub.add_parser("sweep", help="parameter sweep on Dask (every combination of --grid values)",
                       description="Run SCENE at every combination of the --grid values on a Dask "
                                   "cluster; DIR/results.csv, phase.png (docs/sweeps.md).")
    sweep_arguments(w)
    a = p.parse_args(argv)
    if a.cmd == "run":
        import math

        from .scene import load_scene, run
        from .units import SetupError
        try:
            if a.until is not None and not (math.isfinite(a.until) and a.until > 0):
                raise SetupError(f"--until {a.until!r} is not allowed: it must be a finite number > 0 "
                                 "(wall-clock minutes)")
            from chemomorph.io import check_out_dir
            try:
                check_out_dir(a.out)
            except ValueError as e:
                raise SetupError(str(e)) from None
            cfg = load_scene(a.scene, a.set)
            _, meta = run(cfg, a.out, until_minutes=a.until, resume=a.resume,
                          progress=False if a.no_progress else None)
        except SetupError as e:
            print("error: " + " ".join(str(e).split()), file=sys.stderr)   # one line, for scripts and logs
            return 2
        print(f"done: {meta['time_step']} steps ({meta['stopped_by']}), {meta['timing']['mlups']:.1f} MLUPS")
        return 0
    if a.cmd == "sweep":
        from .sweep import main as sweep_main
        return sweep_main(a)
    if a.cmd == "bench":
        from .tools.bench import main as bench_main
        return bench_main(a.out, quick=a.quick, with_lbmpy=a.lbmpy)
    if a.cmd == "export":
        from .export import export_vtk
        from .units import SetupError
        if not a.vtk:
            print("error: choose an output format: --vtk", file=sys.stderr)
            return 2
        try:
            res = export_vtk(a.run_dir, a.out, scene=a.scene, sets=a.set)
        except SetupError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        n_vti = sum(f[1] is not None for f in res["frames"])
        n_vtp = sum(f[2] is not None for f in res["frames"])
        print(f"wrote {res['dir']}: {n_vti} fluid (.vti), {n_vtp} sheet (.vtp), run.pvd")
        return 0
    return 1

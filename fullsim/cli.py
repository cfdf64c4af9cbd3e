"""python -m fullsim run SCENE [--out DIR] [--set KEY=VALUE ...] [--until MINUTES] [--resume DIR]
python -m fullsim bench [--out DIR] [--quick]"""
import argparse
import sys


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim", description="3D lattice-Boltzmann fluid + chemistry")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a TOML scene (built-in name or path)")
    r.add_argument("scene")
    r.add_argument("--out", default=None, help="output directory (meta.json, requested fields)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene value")
    r.add_argument("--until", type=float, default=None, metavar="MINUTES",
                   help="stop after this wall-clock time and write DIR/checkpoint.npz")
    r.add_argument("--resume", default=None, metavar="DIR", help="continue from DIR/checkpoint.npz")
    r.add_argument("--no-progress", action="store_true")
    b = sub.add_parser("bench", help="MLUPS of the fused kernel next to the same-run memory roofline")
    b.add_argument("--out", default=None)
    b.add_argument("--quick", action="store_true", help="fewer repetitions (for tests)")
    b.add_argument("--lbmpy", action="store_true", help="also time an lbmpy-generated kernel (optional extra)")
    a = p.parse_args(argv)
    if a.cmd == "run":
        from .scene import load_scene, run
        from .units import SetupError
        try:
            cfg = load_scene(a.scene, a.set)
            _, meta = run(cfg, a.out, until_minutes=a.until, resume=a.resume,
                          progress=False if a.no_progress else None)
        except SetupError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"done: {meta['time_step']} steps ({meta['stopped_by']}), {meta['timing']['mlups']:.1f} MLUPS")
        return 0
    if a.cmd == "bench":
        from .tools.bench import main as bench_main
        return bench_main(a.out, quick=a.quick, with_lbmpy=a.lbmpy)
    return 1

"""python -m validation compare [--out DIR] [--quick] [--pairs fig6 fig8] [--dt-factors F ...]
                              [--no-passive] [--threads N]
python -m validation plate [--out DIR] [--pairs fig2b fig2c fig3b] [--dt-factor F] [--threads N]
python -m validation aspect [--out DIR] [--layout fig6|fig8] [--lengths N ...] [--dt-factor F] [--threads N]
python -m validation stripes [--out DIR] [--length N] [--stripes N ...] [--dt-factor F] [--threads N]
python -m validation depth [--out DIR] [--cases LAYOUT:LENGTH ...] [--threads N]
python -m validation attribution [--studies DIR] [--depth FILE] [--out DIR]"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _t_tilde(ap, values):
    """The compared times t~ (default validation.aspect.T_TILDE), refused unless positive and increasing."""
    from .aspect import T_TILDE
    if values is None:
        return T_TILDE
    if not all(v > 0 for v in values) or any(b <= a for a, b in zip(values, values[1:])):
        ap.error(f"--t-tilde {values}: give times > 0, increasing")
    return tuple(values)


def _check_run(ap, args):
    """The 3D run's options shared by the studies, refused before any run."""
    if not getattr(args, "dt_factor", 1.0) > 0:
        ap.error(f"--dt-factor {args.dt_factor}: must be > 0")
    if args.threads < 1:
        ap.error(f"--threads = {args.threads}; must be >= 1")
    if not 1.0 <= getattr(args, "wall_r0", 1.3) <= 5.0:
        ap.error(f"--wall-r0 {args.wall_r0}: allowed 1 to 5 dx (the chamber is 15 dx high)")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m validation",
                                 description="cross-model comparisons: lubrication vs 3D (Figs 6 and 8)")
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("compare", help="run both models, write comparison.json / .md and PNGs")
    c.add_argument("--out", default="out/validation", help="output folder (default out/validation)")
    c.add_argument("--quick", action="store_true",
                   help="only the first time of each pair (t~ = 0.004), the 3D side at its scene's dt (10 x the "
                        "paper's) instead of the paper's, and no time-step study")
    c.add_argument("--pairs", nargs="+", default=["fig6", "fig8"], help="fig6 and/or fig8")
    c.add_argument("--dt-factors", type=float, nargs="*", default=[10.0, 0.5],
                   help="3D time-step study on each pair: rerun at these multiples of the paper's dt "
                        "(1.67e-3 s, the reference; the scenes use 10) and compare with the reference; "
                        "none = skip (default 10 0.5)")
    c.add_argument("--no-passive", action="store_true",
                   help="skip the passive 3D control run (sheet enzyme rates 0)")
    c.add_argument("--threads", type=int, default=1, help="numba threads of the 3D run (default 1)")
    pl = sub.add_parser("plate", help="the 2D lubrication model against the 3D one: early-time maps")
    pl.add_argument("--out", default="out/validation", help="output folder (default out/validation)")
    pl.add_argument("--pairs", nargs="+", default=["fig2b", "fig2c", "fig3b"])
    pl.add_argument("--dt-factor", type=float, default=1.0,
                    help="the 3D time step in units of the paper's 1.67e-3 s (default 1)")
    pl.add_argument("--threads", type=int, default=1, help="numba threads of the 3D run (default 1)")
    tw = sub.add_parser("twin", help="the plate model as the 3D's twin: the caption scenes' words in 2D and 3D")
    tw.add_argument("--out", default="docs/results/validation/twin", help="output folder")
    tw.add_argument("--scenes", nargs="+", default=None, help="caption scenes (default: the seven of the twin)")
    tw.add_argument("--n", type=int, default=64, help="plate cells per chamber length (default 64)")
    tw.add_argument("--results", default="docs/results", help="the 3D caption runs' folder")
    a = sub.add_parser("aspect", help="the lubrication limit: the Fig 6 pair at fixed H against the chamber length L")
    a.add_argument("--out", default="out/validation/aspect", help="output folder (default out/validation/aspect)")
    a.add_argument("--layout", choices=["fig6", "fig8"], default="fig6",
                   help="fig6: the centred catalase patch; fig8: the four catalase stripes of nine (default fig6)")
    a.add_argument("--lengths", type=int, nargs="+", default=None,
                   help="chamber lengths in cells at H = 15 (default fig6: 40 80 160, L/H = 2.67, 5.33, 10.7; "
                        "fig8: 50 100 200)")
    a.add_argument("--dt-factor", type=float, default=1.0,
                   help="the 3D time step in units of the paper's 1.67e-3 s (default 1)")
    a.add_argument("--threads", type=int, default=1, help="numba threads of the 3D run (default 1)")
    st = sub.add_parser("stripes", help="the Fig 8 pair at one chamber length against the stripes' wavelength")
    st.add_argument("--out", default="out/validation/aspect", help="output folder (default out/validation/aspect)")
    st.add_argument("--length", type=int, default=100, help="chamber length in cells at H = 15 (default 100)")
    st.add_argument("--stripes", type=int, nargs="+", default=None,
                    help="odd stripe counts, catalase on the even stripes (default 3 5 7 9 13)")
    st.add_argument("--dt-factor", type=float, default=1.0,
                    help="the 3D time step in units of the paper's 1.67e-3 s (default 1)")
    st.add_argument("--threads", type=int, default=1, help="numba threads of the 3D run (default 1)")
    st.add_argument("--t-tilde", type=float, nargs="+", default=None,
                    help="the compared times in units of tau_Ra (default 0.004 0.008 0.012)")
    st.add_argument("--wall-r0", type=float, default=1.3,
                    help="the sheet's rest height over the floor in dx (sheet.wall_r0_dx; default 1.3, the nodes' r0; "
                         "the lubrication's h0 follows)")
    dp = sub.add_parser("depth", help="the 3D depletion's depth profile against the lubrication's depth-mixed drive")
    dp.add_argument("--out", default="out/validation/depth", help="output folder (default out/validation/depth)")
    dp.add_argument("--cases", nargs="+", default=None, metavar="LAYOUT:LENGTH",
                    help="strips of the H/L study: fig6:N, fig8:N, fig8sK:N (K odd stripes; default the fig6 and fig8 "
                         "lengths and the fig8 stripe counts at 100)")
    dp.add_argument("--threads", type=int, default=1, help="numba threads of the 3D run (default 1)")
    dp.add_argument("--t-tilde", type=float, nargs="+", default=None,
                    help="the times in units of tau_Ra (default 0.004 0.008 0.012)")
    dp.add_argument("--wall-r0", type=float, default=1.3,
                    help="the sheet's rest height over the floor in dx (default 1.3, the nodes' r0)")
    at = sub.add_parser("attribution", help="the stored H/L and stripe studies' ratios, with the 3D sheet's "
                        "buoyancy in the lubrication model and against the depletion's depth factor")
    at.add_argument("--studies", default="docs/results/validation/aspect",
                    help="folder of aspect_*.json / stripes_*.json with their curves and scene files")
    at.add_argument("--depth", default="docs/results/validation/depth/depth.json",
                    help="validation depth's report on the same strips and times")
    at.add_argument("--out", default=None, help="output folder (default: --studies)")
    args = ap.parse_args(argv)
    command = "python -m validation " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.command == "attribution":
        from .aspect import run_attribution
        for f in (args.studies, args.depth):
            if not Path(f).exists():
                ap.error(f"{f} does not exist")
        run_attribution(args.studies, args.depth, args.out, command=command)
        print(Path(args.out or args.studies, "attribution.md").read_text())
        return 0
    if args.command == "depth":
        from .depth import CASES, run_depth_study
        _check_run(ap, args)
        try:
            run_depth_study(args.out, tuple(args.cases or CASES), _t_tilde(ap, args.t_tilde), threads=args.threads,
                            command=command, wall_r0_dx=args.wall_r0)
        except ValueError as e:
            ap.error(str(e))
        print(Path(args.out, "depth.md").read_text())
        return 0
    if args.command == "stripes":
        from .aspect import STRIPE_COUNTS, run_stripe_study
        from .compare import PAPER_DT
        _check_run(ap, args)
        try:
            run_stripe_study(args.out, args.length, tuple(args.stripes or STRIPE_COUNTS), _t_tilde(ap, args.t_tilde),
                             dt=args.dt_factor * PAPER_DT, threads=args.threads, command=command,
                             wall_r0_dx=args.wall_r0)
        except ValueError as e:
            ap.error(str(e))
        print(Path(args.out, f"stripes_L{args.length}.md").read_text())
        return 0
    if args.command == "aspect":
        from .aspect import run_aspect_study
        from .compare import PAPER_DT
        _check_run(ap, args)
        try:
            run_aspect_study(args.out, args.lengths, dt=args.dt_factor * PAPER_DT, threads=args.threads,
                             command=command, layout=args.layout)
        except ValueError as e:
            ap.error(str(e))
        print(Path(args.out, f"aspect_{args.layout}.md").read_text())
        return 0
    if args.command == "twin":
        from .twin import TWIN_SCENES, run_twin
        scenes = tuple(args.scenes or TWIN_SCENES)
        bad = [s for s in scenes if s not in TWIN_SCENES]
        if bad:
            ap.error(f"--scenes {bad}: unknown; known {list(TWIN_SCENES)}")
        if args.n < 8:
            ap.error(f"--n = {args.n}; must be >= 8")
        run_twin(Path(args.out), scenes, args.n, Path(args.results))
        print(Path(args.out, "twin.md").read_text())
        return 0
    if args.command == "plate":
        from .plate_pairs import PLATE_PAIRS, run_plate_comparison
        bad = [p for p in args.pairs if p not in PLATE_PAIRS]
        if bad:
            ap.error(f"--pairs {bad}: unknown; known {sorted(PLATE_PAIRS)}")
        if not args.dt_factor > 0:
            ap.error(f"--dt-factor {args.dt_factor}: must be > 0")
        if args.threads < 1:
            ap.error(f"--threads = {args.threads}; must be >= 1")
        run_plate_comparison(args.out, tuple(args.pairs), args.dt_factor, args.threads,
                             command="python -m validation " + " ".join(sys.argv[1:] if argv is None else argv))
        print(Path(args.out, "plate_comparison.md").read_text())
        return 0
    from .compare import PAIRS, run_comparison

    bad = [p for p in args.pairs if p not in PAIRS]
    if bad:
        ap.error(f"--pairs {bad}: unknown; known {sorted(PAIRS)}")
    if any(f <= 0 for f in args.dt_factors):
        ap.error(f"--dt-factors {args.dt_factors}: each must be > 0")
    if args.threads < 1:
        ap.error(f"--threads = {args.threads}; must be >= 1")
    report = run_comparison(args.out, quick=args.quick, pairs=tuple(args.pairs), dt_factors=tuple(args.dt_factors),
                            passive=not args.no_passive, threads=args.threads,
                            command="python -m validation " + " ".join(sys.argv[1:] if argv is None else argv))
    print(Path(args.out, "comparison.md").read_text())
    print(f"wrote {args.out}/comparison.json, comparison.md, "
          + ", ".join(i["png"] for i in report["pairs"].values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

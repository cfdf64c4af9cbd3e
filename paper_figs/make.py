"""One script for the paper's figures and tables, laid out as the paper does.

* ``DIR/table4.md`` (and ``table4.txt``): Table 4, dimensionless numbers per time scale.
* ``DIR/fig6.png``, ``fig7.png`` (panels a-f), ``fig8.png``, ``figS5.png``: the lubrication
  figures; the right column of Figs 6 and 8 is the 3D comparison data
  ``RESULTS/validation/profiles_<pair>.npz`` where it exists.  Each lubrication run also keeps
  its solution.npz, meta.json and panels in ``DIR/fig6`` ... ``DIR/figS5``.
* ``DIR/fig1.png`` ... ``fig4.png``: the 3D shapes at the caption times, from
  ``RESULTS/<scene>/snapshot_<T>min.npz``.

Nothing 3D is simulated by default: a figure whose 3D results are missing is skipped (or drawn
without its 3D column) with a line naming the missing file and the command that makes it.
``--rerun-3d [NAME ...]`` makes them into RESULTS (scenes of Figs 1-4 to their caption times:
hours each, ``--jobs`` at a time, an unfinished run there resumed; ``validation`` or fig6 / fig8:
the comparison profiles, about a minute).
``--with-3d MINUTES`` runs the 3D scenes of Figs 1-4 for MINUTES of simulated time each into
``DIR/3d/<scene>`` (a quick look; not the caption times).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

__all__ = ["main", "LUBRICATION_FIGURES", "SCENES_3D", "make_lubrication", "make_3d_figures", "make_3d"]

LUBRICATION_FIGURES = ("fig6", "fig7", "fig8", "figS5")
SCENES_3D = ("fig1c", "fig1d", "fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d",
             "fig4b", "fig4c", "fig4d")
DEFAULT_RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"   # the checkout's


def make_lubrication(out: Path, results: Path = DEFAULT_RESULTS, figures=LUBRICATION_FIGURES) -> list[str]:
    """Table 4 and the lubrication figures into `out`; returns notes on 3D columns left out.

    Each run's solution.npz and meta.json go to DIR/<scene>[/<label>] as `python -m lubrication
    run` writes them; of its PNGs only profiles.png (Figs 6-8), flow.png (a copy of fig7.png) and
    figS5/sweep.png are kept: streamlines are the slow part, so each flow is drawn once."""
    import shutil

    from lubrication.cli import run_scene, write_solution
    from lubrication.params import PhysicalParameters, table4
    from lubrication.plotting import plot_profiles, plot_sweep
    from lubrication.scene import load_scene

    from . import lubrication_figs as lf
    from . import three_d

    out.mkdir(parents=True, exist_ok=True)
    phys = PhysicalParameters()
    (out / "table4.txt").write_text(table4(phys) + "\n")
    (out / "table4.md").write_text(lf.table4_markdown(phys))
    print(table4(phys))
    notes = []
    for name in figures:
        scene = load_scene(name)
        runs = run_scene(scene, None, progress=False)
        for (label, sol), (_, model) in zip(runs, scene.runs):
            target = out / name if len(runs) == 1 else out / name / label
            write_solution(sol, model, scene, target, lf.flow_of(scene, model, sol) if scene.flow else None,
                           plots=False)
            if len(runs) == 1:
                plot_profiles(sol, target / "profiles.png", title=scene.name)
        if name == "figS5":
            plot_sweep(runs, out / name / "sweep.png", title=scene.name)
            taus = {label: PhysicalParameters(**{label.split("=")[0]: float(label.split("=")[1])})
                    .time_scale(scene.config.get("time_scale", "Ra")) for label, _ in runs}
            lf.save(lf.figS5(scene, runs, taus), out / "figS5.png")
            continue
        model, sol = scene.runs[0][1], runs[0][1]
        if name == "fig7":
            shutil.copyfile(lf.save(lf.fig7(scene, model, sol), out / "fig7.png"), out / name / "flow.png")
            continue
        from validation.compare import PAIRS
        tau_s, _ = PAIRS[name].scales(model)
        path = three_d.profiles_path(results, name)
        tri, desc = three_d.load_profiles(path) if path.exists() else (None, "")
        if tri is None:
            print(f"{name}.png: 3D column left out: missing {path}; make it with "
                  f"`python -m paper_figs --rerun-3d {name}`", flush=True)
            notes.append(f"{name}.png (3D column: {path})")
        # Fig 8's eight narrow vortices need more streamlines across x
        density = (2.5, 1.2) if name == "fig8" else 1.0
        lf.save(lf.fig6_or_8(name, scene, model, sol, tau_s, tri, desc, missing=str(path), density=density),
                out / f"{name}.png")
    return notes


def make_3d_figures(out: Path, results: Path = DEFAULT_RESULTS) -> list[str]:
    """Figs 1-4 from the committed snapshots; returns the figures skipped for missing files."""
    from . import three_d

    skipped = []
    for fig_name in three_d.FIGS_3D:
        missing = three_d.missing_snapshots(results, fig_name)
        if missing:
            for scene, path in missing:
                print(f"{fig_name}.png skipped: missing {path}; {three_d.make_hint(scene, results)}", flush=True)
            skipped.append(f"{fig_name}.png ({', '.join(str(p) for _, p in missing)})")
            continue
        three_d.figure_3d(fig_name, results).savefig(out / f"{fig_name}.png", dpi=110)
    return skipped


def make_3d(out: Path, minutes: float, scenes=SCENES_3D) -> int:
    """Each 3D scene for `minutes` of simulated time (scene.duration, in s), in its own process
    (the CLI), so one failure does not stop the rest."""
    worst = 0
    for name in scenes:
        cmd = [sys.executable, "-m", "fullsim", "run", name, "--out", str(out / "3d" / name),
               "--no-progress", "--set", f"scene.duration={60.0 * minutes!r}"]
        print(" ".join(cmd), flush=True)
        worst = max(worst, subprocess.call(cmd))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_figs", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/paper_figs"))
    ap.add_argument("--results", type=Path, default=DEFAULT_RESULTS,
                    help="committed 3D results: <scene>/snapshot_<T>min.npz, validation/profiles_<pair>.npz "
                         f"(default {DEFAULT_RESULTS})")
    ap.add_argument("--rerun-3d", nargs="*", default=None, metavar="NAME",
                    help="first make the 3D results into --results: scenes fig1c ... fig4d (to their caption "
                         "times: hours each), fig6 / fig8 / validation (comparison profiles); no NAME: all")
    ap.add_argument("--jobs", type=int, default=2,
                    help="with --rerun-3d: scene runs at a time, one thread each (default 2); an unfinished "
                         "run in RESULTS/<scene> is resumed")
    ap.add_argument("--until", type=float, default=None, metavar="MINUTES",
                    help="with --rerun-3d: each scene run stops after this many wall minutes with a checkpoint; "
                         "the same command goes on with it")
    ap.add_argument("--with-3d", type=float, default=None, metavar="MINUTES",
                    help="also run the 3D scenes of Figs 1-4 for MINUTES of simulated time each into DIR/3d")
    ap.add_argument("--movies", action="store_true",
                    help="also write a movie per caption scene from its committed snapshots: "
                         "RESULTS/<scene>/movie.mp4 and GIF_DIR/<scene>.gif")
    ap.add_argument("--gif-dir", type=Path, default=Path("docs/figures/movies"),
                    help="with --movies: where the GIFs go (default docs/figures/movies)")
    args = ap.parse_args(argv)
    if args.until is not None and not args.until > 0:
        print(f"error: --until = {args.until} is not allowed: it must be > 0 wall minutes", file=sys.stderr)
        return 2
    if args.with_3d is not None and not args.with_3d > 0:
        print(f"error: --with-3d = {args.with_3d} is not allowed: it must be > 0 minutes",
              file=sys.stderr)
        return 2
    if args.rerun_3d is None and not args.results.is_dir():
        print(f"error: --results {args.results} is not a folder: give --results PATH, the docs/results folder of a "
              f"checkout (it holds the committed 3D runs of Figs 1-4, 6 and 8); --rerun-3d remakes them (hours a "
              f"scene)", file=sys.stderr)
        return 2
    rc = 0
    if args.rerun_3d is not None:
        from .three_d import rerun_3d
        try:
            rc = rerun_3d(args.results, args.rerun_3d, jobs=args.jobs, until=args.until)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    notes = make_lubrication(args.out, args.results)
    skipped = make_3d_figures(args.out, args.results)
    if skipped:
        print("skipped (3D results missing, see above): " + ", ".join(s.split(" ")[0] for s in skipped))
    if notes:
        print("3D column left out (results missing, see above): " + ", ".join(n.split(" ")[0] for n in notes))
    print(f"wrote {args.out}")
    if skipped or notes:
        print(f"error: figures are incomplete: the 3D results are not in --results {args.results}; give --results "
              f"PATH (a checkout's docs/results)", file=sys.stderr)
        rc = max(rc, 4)
    if args.movies:
        from .three_d import make_movies
        for scene, what in make_movies(args.results, args.gif_dir):
            print(f"movie {scene}: {what}")
    if args.with_3d is not None:
        rc = max(rc, make_3d(args.out, args.with_3d))
    return rc

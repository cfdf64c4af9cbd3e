"""One script for the paper's figures and tables.

* Table 4 (dimensionless numbers per time scale) -> ``DIR/table4.txt``
* Figs 6, 7, 8 and S5, lubrication panels -> ``DIR/fig6``, ``DIR/fig7``, ``DIR/fig8``,
  ``DIR/figS5`` (solution.npz, meta.json, PNGs)
* with ``--with-3d MINUTES``: the 3D scenes of Figs 1-4 (fullsim), each run for MINUTES of
  simulated time (the captions' times are hundreds of minutes: see fullsim/sheet/README.md
  for the wall time that takes) -> ``DIR/3d/<scene>``
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

__all__ = ["main", "LUBRICATION_FIGURES", "SCENES_3D"]

LUBRICATION_FIGURES = ("fig6", "fig7", "fig8", "figS5")
SCENES_3D = ("fig1c", "fig1d", "fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d",
             "fig4b", "fig4c", "fig4d")


def make_lubrication(out: Path, figures=LUBRICATION_FIGURES) -> None:
    from lubrication.cli import run_scene
    from lubrication.params import PhysicalParameters, table4
    from lubrication.scene import load_scene

    out.mkdir(parents=True, exist_ok=True)
    (out / "table4.txt").write_text(table4(PhysicalParameters()) + "\n")
    print(table4(PhysicalParameters()))
    for name in figures:
        run_scene(load_scene(name), out / name, progress=False)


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
    ap.add_argument("--with-3d", type=float, default=None, metavar="MINUTES",
                    help="also run the 3D scenes of Figs 1-4 for MINUTES of simulated time each")
    args = ap.parse_args(argv)
    if args.with_3d is not None and not args.with_3d > 0:
        print(f"error: --with-3d = {args.with_3d} is not allowed: it must be > 0 minutes",
              file=sys.stderr)
        return 2
    make_lubrication(args.out)
    if args.with_3d is not None:
        return make_3d(args.out, args.with_3d)
    return 0

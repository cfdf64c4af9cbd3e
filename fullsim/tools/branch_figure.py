"""Several steady-state branches of one parameter in one figure, with caption runs beside them.

    python -m fullsim.tools.branch_figure DIR [DIR ...] --out FILE.png [--runs RUN=VALUE ...] [--at MIN]
                                          [--title TEXT]

Each DIR is a ``python -m fullsim.tools.branches`` folder (branches.csv); all must step the same
parameter.  Their points are drawn as the centre height against the parameter: up and down in two
colours, filled where the point became steady, one marker shape per folder.  ``--runs RUN=VALUE``
adds a caption run (a ``python -m fullsim run`` folder) at that parameter value: its centre height at
``--at`` minutes (default the run's last snapshot), drawn as a star.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

MARKERS = "osD^vP"


def read_branch(d: Path) -> tuple[str, list[dict]]:
    """(parameter, rows) of a branches folder."""
    f = Path(d) / "branches.csv"
    if not f.is_file():
        raise ValueError(f"{d}: no branches.csv (not a python -m fullsim.tools.branches folder)")
    with open(f, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{f} has no points")
    key = [k for k in rows[0] if k not in ("index", "direction", "steady", "minutes", "t_min", "rest_dx",
                                            "centre_dx", "midedge_dx", "corner_dx", "max_dx", "drift_dx",
                                            "label", "lifted_shape", "fuel", "wall_s", "status", "message", "start")]
    if len(key) != 1:
        raise ValueError(f"{f}: cannot tell the parameter column from {list(rows[0])}")
    return key[0], rows


def run_centre(run_dir: Path, at_min: float | None = None) -> tuple[float, float, str]:
    """(minutes, centre height dx, label) of a caption run's snapshot at `at_min` (default the last)."""
    from fullsim.sheet.diagnostics import heights

    snaps = {}
    for f in Path(run_dir).glob("snapshot_*min.npz"):
        try:
            snaps[float(f.name[len("snapshot_"):-len("min.npz")])] = f
        except ValueError:
            continue
    if not snaps:
        raise ValueError(f"{run_dir}: no snapshot_*min.npz")
    t = max(snaps) if at_min is None else min(snaps, key=lambda m: abs(m - at_min))
    if at_min is not None and abs(t - at_min) > 1e-6:
        raise ValueError(f"{run_dir}: no snapshot at {at_min} min (has {sorted(snaps)})")
    with np.load(snaps[t]) as z:
        centre, _ = heights(z["positions"], int(z["nodes"][0]), int(z["nodes"][1]))
        label = str(z["label"]) if "label" in z.files else ""
    return t, float(centre), label


def draw(dirs, out, runs=(), at_min=None, title=""):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    branches = [(Path(d), *read_branch(d)) for d in dirs]
    keys = {k for _, k, _ in branches}
    if len(keys) != 1:
        raise ValueError(f"the folders step different parameters: {sorted(keys)}")
    key = keys.pop()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rest = None
    for n, (d, _, rows) in enumerate(branches):
        mk = MARKERS[n % len(MARKERS)]
        for direction, colour in (("up", "tab:blue"), ("down", "tab:orange")):
            rs = [r for r in rows if r["direction"] == direction and r["status"] == "done"]
            if not rs:
                continue
            x = [float(r[key]) for r in rs]
            y = [float(r["centre_dx"]) for r in rs]
            ax.plot(x, y, "-", color=colour, lw=0.8, alpha=0.7)
            for xi, yi, r in zip(x, y, rs):
                ax.plot(xi, yi, mk, color=colour, mfc=colour if r["steady"] == "True" else "white", ms=6)
        ax.plot([], [], mk, color="0.3", mfc="white", label=d.name)
        rest = float(rows[0]["rest_dx"])
    for run, value in runs:
        t, c, label = run_centre(Path(run), at_min)
        ax.plot(float(value), c, "*", color="tab:red", ms=11)
        ax.annotate(f"{Path(run).name} {t:.0f} min", (float(value), c), fontsize=6, textcoords="offset points",
                    xytext=(4, 4))
    if runs:
        ax.plot([], [], "*", color="tab:red", ms=9, label="caption runs from t = 0")
    ax.plot([], [], "-", color="tab:blue", label="up")
    ax.plot([], [], "-", color="tab:orange", label="down")
    if rest is not None:
        ax.axhline(rest, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(key)
    ax.set_ylabel("centre height above the floor (dx)")
    ax.set_title(title or "steady-state branches (filled: steady, open: at the cap)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.branch_figure", description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", help="python -m fullsim.tools.branches folders of one parameter")
    ap.add_argument("--out", required=True, help="the PNG")
    ap.add_argument("--runs", nargs="*", default=[], metavar="RUN=VALUE",
                    help="caption runs (python -m fullsim run folders) at these parameter values")
    ap.add_argument("--at", type=float, default=None, help="the runs' snapshot time (min; default the last)")
    ap.add_argument("--title", default="")
    a = ap.parse_args(argv)
    runs = []
    for item in a.runs:
        run, sep, value = item.rpartition("=")
        try:
            runs.append((run, float(value)))
        except ValueError:
            ap.error(f"--runs {item!r}: give RUN=VALUE with a number")
        if not sep:
            ap.error(f"--runs {item!r}: give RUN=VALUE")
    try:
        print(draw(a.dirs, a.out, runs, a.at, a.title))
    except ValueError as e:
        ap.error(str(e))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

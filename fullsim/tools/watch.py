"""Centre and corner heights of a sheet run so far, from its last checkpoint (the run may still be going).

    python -m fullsim.tools.watch RUN [RUN ...] [--every MINUTES] [--scene S --set KEY=VALUE ...]

A long run writes DIR/checkpoint.npz every few wall-minutes but its meta.json and height plot
only at the end; this reads the coupler's height series from the checkpoint and prints, every
``--every`` simulated minutes and at the last sample, the centre height and the four corner
heights in dx, and the highest and lowest node now.  Lift-off (the whole sheet leaving the floor,
docs/results/log.md) shows as the centre height leaving ~1.3 dx.

The step-to-time factor is the run's dt: from RUN/meta.json when the run has finished, else
from the scene and the --set values it was started with (--scene, --set), as in
``fullsim.tools.underlayer``.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from .runargs import add_running_run_options, scene_config

COLUMNS = ("centre", "corner 0", "corner 1", "corner 2", "corner 3")


def height_rows(series, dt, every):
    """Rows (time in min, centre, 4 corners) of a coupler series at every `every` minutes and at its end.

    series: the coupler's rows [step, centre, 4 corners, stretch, bend, steric], heights in dx;
    dt in s.  Each requested time takes the first sample at or after it.
    """
    s = np.asarray(series, float).reshape(-1, 9)
    if len(s) == 0:
        return []
    if not every > 0:
        raise ValueError(f"every = {every}: must be > 0 simulated minutes")
    t = s[:, 0] * dt / 60.0
    picks = [int(np.searchsorted(t, tm)) for tm in np.arange(every, t[-1] + 1e-9, every)]
    picks = sorted({i for i in picks if i < len(t)} | {len(t) - 1})
    return [(float(t[i]), *map(float, s[i, 1:6])) for i in picks]


def read_run(run_dir, cfg=None):
    """(dt in s, series, node positions in dx) of a run directory at its checkpoint."""
    d = Path(run_dir)
    if (d / "meta.json").exists():
        cfg = json.loads((d / "meta.json").read_text())["config"]
    elif cfg is None:
        raise FileNotFoundError(f"{d}: no meta.json (run still going?): give --scene and its --set values")
    if not (d / "checkpoint.npz").exists():
        raise FileNotFoundError(f"{d}: no checkpoint.npz yet (the first is written after the checkpoint interval)")
    with np.load(d / "checkpoint.npz") as z:
        if "coupler0.series" not in z.files:
            raise ValueError(f"{d}: the checkpoint has no sheet (no coupler0.series)")
        return float(cfg["domain"]["dt"]), z["coupler0.series"], z["coupler0.positions"]


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.watch", description=__doc__.splitlines()[0])
    add_running_run_options(p)
    p.add_argument("--every", type=float, default=30.0, help="simulated minutes between rows (default 30)")
    a = p.parse_args(argv)
    if not a.every > 0:
        p.error(f"--every {a.every}: must be > 0 simulated minutes")
    cfg = scene_config(a)
    for r in a.runs:
        dt, series, pos = read_run(r, cfg)
        rows = height_rows(series, dt, a.every)
        print(f"{r}: {rows[-1][0] if rows else 0:.1f} min simulated; nodes now at z = "
              f"{pos[:, 2].min():.2f} .. {pos[:, 2].max():.2f} dx")
        print("| t (min) | " + " | ".join(COLUMNS) + " |")
        print("|---" * (len(COLUMNS) + 1) + "|")
        for row in rows:
            print(f"| {row[0]:.1f} | " + " | ".join(f"{v:.2f}" for v in row[1:]) + " |")


if __name__ == "__main__":
    main()

"""The scene table [sheet]: builds the SheetCoupler and the run's sheet outputs.

Keys: every SheetSpec field (fullsim.sheet.spec; SI units), `patch` (array of tables
{enzyme, i = [first, last], j = [first, last]}, node-index ranges, later ones win),
and the output controls

* ``sample_every``      simulated seconds between samples of the height time series
                        (also the granularity of snapshots and wall-clock checks);
* ``snapshots``         simulated minutes at which node positions and all per-node
                        diagnostics are written (snapshot_MMMMMM.npz, plus a PNG);
* ``checkpoint_every``  wall-clock minutes between checkpoints (DIR/checkpoint.npz,
                        written atomically; also written at the end of every run);
* ``incompressible_advection``  add the C div(u) correction of fullsim.sheet.incompressible
                        (true in the paper's scenes: needed at dt > the paper's).

Outputs in DIR: series.npz (time, centre and corner heights, energies), snapshots,
sheet_final.png (3D sheet coloured by Gaussian curvature), heights.png, checkpoint.npz.
A resumed run (--resume DIR) restores the sheet and its time series with the engine
state, so it continues bit for bit.
"""
import os
import time
from pathlib import Path

import numpy as np

from ..scene import declare_reaction
from ..sections import Section
from ..units import SetupError
from . import plots
from .coupler import SheetCoupler
from .incompressible import IncompressibleAdvection
from .spec import SheetSpec, parse_sheet

OUTPUT_KEYS = {"sample_every": 10.0, "snapshots": [], "checkpoint_every": 10.0, "incompressible_advection": False}
_SPEC_KEYS = {k: f.default if not callable(f.default_factory) else f.default_factory()
              for k, f in SheetSpec.__dataclass_fields__.items() if k != "patches"}
KEYS = dict(_SPEC_KEYS, patch=[], **OUTPUT_KEYS)


def _spec(table):
    t = {k: v for k, v in table.items() if k not in OUTPUT_KEYS and not k.startswith("_")}
    try:
        return parse_sheet(t)
    except (ValueError, KeyError) as e:
        raise SetupError(str(e).strip("'\"")) from None


def prepare(cfg):
    spec = _spec(cfg["sheet"])
    for enz in sorted({p.enzyme for p in spec.patches}):
        declare_reaction(cfg, enz)
    for key in ("sample_every", "checkpoint_every"):
        v = cfg["sheet"][key]
        if not (isinstance(v, (int, float)) and v > 0):
            raise SetupError(f"[sheet] {key} = {v!r}; must be > 0")
    snaps = cfg["sheet"]["snapshots"]
    if any(not (isinstance(s, (int, float)) and s >= 0) for s in snaps):
        raise SetupError(f"[sheet] snapshots = {snaps!r}; need simulated minutes >= 0")


class _Recorder:
    """Monitor: height series, snapshots, wall-clock checkpoints."""

    def __init__(self, sim, coupler, table, ctx):
        self.sim, self.cp, self.ctx = sim, coupler, ctx
        dt = sim.units.dt
        self.every = max(1, int(round(float(table["sample_every"]) / dt)))
        self.snap_steps = sorted({int(round(60.0 * m / dt)) for m in table["snapshots"]})
        self.ckpt_wall = 60.0 * float(table["checkpoint_every"])
        self.last_ckpt = time.perf_counter()
        self.t_start = time.perf_counter()

    def __call__(self, sim):
        self.cp.record(sim.time_step)
        outdir = self.ctx.outdir
        if outdir is not None:
            for s in self.snap_steps:
                if sim.time_step - self.every < s <= sim.time_step and not self._snap_path(s).exists():
                    self.write_snapshot(self._snap_path(s))
            if time.perf_counter() - self.last_ckpt > self.ckpt_wall:
                write_checkpoint(sim, outdir)
                self.last_ckpt = time.perf_counter()
        return False

    def _snap_path(self, step):
        minutes = self.sim.units.time_si(step) / 60.0
        return Path(self.ctx.outdir) / f"snapshot_{minutes:08.2f}min.npz"

    def write_snapshot(self, path):
        snap = self.cp.snapshot()
        t = self.sim.units.time_si(self.sim.time_step)
        np.savez_compressed(path, time_s=t, time_step=self.sim.time_step, **snap)
        plots.sheet_png(snap, self.cp.spec.nodes, t, path.with_suffix(".png"))


def write_checkpoint(sim, outdir):
    tmp = Path(outdir) / "checkpoint.tmp.npz"
    np.savez(tmp, **sim.state())
    os.replace(tmp, Path(outdir) / "checkpoint.npz")   # atomic: a kill never leaves half a file


def attach(sim, table, ctx):
    spec = _spec(table)
    try:
        cp = SheetCoupler(spec, sim)
    except ValueError as e:
        raise SetupError(str(e)) from None
    sim.couplers.append(cp)
    if table["incompressible_advection"] and sim.conc is not None:
        sim.couplers.append(IncompressibleAdvection())
    cp.record(sim.time_step)   # t = 0 row (replaced by the checkpoint's series on --resume)
    rec = _Recorder(sim, cp, table, ctx)
    ctx.monitors.append((rec.every, rec))
    ctx.meta["_sheet_recorder"] = rec


def finish(sim, table, ctx):
    rec = ctx.meta.pop("_sheet_recorder")
    cp = rec.cp
    out = cp.metadata()
    wall = time.perf_counter() - rec.t_start
    out["sheet_timing"] = {"wall_s_since_attach": wall, **cp.timers}
    c, corners = cp.heights()
    out["sheet_final"] = {"time_s": sim.units.time_si(sim.time_step), "centre_height_dx": c,
                          "corner_heights_dx": corners.tolist(), "energies_lu": cp.last_energies}
    if ctx.outdir is not None:
        d = Path(ctx.outdir)
        series = cp.series_arrays(sim.units.dt)
        np.savez(d / "series.npz", **series)
        rec.write_snapshot(d / "snapshot_final.npz")
        plots.heights_png(series, d / "heights.png", cp.lat.r0)
        write_checkpoint(sim, d)
        out["sheet_outputs"] = ["series.npz", "snapshot_final.npz", "snapshot_final.png", "heights.png",
                                "checkpoint.npz"]
    return out


SCENE_SECTION = Section("sheet", KEYS, prepare=prepare, attach=attach, finish=finish)

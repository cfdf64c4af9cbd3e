"""The scene table [sheet]: builds the SheetCoupler and the run's sheet outputs.

Keys: every SheetSpec field (fullsim.sheet.spec; SI units), `patch` (array of tables
{enzyme, i = [first, last], j = [first, last]}, node-index ranges, later ones win),
and the output controls

* ``sample_every``      simulated seconds between samples of the height time series
                        (also the granularity of the wall-clock checkpoint checks);
* ``snapshots``         simulated minutes at which node positions and all per-node
                        diagnostics are written (snapshot_MMMMM.MMmin.npz, plus a PNG), at
                        the time step nearest to each;
* ``snapshot_fields``   also write the fluid at each snapshot: true, all of it (density,
                        velocity, species; SI), fluid_MMMMM.MMmin.npz (fullsim.export reads
                        both); "sections", only the flow and the species on the vertical
                        mid-planes (float32), sections_MMMMM.MMmin.npz, what the figures draw;
* ``checkpoint_every``  wall-clock minutes between checkpoints (DIR/checkpoint.npz,
                        written atomically; also written at the end of every run);
* ``incompressible_advection``  add the C div(u) correction of fullsim.sheet.incompressible
                        (true in the paper's scenes: needed at dt > the paper's).

Outputs in DIR: series.npz (time, centre and corner heights, energies), snapshots,
sheet_final.png (3D sheet coloured by Gaussian curvature), heights.png, checkpoint.npz.
A resumed run (--resume DIR) restores the sheet and its time series with the engine
state, so it continues bit for bit.
"""
import time
from pathlib import Path

import numpy as np

from chemomorph.io import savez_atomic
from chemomorph.trackers import Tracker

from .. import checkpoint
from ..scene import declare_reaction
from ..sections import Section
from ..units import SetupError, Units, check_bool, check_number, is_number, refuse, tau_from_viscosity
from . import plots, shape
from .coupler import SheetCoupler, node_mobility
from .incompressible import IncompressibleAdvection
from .spec import SheetSpec, parse_sheet, to_lattice

OUTPUT_KEYS = {"sample_every": 10.0, "snapshots": [], "checkpoint_every": 10.0, "snapshot_fields": False,
               "incompressible_advection": False}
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
    t = cfg["sheet"]
    spec = _spec(t)
    for enz in sorted({p.enzyme for p in spec.patches}):
        declare_reaction(cfg, enz)
    check_number("sheet", "sample_every", t["sample_every"], lo=0, lo_open=True, unit="simulated s")
    check_number("sheet", "checkpoint_every", t["checkpoint_every"], lo=0, lo_open=True, unit="wall-clock min")
    snaps = t["snapshots"]
    if not (isinstance(snaps, list) and all(is_number(v) and np.isfinite(v) and v >= 0 for v in snaps)):
        refuse("sheet", "snapshots", snaps, "a list of simulated minutes >= 0")
    check_bool("sheet", "incompressible_advection", t["incompressible_advection"])
    v = t["snapshot_fields"]
    if not (isinstance(v, bool) or v == "sections"):   # not `in FIELD_MODES`: 1 == True
        refuse("sheet", "snapshot_fields", v, 'false, true (the whole fluid) or "sections" '
               "(the vertical mid-planes)")
    _check_fit(spec, cfg)


def _check_fit(spec, cfg):
    """The geometry and slip checks of SheetCoupler, from the config alone: they then refuse a sheet
    before the run makes its output directory."""
    d, f = cfg["domain"], cfg["fluid"]
    un = Units(dx=float(d["dx"]), dt=float(d["dt"]), rho0=float(f["rho0"]))
    tau = tau_from_viscosity(un.viscosity(float(f["nu"])))
    try:
        lat = to_lattice(spec, un, tuple(int(n) for n in d["shape"]), tuple(bool(p) for p in d["periodic"]))
        if tau > 0.5:   # otherwise the tau check of build_simulation refuses the scene
            node_mobility(lat, tau)
    except ValueError as e:
        raise SetupError(str(e)) from None


class SheetRecorder(Tracker):
    """The sheet's outputs: height series samples and wall-clock checkpoints; at the end the
    series, the final snapshot, the plots and the sheet's entries of meta.json."""

    def __init__(self, sim, coupler, table, ctx):
        self.cp, self.ctx, self.units = coupler, ctx, sim.units
        self.interval = max(1, int(round(float(table["sample_every"]) / sim.units.dt)))
        self.fields = table["snapshot_fields"]
        self.ckpt_wall = 60.0 * float(table["checkpoint_every"])
        self.last_ckpt = self.t_start = time.perf_counter()

    def start(self, sim, step):
        self.last_ckpt = self.t_start = time.perf_counter()

    def handle(self, sim, step):
        self.cp.record(step)
        if self.ctx.outdir is not None and time.perf_counter() - self.last_ckpt > self.ckpt_wall:
            checkpoint.write(sim, self.ctx.outdir, self.ctx.config, wall_s=self.ctx.wall_s())
            self.last_ckpt = time.perf_counter()

    def shape(self):
        """The sheet's shape now, in the paper's words (fullsim.sheet.shape.classify)."""
        lat = self.cp.lat
        return shape.classify(self.cp.positions, self.cp.spec.nodes, r0=lat.r0_wall, b0=lat.b0)

    def write_snapshot(self, sim, path):
        snap = self.cp.snapshot()
        t = sim.units.time_si(sim.time_step)
        savez_atomic(path, compressed=True, time_s=t, time_step=sim.time_step, nodes=np.array(self.cp.spec.nodes),
                     label=np.array(self.shape()["label"]), **snap)
        plots.sheet_png(snap, self.cp.spec.nodes, t, path.with_suffix(".png"))
        if self.fields == "sections":
            from ..export import write_sections  # VTK-free, but only runs that ask need it
            write_sections(sim, path)
        elif self.fields:
            from ..export import write_fluid_snapshot
            write_fluid_snapshot(sim, path)

    def finish(self, sim, step):
        cp = self.cp
        out = cp.metadata()
        out["sheet_timing"] = {"wall_s_since_attach": time.perf_counter() - self.t_start, **cp.timers}
        c, corners = cp.heights()
        out["sheet_final"] = {"time_s": sim.units.time_si(sim.time_step), "centre_height_dx": c,
                              "corner_heights_dx": corners.tolist(), "energies_lu": cp.last_energies,
                              "shape": self.shape()}
        if self.ctx.outdir is not None:
            d = Path(self.ctx.outdir)
            series = cp.series_arrays(sim.units.dt)
            savez_atomic(d / "series.npz", **series)
            self.write_snapshot(sim, d / "snapshot_final.npz")
            plots.heights_png(series, d / "heights.png", cp.lat.r0_wall)
            out["sheet_outputs"] = ["series.npz", "snapshot_final.npz", "snapshot_final.png", "heights.png"]
        return out


class SnapshotWriter(Tracker):
    """One requested snapshot: the run loop stops at multiples of its time step, and it writes
    at the step itself (once; a resumed run keeps the snapshots already written)."""

    def __init__(self, recorder, step, outdir):
        self.rec, self.step, self.interval = recorder, step, step
        self.path = Path(outdir) / f"snapshot_{recorder.units.time_si(step) / 60.0:08.2f}min.npz"

    def _write(self, sim, step):
        if step == self.step and not self.path.exists():
            self.rec.write_snapshot(sim, self.path)

    def start(self, sim, step):
        self._write(sim, step)   # a snapshot at t = 0

    def handle(self, sim, step):
        self._write(sim, step)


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
    rec = SheetRecorder(sim, cp, table, ctx)
    ctx.trackers.append(rec)
    if ctx.outdir is not None:
        steps = sorted({int(round(60.0 * m / sim.units.dt)) for m in table["snapshots"]})
        ctx.trackers += [SnapshotWriter(rec, s, ctx.outdir) for s in steps]


SCENE_SECTION = Section("sheet", KEYS, prepare=prepare, attach=attach)

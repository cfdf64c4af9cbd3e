"""The result of one lubrication run: times, fields, statistics and why it stopped."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path

import numpy as np

__all__ = ["Solution", "TerminalEvent"]

STATUSES = ("completed", "touchdown", "ceiling", "stopped", "failed")


@dataclass(frozen=True)
class TerminalEvent:
    """A named event that ended the run: where (x/L from the left wall) and when (t~)."""

    name: str
    time: float
    position: float
    value: float  # the height h~ there

    def describe(self) -> str:
        return (f"{self.name} at t~ = {self.time:.6g}, x/L = {self.position:.4f} "
                f"(h~ = {self.value:.4g})")


@dataclass
class Solution:
    """t [n_t]; x [n_x] sheet cell centres and h [n_t, n_x]; xc [n_c] chamber cell centres
    and c [n_t, n_c] (all x in x/L from the left chamber wall).

    ``status`` is one of ``completed``, ``touchdown``, ``ceiling`` (named terminal events),
    ``stopped`` (a tracker ended the run) or ``failed`` (the integrator gave up: ``message``
    says what, where and when).  A run that stops early keeps every output reached, and its
    last row is the last accepted state at ``t[-1]`` (not necessarily a requested output time).
    """

    t: np.ndarray
    x: np.ndarray
    h: np.ndarray
    xc: np.ndarray
    c: np.ndarray
    status: str
    message: str
    method: str
    stats: dict
    event: TerminalEvent | None = None
    variables: dict = field(default_factory=dict)

    def __post_init__(self):
        assert self.status in STATUSES, self.status
        assert self.h.shape == (self.t.size, self.x.size)
        assert self.c.shape == (self.t.size, self.xc.size)

    @property
    def success(self) -> bool:
        return self.status == "completed"

    def arrays(self) -> dict:
        """The arrays written to solution.npz."""
        out = dict(t=self.t, x=self.x, h=self.h, xc=self.xc, c=self.c)
        out.update(self.variables)
        return out

    def summary(self) -> str:
        s = self.stats
        line = (f"{self.method}: {self.status} at t~ = {self.t[-1]:.6g}; steps {s.get('steps')}, "
                f"nfev {s.get('nfev')}, njev {s.get('njev')}, solve {s.get('solve_seconds', 0):.3g} s")
        if self.event is not None:
            line += "; " + self.event.describe()
        elif self.status == "failed":
            line += "; " + self.message
        return line

    def plot(self, title: str = ""):
        """c~ and h~ at every output time (a matplotlib Figure)."""
        from .plotting import profiles_figure
        return profiles_figure(self, title)

    def to_xarray(self, model=None, solver=None, physical=None, time_scale: str = "Ra", **attrs):
        """The solution as an ``xarray.Dataset``: coordinates t (t~), x (sheet cells) and xc
        (chamber cells, both x/L); variables h(t, x) = h/h0 and c(t, xc) = c/C0, plus the
        solver's extra variables (``p`` of the IDA form) on the dimensions their shape matches.

        Attributes (netCDF-legal: numbers and strings): status, message, method, the
        terminal event (``event_*``), the statistics (``stats_*``), the model (``model_*``,
        from the SheetModel given) and the solver options (``solver_*``, from the
        SolverOptions given, else from stats["options"]), and any keyword given.  A nested
        value (list, tuple, dict, dataclass) and None become JSON strings, a bool 0 or 1.

        ``physical`` (a PhysicalParameters; a scene's ``scene.physical``) adds the physical values
        beside the dimensionless ones: the coordinate ``time_s`` (t~ x tau on ``time_scale``),
        ``x_m`` and ``xc_m`` (x/L x L), and the variables ``h_m`` (h~ x h0) and ``c_mol_m3`` (c~ x C0).
        """
        import xarray as xr

        nt, nx, nc = self.t.size, self.x.size, self.xc.size
        data = {"h": (("t", "x"), self.h, {"long_name": "sheet height h/h0", "units": "1"}),
                "c": (("t", "xc"), self.c, {"long_name": "chamber concentration c/C0", "units": "1"})}
        for name, a in self.variables.items():
            a = np.asarray(a)
            dims = {(nt, nx): ("t", "x"), (nt, nc): ("t", "xc")}.get(a.shape)
            data[name] = (dims or tuple(f"{name}_dim{k}" for k in range(a.ndim)), a)
        coords = {"t": ("t", self.t, {"long_name": "time t~ (dimensionless)", "units": "1"}),
                  "x": ("x", self.x, {"long_name": "sheet cell centre x/L", "units": "1"}),
                  "xc": ("xc", self.xc, {"long_name": "chamber cell centre x/L", "units": "1"})}
        ds = xr.Dataset(data, coords=coords, attrs=run_attributes(self, model, solver, attrs))
        return with_physical(ds, physical, time_scale)

    def to_netcdf(self, path, model=None, solver=None, **attrs):
        """Write :meth:`to_xarray` to ``path`` as netCDF3 (xarray's scipy engine); returns path.

        netCDF3 through scipy: no C library beyond scipy (already a dependency), and the
        classic format that every netCDF reader opens; the fields are float64, which it holds.
        """
        return write_netcdf(self.to_xarray(model, solver, **attrs), path)


def with_physical(ds, physical, time_scale: str = "Ra"):
    """ds with the physical coordinates and fields beside the dimensionless ones (Solution.to_xarray);
    ds itself when physical is None."""
    if physical is None:
        return ds
    tau = physical.time_scale(time_scale)
    coords = {"time_s": ("t", ds["t"].values * tau, {"long_name": f"time (t~ x tau_{time_scale})", "units": "s"})}
    for name in ("x", "y", "xc", "yc"):
        if name in ds.coords:
            coords[f"{name}_m"] = (name, ds[name].values * physical.L, {"long_name": f"{name} x L", "units": "m"})
    ds = ds.assign_coords(coords)
    ds["h_m"] = ds["h"] * physical.h0
    ds["h_m"].attrs = {"long_name": "sheet height h~ x h0", "units": "m"}
    ds["c_mol_m3"] = ds["c"] * physical.concentration_scale
    ds["c_mol_m3"].attrs = {"long_name": "chamber concentration c~ x C0", "units": "mol/m^3"}
    ds.attrs["time_scale"] = time_scale
    ds.attrs["tau_s"] = tau
    return ds


def run_attributes(sol, model=None, solver=None, attrs=None) -> dict:
    """The netCDF attributes of a run: status, message, method, the terminal event (event_*), the
    statistics (stats_*), the model (model_*), the solver options (solver_*: `solver`, else
    stats["options"]) and `attrs`."""
    flat = {"status": sol.status, "message": sol.message, "method": sol.method}
    if sol.event is not None:
        flat.update(_flatten("event", asdict(sol.event)))
    stats = dict(sol.stats)
    options = stats.pop("options", None)
    flat.update(_flatten("stats", stats))
    if model is not None:
        flat.update(_flatten("model", asdict(model)))
    if solver is not None or options is not None:
        flat.update(_flatten("solver", asdict(solver) if solver is not None else options))
    flat.update({k: _attr(v) for k, v in (attrs or {}).items()})
    return flat


def write_netcdf(ds, path) -> Path:
    """ds to path as netCDF3 (xarray's scipy engine), atomically; returns path."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")   # same folder: os.replace is atomic
    ds.to_netcdf(tmp, engine="scipy", format="NETCDF3_64BIT")
    os.replace(tmp, path)
    return path


_INT32 = 2**31 - 1


def _attr(v):
    """A netCDF3 attribute value: int (int32 range), float, str; bool -> 0/1; anything else -> JSON."""
    if is_dataclass(v) and not isinstance(v, type):
        v = asdict(v)
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (int, np.integer)):
        return int(v) if abs(int(v)) <= _INT32 else float(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, str):
        return v
    return json.dumps(v, default=lambda o: o.tolist() if isinstance(o, (np.ndarray, np.generic)) else str(o))


def _flatten(prefix, d):
    return {f"{prefix}_{k}": _attr(v) for k, v in d.items()}

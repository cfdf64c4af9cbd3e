"""The Python entry points of the lubrication model, one signature for both geometries.

    import lubrication as lub

    scene = lub.load_scene("fig6")                  # a built-in scene or a TOML path
    sol = lub.solve(scene.model, scene.n, scene.times)
    print(sol.summary())
    fig = sol.plot()                                # matplotlib Figure: c~ and h~ at the output times
    ds = sol.to_xarray(physical=scene.physical, time_scale=scene.time_scale)   # t in s, x in m beside t~, x/L

The same ``solve`` runs a :class:`~lubrication.plate.PlateModel` (the 2D plate, ``n`` cells per chamber
side) and a :class:`~lubrication.model.SheetModel` (the 1D strip, ``n`` cells per chamber length).
"""
from __future__ import annotations

import contextlib
from pathlib import Path

from chemomorph.config import as_sets, toml_value

from .options import SolverOptions
from .plate import PlateModel

__all__ = ["as_options", "load_scene", "run_scene", "solve", "sweep"]


def as_options(options, plate: bool = False) -> SolverOptions:
    """SolverOptions from None (the geometry's default), a SolverOptions, or a dict of its fields (an
    unknown key is refused by name).

    >>> as_options({"method": "ida", "rtol": 1e-8}).rtol
    1e-08
    """
    if options is None:
        return SolverOptions(method="ida", linsolver="gmres") if plate else SolverOptions()
    if isinstance(options, SolverOptions):
        return options
    if isinstance(options, dict):
        base = {"method": "ida", "linsolver": "gmres"} if plate else {}
        return SolverOptions.from_dict({**base, **options})
    raise TypeError(f"options = {options!r}: give a SolverOptions, a dict of its fields or None")


def load_scene(scene: str | Path, sets=()):
    """A scene (built-in name or TOML path) with overrides as a list of 'KEY=VALUE', a dict or one string.

    >>> load_scene("fig6", {"Ra": 2.0}).model.Ra
    2.0
    """
    from .scene import load_scene as _load
    return _load(str(scene), as_sets(sets))


def solve(model, n: int, t_out, options=None, trackers=()):
    """Integrate a SheetModel (1D, ``n`` cells per chamber length) or a PlateModel (2D, ``n`` x ``n``)
    from rest to the output times ``t_out`` (t~).  ``options``: a SolverOptions, a dict of its fields or
    None (CVODE for 1D; IDA with the block-preconditioned GMRES for the plate).  Returns a Solution
    (1D) or a PlateSolution (2D): t, the fields, ``status``, ``message`` and ``stats``.

    >>> from lubrication import SheetModel, Patch
    >>> sol = solve(SheetModel(patches=(Patch(0.3, 0.7),)), 64, [0.004])
    >>> sol.status
    'completed'
    """
    plate = isinstance(model, PlateModel)
    opts = as_options(options, plate)
    if plate:
        from .plate_solver import solve_plate
        return solve_plate(model, n, t_out, opts, trackers=trackers)
    from .solvers import solve as _solve
    return _solve(model, n, t_out, opts, trackers=trackers)


def run_scene(scene, sets=(), out=None, progress: bool = False, netcdf: bool = False) -> list:
    """Every run of a scene (a name, a path or a loaded scene): [(label, solution)], written under
    ``out`` as ``python -m lubrication run`` writes them when given.

    Example::

        (label, sol), = run_scene("fig6", {"Ra": 2.0}, out="out/fig6-Ra2")   # solution.npz, meta.json, plots
    """
    from .cli import run_scene as _run
    if isinstance(scene, (str, Path)):
        scene = load_scene(scene, sets)
    elif sets:
        raise ValueError("sets: give them with a scene name or path, not with a scene already loaded")
    return _run(scene, Path(out) if out is not None else None, progress=progress, netcdf=netcdf)


def sweep(scene: str, grids, sets=(), out=None, workers: int | None = None, progress: bool = False,
          plots: bool = False):
    """A parameter sweep (``python -m lubrication sweep``) on threads in this process, so a plain script
    needs no ``if __name__ == "__main__":`` guard.  ``grids``: 'KEY=V1,V2,...' strings, or a dict
    {KEY: [values]}.  Returns a pandas DataFrame, one row per point (its inputs, status and measures);
    results.csv is written under ``out`` (default out/sweeps/SCENE).

    Example::

        df = sweep("fig6", {"Ra": [0.5, 1.0, 2.0]}, sets={"n_chamber": 128})
        df.plot(x="Ra", y="max_abs_h_minus_1", logx=True)
    """
    import pandas as pd

    from .sweeps import sweep as _sweep
    if isinstance(grids, dict):
        grids = [f"{k}={','.join(toml_value(v) for v in vals)}" for k, vals in grids.items()]
    elif isinstance(grids, str):
        grids = [grids]
    res = _sweep(str(scene), list(grids), as_sets(sets), out=out, workers=workers, progress=progress,
                 plots=plots, processes=False, log=lambda s: None)
    rows = [res.results.rows[i] for i in res.order if i in res.results.rows]
    df = pd.DataFrame(rows)
    for col in df.columns:   # the rows hold the CSV's strings: numbers back to numbers
        with contextlib.suppress(ValueError, TypeError):
            df[col] = pd.to_numeric(df[col])
    return df

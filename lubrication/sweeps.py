"""Parameter sweeps of the lubrication model on Dask.

``python -m lubrication sweep SCENE --grid KEY=V1,V2,... [--grid KEY2=...] [--set KEY=VALUE]
[--out DIR] [--workers N] [--scheduler ADDRESS] [--batch K] [--colour WHAT]``

Every combination of the grids is one run of SCENE with the fixed ``--set`` overrides and
then the point's values (KEY: any key ``--set`` accepts, lubrication.scene).  Range forms:
``KEY=lin:A:B:N`` (N evenly spaced values), ``KEY=log:A:B:N`` (N log-spaced values).  All
points are loaded (and their grids built) before the first run; a bad value is refused
with its key and value named (exit 2) and nothing runs.

Outputs in DIR (default out/sweeps/<scene>):

* ``results.csv``: one row per point: ``id`` (hash of the point's values, the name of its
  folder), the swept keys as given, ``status`` (completed | touchdown | ceiling | failed),
  ``t_reached`` (t~ of the last state), ``event_x`` (x/L of the touchdown / ceiling
  contact, empty otherwise), ``max_abs_h_minus_1`` (max |h~ - 1| of the final profile; for a plate
  scene, lubrication.plate_scene, the profile is the sheet's middle line in y),
  ``n_peaks`` (interior maxima of the final h~ with a prominence of at least
  :data:`PEAK_PROMINENCE` = 5 % of the final profile's range, max h~ - min h~, by
  ``scipy.signal.find_peaks``; 0 for a flat profile), ``solve_seconds`` (the integration
  alone), ``solution`` and ``meta`` (runs/<id>/solution.npz, meta.json, as written by
  ``python -m lubrication run``), ``message``.
* ``phase.png``: the outcome over the first two swept keys (colour: touchdown time, i.e.
  ``t_reached``, when any point touched down, else ``max_abs_h_minus_1``; marker: status);
  with one key, that quantity against the key.
* ``profiles.png`` (one-key sweeps): the final h~(x) of every value (the kind of Fig S5).

Resume: the same command again runs only the points without a row (a point's worker also
leaves runs/<id>/row.json the moment it ends, which a rerun takes first), and prints
``N done, M to run``.  results.csv is replaced atomically after each finished task.

Throughput: a LocalCluster of ``--workers`` processes with one thread each; every worker
compiles (or loads) the Numba kernels once before the points are submitted, and the points
go out several to a task (``--batch``).  ``python -m lubrication.studies.sweep_bench``
measures runs per second (docs/sweeps.md).
"""

from __future__ import annotations

import functools
import sys
import time
from pathlib import Path

import numpy as np

from chemomorph import sweep as engine

from .scene import load_scene

__all__ = ["COLUMNS", "PEAK_PROMINENCE", "main", "run_points", "sweep", "validate_point",
           "count_peaks"]

PEAK_PROMINENCE = 0.05   # of max(h~) - min(h~) of the final profile
COLUMNS = ["status", "t_reached", "event_x", "max_abs_h_minus_1", "n_peaks", "solve_seconds",
           "solution", "meta", "run_dir", "message"]
_GEOMETRY_CHECKED: set = set()
_GEOMETRY = ("sheet_start", "sheet_end", "patches", "sheet_ends")   # what Discretisation checks


def count_peaks(h: np.ndarray, prominence: float = PEAK_PROMINENCE) -> int:
    """Interior maxima of h with a prominence >= ``prominence`` x (max h - min h)."""
    from scipy.signal import find_peaks

    span = float(np.max(h) - np.min(h))
    if not np.isfinite(span) or span <= 0:
        return 0
    return int(find_peaks(h, prominence=prominence * span)[0].size)


def validate_point(scene: str, sets: list[str]) -> None:
    """Load the scene of one point and build its grid (geometry checks) once per geometry."""
    from .discretisation import Discretisation

    sc = load_scene(scene, sets)
    if len(sc.runs) != 1:
        raise ValueError(f"scene {sc.name!r} has {len(sc.runs)} runs (a [sweep] table): a sweep "
                         "point must be one run; sweep that parameter with --grid instead")
    model = sc.runs[0][1]
    if _is_plate(model):
        from .plate_discretisation import PlateDiscretisation
        key = (sc.n, repr((model.width, model.sheet, model.patches, model.masks)))
        build = PlateDiscretisation
    else:
        key = (sc.n_chamber, repr([getattr(model, k) for k in _GEOMETRY]))
        build = Discretisation
    if key not in _GEOMETRY_CHECKED:
        build(model, sc.n_chamber)
        _GEOMETRY_CHECKED.add(key)


def _is_plate(model) -> bool:
    from .plate import PlateModel
    return isinstance(model, PlateModel)


def warm() -> float:
    """Worker warm-up: compile (or load from cache) the Numba kernels, then one tiny CVODE run
    (imports scikit-sundae and builds its first solver), so that no point pays for either."""
    import tempfile

    from .cli import write_solution
    from .flow import reconstruct_flow  # noqa: F401 - imported here, not in the first point
    from .scene import load_scene as _load
    from .solvers import compile_kernels, solve
    t0 = time.perf_counter()
    compile_kernels()
    sc = _load("fig6", ["n_chamber=32", "t_end=1e-4", "outputs=[1e-4]",
                        "sheet_start=0.25", "sheet_end=0.75", "patches=[[0.375,0.625]]"])
    model = sc.runs[0][1]
    sol = solve(model, sc.n_chamber, sc.times, sc.solver)
    count_peaks(sol.h[-1] + np.linspace(0, 1, sol.h.shape[1]))   # imports scipy.signal
    with tempfile.TemporaryDirectory() as tmp:
        write_solution(sol, model, sc, Path(tmp), plots=False)
    return time.perf_counter() - t0


def _one(scene: str, item: dict) -> dict:
    from .cli import write_solution
    from .discretisation import Discretisation
    from .flow import reconstruct_flow
    from .solvers import solve

    run_dir = Path(item["run_dir"])
    row = dict(id=item["id"])
    try:
        sc = load_scene(scene, item["sets"])
        _, model = sc.runs[0]
        if _is_plate(model):   # the 2D model: peaks counted on the sheet's middle line y = y_mid
            from .cli import write_plate_solution
            from .plate_solver import solve_plate
            sol = solve_plate(model, sc.n, sc.times, sc.solver)
            write_plate_solution(sol, model, sc, run_dir, plots=False)
            h = sol.h[-1][:, sol.y.size // 2]
        else:
            sol = solve(model, sc.n_chamber, sc.times, sc.solver)
            flow = None
            if sc.flow:
                flow = reconstruct_flow(Discretisation(model, sc.n_chamber), sol.h[-1], sol.c[-1])
            write_solution(sol, model, sc, run_dir, flow, plots=False)
            h = sol.h[-1]
        row.update(status=sol.status, t_reached=float(sol.t[-1]),
                   event_x=sol.event.position if sol.event is not None else "",
                   max_abs_h_minus_1=float(np.max(np.abs(h - 1.0))), n_peaks=count_peaks(h),
                   solve_seconds=float(sol.stats["solve_seconds"]),
                   solution=str(Path("runs") / item["id"] / "solution.npz"),
                   meta=str(Path("runs") / item["id"] / "meta.json"),
                   message=sol.message)
    except Exception as exc:   # noqa: BLE001 - a point that raises is a 'failed' row
        row.update(status="failed", message=f"{type(exc).__name__}: {exc}")
    run_dir.mkdir(parents=True, exist_ok=True)
    engine.write_json_atomic(run_dir / "row.json", row)
    return row


def run_points(items: list[dict], scene: str) -> list[dict]:
    """Dask task: run a batch of points on one worker, one after the other."""
    return [_one(scene, it) for it in items]


# --------------------------------------------------------------------- plots
def plot_phase(rows: list[dict], grids, path: Path, colour: str = "auto", title: str = "") -> str:
    """Outcome map (chemomorph.sweep.plot_phase); returns the colour used."""
    if colour == "auto":
        colour = "touchdown" if any(r.get("status") == "touchdown" for r in rows) else "amplitude"
    if colour == "touchdown":
        qty, label = "t_reached", "t~ reached (touchdown time; t_end if none)"
    else:
        qty, label = "max_abs_h_minus_1", "max |h~ - 1| at the end"
    engine.plot_phase(rows, grids, path, qty, label, title)
    return colour


def plot_profiles(rows: list[dict], grid, out: Path, path: Path, title: str = "") -> None:
    """Final h~(x) of every value of a one-key sweep."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    by = {r.get(grid.key): r for r in rows}
    for t in grid.texts:
        r = by.get(t)
        if r is None or not r.get("solution"):
            continue
        try:
            with np.load(out / r["solution"]) as z:
                x, h, tt = z["x"], z["h"], z["t"]
            if h.ndim == 3:   # a plate: the sheet's middle line in y
                h = h[:, :, h.shape[2] // 2]
        except OSError:
            continue
        v = engine._literal(t)
        shown = f"{v:.4g}" if isinstance(v, float) else t
        ax.plot(x, h[-1], label=f"{grid.key} = {shown} ({r['status']}, t~ = {tt[-1]:.3g})")
    ax.set_xlabel("x / L")
    ax.set_ylabel("final sheet height h~")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)


# --------------------------------------------------------------------- driver
def sweep(scene: str, grids: list[str], sets: list[str] = (), out: Path | None = None,
          workers: int | None = None, scheduler: str | None = None, batch: int | None = None,
          progress: bool = True, colour: str = "auto", plots: bool = True, processes: bool = True,
          log=print) -> engine.SweepOutcome:
    """Run the sweep (see the module docstring); raises engine.SweepError on a refused sweep."""
    gs = [engine.parse_grid(g) for g in grids]
    if not gs:
        raise engine.SweepError("give at least one --grid KEY=VALUES")
    name = Path(scene).stem if scene.endswith(".toml") else scene
    out = Path(out) if out is not None else Path("out/sweeps") / name
    spec = engine.SweepSpec(kind="lubrication", scene=scene, sets=list(sets), grids=gs, out=out,
                            columns=COLUMNS, validate=functools.partial(validate_point, scene),
                            task=functools.partial(run_points, scene=scene), warm=warm)
    res = engine.drive(spec, workers=workers, scheduler=scheduler, batch=batch, progress=progress,
                       processes=processes, log=log)
    rows = [res.results.rows[i] for i in res.order if i in res.results.rows]
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    if res.n_run:
        log(f"ran {res.n_run} points in {res.run_seconds:.2f} s on {res.slots} worker thread(s) "
            f"({res.n_run / max(res.run_seconds, 1e-9):.1f} runs/s)")
    log("status: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f"; {out / 'results.csv'}")
    if plots and rows:
        title = f"{name}: " + " x ".join(g.key for g in gs[:2])
        plot_phase(rows, gs, out / "phase.png", colour=colour, title=title)
        if len(gs) == 1:
            plot_profiles(rows, gs[0], out, out / "profiles.png", title=name)
    return res


def add_arguments(p) -> None:
    engine.add_common_arguments(p)
    p.add_argument("--colour", choices=("auto", "touchdown", "amplitude"), default="auto",
                   help="phase.png colour: touchdown time (t_reached) or max|h~-1|; auto: "
                        "touchdown time if any point touched down")


def main(args) -> int:
    try:
        sweep(args.scene, args.grid, args.set, args.out, workers=args.workers,
              scheduler=args.scheduler, batch=args.batch, progress=not args.no_progress,
              colour=args.colour)
    except engine.SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except engine.WarmupError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    return 0

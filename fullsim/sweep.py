"""Parameter sweeps of the 3D model on Dask.

``python -m fullsim sweep SCENE --grid KEY=V1,V2,... [--grid KEY2=...] [--set KEY=VALUE]
[--out DIR] [--workers N] [--threads-per-run T] [--scheduler ADDRESS] [--until MINUTES]``

Every combination of the grids is one full run (``fullsim.scene.run``) of SCENE with the
fixed ``--set`` overrides, the point's values and ``scene.threads=T``, in DIR/runs/<id>/
(id: hash of the point's values).  KEY is any key ``--set`` accepts; range forms
``KEY=lin:A:B:N`` and ``KEY=log:A:B:N`` as in ``python -m lubrication sweep``.  Every point
is loaded and checked (``load_scene``: keys, types, ranges; the step count) before the first
run; a bad value is refused with its key and value named (exit 2) and nothing runs.

``--until MINUTES`` is a wall-clock limit of the whole sweep: a run still going then stops
with a checkpoint (status ``unfinished``), points not started are left for later, and the
same command again resumes each unfinished point from its DIR/runs/<id>/checkpoint.npz.

DIR/results.csv, one row per point: ``id``, the swept keys, ``status`` (completed |
unfinished | failed), ``time_s`` (simulated seconds reached), ``time_step``; for sheet
scenes ``centre_height_dx``, ``corner_heights_dx`` (the four corners, ';'-separated),
``corner_max_dx``, ``label`` (fullsim.sheet.shape, the paper's words) at the end,
``centre_dx@Mmin``, ``corner_max_dx@Mmin``, ``label@Mmin`` at every snapshot
(DIR/runs/<id>/snapshot_*min.npz: node positions in lattice units, floor at z = 0, heights by
fullsim.sheet.diagnostics.heights) and ``held`` (the end's label also 60 min before the end, and
not ``lifted``; empty without that snapshot); for the cavity scene its Nusselt numbers;
``wall_seconds`` (over every resume), ``mlups``, ``run_dir``, ``message``.
DIR/phase.png: final centre height over the first two swept keys, marker = status.

Default placement on this 2-core machine (``--workers`` / ``--threads-per-run`` unset):
:data:`DEFAULT_WORKERS` runs at a time with :data:`DEFAULT_THREADS` Numba thread(s) each.
Measured with ``python -m fullsim.sweep --compare`` (fig2b, scene.duration = 30 s = 1797
steps, a 2 x 2 grid over sheet.excess_density = 0.0016, 0.003 x species.H2O2.C_init = 40, 47,
the machine shared with other jobs, load average 3.3): 2 runs x 1 thread finished the four
points in 122.9 s, 1 run x 2 threads in 175.3 s (docs/sweeps.md).  The heights agree to the
last digit between the two.  A worker process must run one point at a time (one Dask thread):
a run draws its PNGs with matplotlib, which must not run in two threads of one process.
"""

from __future__ import annotations

import functools
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from chemomorph import sweep as engine

__all__ = ["sweep", "run_points", "validate_point", "snapshot_heights", "main"]

DEFAULT_WORKERS = 2      # two runs side by side ...
DEFAULT_THREADS = 1      # ... with one Numba thread each (measured: docs/sweeps.md)
COLUMNS = ["status", "time_s", "time_step", "centre_height_dx", "corner_heights_dx",
           "corner_max_dx", "wall_seconds", "mlups", "run_dir", "message"]


def validate_point(scene: str, sets: list[str]) -> None:
    """Keys, types and ranges (load_scene), each table's own checks (its ``prepare``, on a
    copy: e.g. the [sheet] values) and the step count of one point; builds no lattice."""
    import copy

    from .scene import build_units, builtin_sections, load_scene, section_for, total_steps

    cfg = load_scene(scene, sets)
    total_steps(cfg, build_units(cfg))
    trial = copy.deepcopy(cfg)
    builtins = builtin_sections()
    for name in list(trial):
        if not name.startswith("_"):
            sec = section_for(name, builtins)
            if sec.prepare:
                sec.prepare(trial)


def warm(scene: str, sets: list[str]) -> float:
    """Worker warm-up: two steps of the first point's scene (compiles or loads the kernels)."""
    import tempfile

    from .scene import load_scene, run
    t0 = time.perf_counter()
    cfg = load_scene(scene, list(sets) + ["scene.steps=2", "scene.progress=false"])
    with tempfile.TemporaryDirectory() as tmp:
        run(cfg, tmp, progress=False)
    return time.perf_counter() - t0


def snapshot_heights(run_dir: Path, nodes) -> dict:
    """{minutes: (centre, corners)} from run_dir/snapshot_*min.npz (lattice units); the minutes
    as the file is named (two decimals)."""
    return {m: (c, cs) for m, (c, cs, _) in _snapshots(run_dir, nodes).items()}


def _snapshots(run_dir: Path, nodes) -> dict:
    """{minutes: (centre, corners, label)}; the label as the snapshot stored it, or classified
    from its positions (fullsim.sheet.shape) for a snapshot written without one."""
    from .sheet import shape
    from .sheet.diagnostics import heights

    out = {}
    for f in sorted(Path(run_dir).glob("snapshot_*min.npz")):
        try:
            minutes = float(f.name[len("snapshot_"):-len("min.npz")])
            with np.load(f) as z:
                pos = z["positions"]
                label = str(z["label"]) if "label" in z.files else None
        except (OSError, ValueError, KeyError):
            continue
        if label is None:
            label = shape.classify(pos, nodes)["label"]
        out[minutes] = (*heights(pos, int(nodes[0]), int(nodes[1])), label)
    return out


def held(labels: dict, t_end_min: float, window_min: float = 60.0) -> bool | None:
    """A shape is held when the snapshot `window_min` before the end carries the same label as the
    end and it is not ``lifted``; None when either snapshot is missing."""
    end = labels.get(round(t_end_min, 2))
    before = labels.get(round(t_end_min - window_min, 2))
    if end is None or before is None:
        return None
    return end == before and end != "lifted"


def _row(meta: dict, cfg: dict, run_dir: Path) -> dict:
    stopped = meta.get("stopped_by")
    row = dict(status="unfinished" if stopped in ("until", "stop file") else "completed",
               time_s=meta.get("time_s"), time_step=meta.get("time_step"),
               wall_seconds=meta.get("timing", {}).get("wall_total_s"),
               mlups=meta.get("timing", {}).get("mlups"), message=f"stopped by {stopped}")
    fin = meta.get("sheet_final")
    if fin:
        corners = [float(c) for c in fin["corner_heights_dx"]]
        row.update(centre_height_dx=float(fin["centre_height_dx"]),
                   corner_heights_dx=";".join(f"{c:.6g}" for c in corners),
                   corner_max_dx=max(corners))
        row["label"] = fin.get("shape", {}).get("label")
        labels = {}
        for m, (c, cs, lab) in _snapshots(run_dir, cfg["sheet"]["nodes"]).items():
            row[f"centre_dx@{m:g}min"] = float(c)
            row[f"corner_max_dx@{m:g}min"] = float(np.max(cs))
            row[f"label@{m:g}min"] = lab
            labels[round(m, 2)] = lab
        if row["status"] == "completed" and meta.get("time_s") is not None:
            row["held"] = held(labels, float(meta["time_s"]) / 60.0)
    for k in ("nusselt_hot", "nusselt_cold"):
        if k in meta:
            row[k] = meta[k]
    return row


def _one(scene: str, item: dict) -> dict:
    from .scene import load_scene, run

    run_dir = Path(item["run_dir"])
    row = dict(id=item["id"])
    deadline = item.get("deadline")
    until = None
    if deadline is not None:
        until = (deadline - time.time()) / 60.0
        if until <= 0:
            return dict(row, status="unfinished", message="not started: the sweep's --until passed")
    try:
        cfg = load_scene(scene, item["sets"])
        resume = run_dir if (run_dir / "checkpoint.npz").exists() else None
        run_dir.mkdir(parents=True, exist_ok=True)
        note = ""
        try:
            _, meta = run(cfg, run_dir, until_minutes=until, resume=resume, progress=False)
        except Exception as exc:   # noqa: BLE001 - an unusable checkpoint: start the point afresh
            if resume is None:
                raise
            note = f"; its checkpoint was not usable ({type(exc).__name__}: {exc}), started afresh"
            cfg = load_scene(scene, item["sets"])
            _, meta = run(cfg, run_dir, until_minutes=until, resume=None, progress=False)
        row.update(_row(meta, cfg, run_dir))
        row["message"] = " ".join((row["message"] + note).split())
    except Exception as exc:   # noqa: BLE001 - a point that raises is a 'failed' row
        row.update(status="failed", message=" ".join(f"{type(exc).__name__}: {exc}".split()))
    run_dir.mkdir(parents=True, exist_ok=True)
    engine.write_json_atomic(run_dir / "row.json", row)
    return row


def run_points(items: list[dict], scene: str) -> list[dict]:
    """Dask task: the points of a batch one after the other on one worker."""
    return [_one(scene, it) for it in items]


def sweep(scene: str, grids: list[str], sets: list[str] = (), out: Path | None = None,
          workers: int | None = None, threads_per_run: int | None = None,
          scheduler: str | None = None, until: float | None = None, batch: int | None = None,
          progress: bool = True, plots: bool = True, processes: bool = True, warm_up: bool = True,
          log=print) -> engine.SweepOutcome:
    gs = [engine.parse_grid(g) for g in grids]
    if not gs:
        raise engine.SweepError("give at least one --grid KEY=VALUES")
    if until is not None and not (math.isfinite(until) and until > 0):
        raise engine.SweepError(f"--until {until!r} is not allowed: it must be a finite number > 0 "
                                "(wall-clock minutes)")
    for k in (g.key for g in gs):
        if k in ("scene.threads", "threads"):
            raise engine.SweepError(f"--grid {k}: set the threads of a run with --threads-per-run")
    if workers is None and scheduler is None:
        workers = DEFAULT_WORKERS
    T = int(threads_per_run or DEFAULT_THREADS)
    if T < 1:
        raise engine.SweepError(f"--threads-per-run {T} is not allowed: it must be >= 1")
    name = Path(scene).stem if scene.endswith(".toml") else scene
    out = Path(out) if out is not None else Path("out/sweeps") / name
    # how a point runs, not what it computes: kept out of sweep.json and the ids
    control = [f"scene.threads={T}", "scene.progress=false"]
    deadline = None if until is None else time.time() + 60.0 * until
    task = functools.partial(_run_with_deadline, scene=scene, deadline=deadline, control=control)
    first = list(sets) + engine.assignments(engine.expand(gs)[0]) + control
    spec = engine.SweepSpec(kind="fullsim", scene=scene, sets=list(sets), grids=gs, out=out,
                            columns=COLUMNS, validate=functools.partial(validate_point, scene),
                            task=task, warm=functools.partial(warm, scene, first) if warm_up else None,
                            redo=("unfinished",))
    res = engine.drive(spec, workers=workers, scheduler=scheduler, batch=batch or 1,
                       progress=progress, processes=processes, log=log)
    rows = [res.results.rows[i] for i in res.order if i in res.results.rows]
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    if res.n_run:
        log(f"ran {res.n_run} points in {res.run_seconds:.1f} s ({res.slots} at a time, "
            f"{T} thread(s) each)")
    log("status: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f"; {out / 'results.csv'}")
    if plots and rows and any(r.get("centre_height_dx") not in (None, "") for r in rows):
        engine.plot_phase(rows, gs, out / "phase.png", "centre_height_dx",
                          "final centre height (dx above the floor)", title=f"{name}: "
                          + " x ".join(g.key for g in gs[:2]))
    return res


def _run_with_deadline(items, scene, deadline, control=()):
    return run_points([dict(it, deadline=deadline, sets=list(it["sets"]) + list(control))
                       for it in items], scene)


def add_arguments(p) -> None:
    engine.add_common_arguments(p, batch_default="1")
    p.add_argument("--threads-per-run", type=int, default=None, metavar="T",
                   help=f"Numba threads of each run (scene.threads; default {DEFAULT_THREADS}, "
                        f"with {DEFAULT_WORKERS} runs at a time on a LocalCluster)")
    p.add_argument("--until", type=float, default=None, metavar="MINUTES",
                   help="wall-clock limit of the whole sweep: running points stop with a "
                        "checkpoint (status unfinished) and resume on the next invocation")


def main(args) -> int:
    from .units import SetupError
    try:
        sweep(args.scene, args.grid, args.set, args.out, workers=args.workers,
              threads_per_run=args.threads_per_run, scheduler=args.scheduler, until=args.until,
              batch=args.batch, progress=not args.no_progress)
    except (engine.SweepError, SetupError) as exc:
        print("error: " + " ".join(str(exc).split()), file=sys.stderr)
        return 2
    except engine.WarmupError as exc:
        print("error: " + " ".join(str(exc).split()), file=sys.stderr)
        return 3
    return 0


# --------------------------------------------------------------------- default placement study
def compare(grid=("sheet.excess_density=0.0016,0.003", "species.H2O2.C_init=40,47"),
            sets=("scene.duration=30",), scene="fig2b", out: Path = Path("out/sweep_compare"),
            log=print) -> dict:
    """Wall seconds of the same small grid with 2 runs x 1 thread and 1 run x 2 threads."""
    import json
    import shutil

    res = {}
    for label, (w, t) in {"2 runs x 1 thread": (2, 1), "1 run x 2 threads": (1, 2)}.items():
        d = out / label.replace(" ", "_")
        shutil.rmtree(d, ignore_errors=True)
        t0 = time.perf_counter()
        r = sweep(scene, list(grid), list(sets), d, workers=w, threads_per_run=t, progress=False,
                  plots=False, log=lambda *a: None)
        res[label] = dict(workers=w, threads=t, run_s=r.run_seconds, warm_s=r.warm_seconds,
                          total_s=time.perf_counter() - t0, points=r.n_run,
                          statuses=sorted({x["status"] for x in r.results.rows.values()}))
        log(f"{label}: {r.n_run} points in {r.run_seconds:.1f} s (warm-up {r.warm_seconds:.1f} s)")
    res["load_average"] = os.getloadavg()
    res["grid"], res["sets"], res["scene"] = list(grid), list(sets), scene
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.json").write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    if "--compare" in sys.argv:
        compare()
    else:
        print("python -m fullsim sweep ...  (python -m fullsim.sweep --compare: placement study)")

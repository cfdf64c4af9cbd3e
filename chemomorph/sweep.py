"""Model-free machinery of the parameter sweeps (``python -m lubrication sweep``,
``python -m fullsim sweep``): grids, the results file, the Dask client and the run loop.

Why here: the two models do not import each other (``fullsim`` never imports
``lubrication``), and ``chemomorph`` is the package of pieces both share without knowing
the physics.  This module imports neither model, so ``lubrication.sweeps`` and
``fullsim.sweep`` both build on it with no dependency between the model packages.

Pieces
------
* :func:`parse_grid` / :func:`expand`: ``KEY=V1,V2,...`` (TOML literals; commas inside
  ``[...]`` or ``{...}`` do not split), ``KEY=lin:A:B:N`` (N evenly spaced values from A to
  B) and ``KEY=log:A:B:N`` (N log-spaced values, A, B > 0); every combination of the grids.
* :func:`point_id`: a stable 12-hex-digit hash of a point's (key, value) pairs, so a point
  keeps its id and run folder when grids are reordered or extended.
* :class:`Results`: ``DIR/results.csv``, rewritten whole to a temporary file, fsync'ed and
  moved over the old one with ``os.replace`` after every finished batch: a kill at any moment
  leaves the previous complete file.  Workers also leave ``DIR/runs/<id>/row.json``
  (written the same way) as soon as a point ends; a rerun takes the rows written after the
  last results.csv (those the killed client never recorded), so a kill loses at most the
  points still running.  A row deleted from results.csv by hand is run again.
* :func:`open_client`: a ``distributed.LocalCluster`` (processes, one thread per worker) or
  the cluster of a running scheduler (``--scheduler ADDRESS``); the same code drives both.
  Workers must see the same file system as the client (the run folders are written by them).
* :func:`run_batches`: submits the points in batches (several points per task cuts the
  scheduler's per-task cost), collects them with ``as_completed`` and shows a tqdm bar.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .io import write_text_atomic

__all__ = ["Grid", "parse_grid", "expand", "point_id", "assignments", "Results", "SweepError",
           "WarmupError", "open_client", "run_batches", "check_sweep_record", "write_json_atomic",
           "read_run_row", "auto_batch", "plot_phase", "MARKERS", "GRID_HELP", "add_common_arguments", "float_text"]

GRID_HELP = ("KEY=V1,V2,...  (TOML values; repeat --grid for more keys: every combination "
             "is run), KEY=lin:A:B:N  (N evenly spaced values from A to B), "
             "KEY=log:A:B:N  (N log-spaced values from A to B, both > 0)")


class SweepError(ValueError):
    """A refused sweep (bad grid, bad point, foreign results folder): exit status 2."""


class WarmupError(RuntimeError):
    """The worker warm-up raised: nothing was run (exit status 3)."""


def _literal(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def float_text(v: float) -> str:
    """A float as a TOML float literal (1.0, not 1: the value stays a float)."""
    s = format(float(v), ".12g")
    if not any(ch in s for ch in ".eEn"):   # 'n': inf, nan
        s += ".0"
    return s


@dataclass(frozen=True)
class Grid:
    key: str
    texts: tuple[str, ...]     # the values as TOML text (what --set receives)
    values: tuple              # the parsed values
    form: str                  # "list", "lin" or "log"


def _split_top(text: str) -> list[str]:
    out, depth, cur, quote = [], 0, "", None
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
            continue
        cur += ch
    out.append(cur.strip())
    return out


def parse_grid(text: str) -> Grid:
    """``KEY=V1,V2,...``, ``KEY=lin:A:B:N`` or ``KEY=log:A:B:N``."""
    if "=" not in text:
        raise SweepError(f"--grid {text!r} is not allowed: it must be KEY=V1,V2,... ({GRID_HELP})")
    key, spec = (s.strip() for s in text.split("=", 1))
    if not key or not spec:
        raise SweepError(f"--grid {text!r} is not allowed: give a key and at least one value")
    head = spec.split(":", 1)[0]
    if head in ("lin", "log"):
        parts = spec.split(":")
        try:
            if len(parts) != 4:
                raise ValueError
            a, b, n = float(parts[1]), float(parts[2]), int(parts[3])
        except ValueError:
            raise SweepError(f"--grid {key}={spec} is not allowed: the range form is "
                             f"{head}:A:B:N with numbers A, B and an integer N >= 1") from None
        if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
            raise SweepError(f"--grid {key}={spec} is not allowed: N must be >= 1 and A, B finite")
        if head == "log" and (a <= 0 or b <= 0):
            raise SweepError(f"--grid {key}={spec} is not allowed: log:A:B:N needs A > 0 and B > 0")
        if n == 1:
            vals = [a]
        elif head == "lin":
            vals = [a + (b - a) * k / (n - 1) for k in range(n)]
        else:
            la, lb = math.log10(a), math.log10(b)
            vals = [10 ** (la + (lb - la) * k / (n - 1)) for k in range(n)]
            vals[0], vals[-1] = a, b          # exact ends
        texts = tuple(float_text(v) for v in vals)
        return Grid(key, texts, tuple(float(t) for t in texts), head)
    texts = tuple(_split_top(spec))
    if any(t == "" for t in texts):
        raise SweepError(f"--grid {key}={spec} is not allowed: an empty value")
    return Grid(key, texts, tuple(_literal(t) for t in texts), "list")


def expand(grids: list[Grid]) -> list[tuple[tuple[str, str], ...]]:
    """Every combination, first grid slowest: [((key, text), ...), ...]."""
    keys = [g.key for g in grids]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise SweepError(f"--grid: key(s) {dup} given twice; give each key once")
    return [tuple(zip(keys, combo)) for combo in itertools.product(*(g.texts for g in grids))]


def assignments(point) -> list[str]:
    return [f"{k}={v}" for k, v in point]


def point_id(point) -> str:
    """Stable id of a point: hash of its sorted (key, parsed value) pairs."""
    def num(v):   # 1 and 1.0 are one point
        return float(v) if isinstance(v, int) and not isinstance(v, bool) else v
    norm = sorted((k, num(_literal(v))) for k, v in point)
    blob = json.dumps(norm, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


# --------------------------------------------------------------------- files
def write_json_atomic(path: Path, obj) -> None:
    write_text_atomic(path, json.dumps(obj, indent=1, default=str))


def read_run_row(run_dir: Path) -> dict | None:
    """The row a worker left in run_dir/row.json (None if absent or unreadable)."""
    try:
        return json.loads((Path(run_dir) / "row.json").read_text())
    except (OSError, ValueError):
        return None


def check_sweep_record(out: Path, record: dict) -> None:
    """DIR/sweep.json holds the scene and fixed --set of the sweep; a rerun must match it."""
    path = out / "sweep.json"
    if path.exists():
        old = json.loads(path.read_text())
        if {k: old.get(k) for k in record} != record:
            raise SweepError(f"{out} holds a different sweep ({old}); this one is {record}: "
                             "use another --out")
        return
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, record)


class Results:
    """DIR/results.csv: one row per point, keyed by ``id``; always written whole and atomically."""

    TAIL = ("run_dir", "message")     # always the last columns; new ones go before them

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = [c for c in columns if c not in self.TAIL] + list(self.TAIL)
        self.rows: dict[str, dict] = {}
        if self.path.exists():
            with open(self.path, newline="") as fh:
                for row in csv.DictReader(fh):
                    if row.get("id"):
                        self.rows[row["id"]] = row
                        self._columns(row)

    def _columns(self, row) -> None:
        for k in row:
            if k is not None and k not in self.columns:
                self.columns.insert(self.columns.index(self.TAIL[0]), k)

    def add(self, row: dict) -> None:
        self._columns(row)
        self.rows[row["id"]] = {k: "" if v is None else v for k, v in row.items()}

    def write(self, order: list[str] | None = None) -> None:
        """Rows in ``order`` (ids) first, then any others already in the file."""
        ids = [i for i in (order or []) if i in self.rows]
        ids += [i for i in self.rows if i not in set(ids)]
        buf = io.StringIO(newline="")
        w = csv.DictWriter(buf, fieldnames=self.columns, restval="", extrasaction="ignore",
                           lineterminator="\n")
        w.writeheader()
        for i in ids:
            w.writerow(self.rows[i])
        write_text_atomic(self.path, buf.getvalue())


# --------------------------------------------------------------------- cluster
@contextlib.contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None,
                processes: bool = True, threads_per_worker: int = 1):
    """A Dask client: on ``scheduler`` (an address) if given, else on a new LocalCluster with
    ``workers`` worker processes of ``threads_per_worker`` threads (dashboard off)."""
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout="20s")
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    import logging

    kw = dict(host="127.0.0.1") if processes else {}     # loopback only; in-process: inproc://
    # silence_logs: errors only (on a loaded machine the workers' slow exit at close() is
    # reported as warnings that say nothing about the sweep)
    cluster = LocalCluster(n_workers=n, threads_per_worker=threads_per_worker, processes=processes,
                           dashboard_address=None, silence_logs=logging.ERROR, **kw)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def n_slots(client) -> int:
    """Threads over all workers of the cluster (the points that can run at once)."""
    return max(1, sum(client.nthreads().values()))


def warm_workers(client, fn) -> float:
    """Run ``fn()`` once on every worker (in a worker thread); returns the longest it took."""
    from distributed import wait

    futs = [client.submit(fn, pure=False, workers=[w], allow_other_workers=False)
            for w in client.scheduler_info()["workers"]]
    wait(futs)
    for f in futs:
        if f.status == "error":
            exc = f.exception()
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise WarmupError(f"worker warm-up failed, nothing run: {type(exc).__name__}: "
                              f"{first[:500]}")
    return max([f.result() or 0.0 for f in futs], default=0.0)


def auto_batch(n_points: int, slots: int, cap: int = 8) -> int:
    """Points per task: about four tasks per worker thread, at most ``cap`` points each."""
    return max(1, min(cap, math.ceil(n_points / (4 * slots))))


def run_batches(client, fn, items: list, batch: int, on_rows, desc: str = "sweep",
                progress: bool = True) -> None:
    """``fn(list_of_items) -> list_of_rows`` on the cluster, ``batch`` items per task;
    ``on_rows(rows)`` is called in the client as each task completes."""
    from distributed import as_completed

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(items), desc=desc, unit="point", file=sys.stderr, mininterval=0.5)
    chunks = [items[i:i + batch] for i in range(0, len(items), batch)]
    futures = [client.submit(fn, chunk, pure=False) for chunk in chunks]
    try:
        for fut in as_completed(futures):
            rows = fut.result()
            on_rows(rows)
            if bar is not None:
                bar.update(len(rows))
    finally:
        if bar is not None:
            bar.close()


# --------------------------------------------------------------------- plots
def _numeric(texts):
    vals = [_literal(t) for t in texts]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return [float(v) for v in vals], True
    return list(range(len(vals))), False


def _float(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


MARKERS = {"completed": "o", "touchdown": "v", "ceiling": "^", "stopped": "P", "unfinished": "s",
           "failed": "X"}


def plot_phase(rows: list[dict], grids, path: Path, qty: str, label: str, title: str = "") -> None:
    """Outcome over the first two swept keys: colour the column ``qty`` (log scale when it is
    positive and spans more than a factor 20), marker the status; further keys are held at
    their first value.  With one key: ``qty`` against the key."""
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.figure import Figure

    g0 = grids[0]
    others = grids[2:]
    keep = [r for r in rows if all(r.get(g.key) == g.texts[0] for g in others)]
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    xv, xnum = _numeric(g0.texts)
    xmap = dict(zip(g0.texts, xv))
    c = np.array([_float(r.get(qty)) for r in keep])
    finite = c[np.isfinite(c)]
    norm = None
    if finite.size:
        pos = finite[finite > 0]
        if pos.size == finite.size and pos.max() / pos.min() > 20:
            norm = LogNorm(pos.min(), pos.max())
        else:
            norm = Normalize(finite.min(), finite.max() if finite.max() > finite.min() else finite.min() + 1)
    if len(grids) >= 2:
        g1 = grids[1]
        yv, ynum = _numeric(g1.texts)
        ymap = dict(zip(g1.texts, yv))
        y_of = lambda r: ymap.get(r.get(g1.key), math.nan)   # noqa: E731
        ax.set_ylabel(g1.key)
        _axis_scale(ax, "y", g1, yv, ynum)
    else:
        y_of = lambda r: _float(r.get(qty))                   # noqa: E731
        ax.set_ylabel(label)
        if norm is not None and isinstance(norm, LogNorm):
            ax.set_yscale("log")
    sc = None
    for status, marker in MARKERS.items():
        sel = [(r, ci) for r, ci in zip(keep, c) if r.get("status") == status]
        if not sel:
            continue
        xs = [xmap.get(r.get(g0.key), math.nan) for r, _ in sel]
        ys = [y_of(r) for r, _ in sel]
        cs = [ci for _, ci in sel]
        sc = ax.scatter(xs, ys, c=cs, marker=marker, s=90, norm=norm, cmap="viridis",
                        edgecolors="k", linewidths=0.5, label=status, plotnonfinite=True)
    _axis_scale(ax, "x", g0, xv, xnum)
    ax.set_xlabel(g0.key)
    if sc is not None and len(grids) >= 2:
        fig.colorbar(sc, ax=ax, label=label)
    leg = fig.legend(loc="outside lower center", ncols=len(ax.collections) or 1, fontsize=8,
                     scatterpoints=1, title="marker: status", title_fontsize=8)
    for h in leg.legend_handles:
        h.set_facecolor("0.8")
        h.set_array(None)
    sub = f" ({', '.join(f'{g.key} = {g.texts[0]}' for g in others)})" if others else ""
    ax.set_title((title + sub).strip(), fontsize=9)
    fig.savefig(path, dpi=120)


def _axis_scale(ax, which, grid, vals, numeric):
    if not numeric:
        getattr(ax, f"set_{which}ticks")(vals, list(grid.texts))
        return
    pos = [v for v in vals if v > 0]
    if grid.form == "log" or (len(pos) == len(vals) and len(vals) > 2 and max(pos) / min(pos) > 50):
        getattr(ax, f"set_{which}scale")("log")


# --------------------------------------------------------------------- command line
def add_common_arguments(p, batch_default: str = "about 4 tasks per worker, at most 8 points") -> None:
    p.add_argument("scene", help="built-in scene name or TOML path")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=VALUES", required=True,
                   help=GRID_HELP + ". KEY is any key --set accepts.")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="fixed override applied to every point (before the grid values)")
    p.add_argument("--out", type=Path, default=None, help="sweep folder (results.csv, runs/<id>/)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="LocalCluster worker processes (ignored with --scheduler)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="use a running Dask scheduler, e.g. tcp://127.0.0.1:8786, instead of a "
                        "LocalCluster; its workers must see the same file system")
    p.add_argument("--batch", type=int, default=None, metavar="K",
                   help=f"points per Dask task (default: {batch_default})")
    p.add_argument("--no-progress", action="store_true")


# --------------------------------------------------------------------- the sweep
@dataclass
class SweepSpec:
    """What a model hands the driver.

    ``validate(sets)`` raises on a bad point (sets: the --set list of one point);
    ``task(items) -> rows`` runs on a worker (picklable: a module-level function or a
    functools.partial of one); each item is {"id", "sets", "run_dir"} and each row a dict
    with "id", "status" and the model's columns.  Rows whose status is in ``redo`` (e.g. a
    3D run stopped by the wall-clock limit) are run again by the next invocation.
    """

    kind: str
    scene: str
    sets: list
    grids: list
    out: Path
    columns: list
    validate: object
    task: object
    warm: object = None
    redo: tuple = ()


@dataclass
class SweepOutcome:
    results: Results
    order: list            # ids of the current grid, in grid order
    points: dict           # id -> point ((key, text), ...)
    n_done: int
    n_run: int
    run_seconds: float     # wall seconds from the first submit to the last row (0 if none ran)
    warm_seconds: float
    slots: int


def _refuse(what: str, exc: Exception) -> SweepError:
    return SweepError(f"{what} is not allowed: {exc}")


def validate_points(spec: SweepSpec) -> list:
    """Every grid value alone, then every point; the first bad one raises SweepError."""
    for g in spec.grids:
        for t in g.texts:
            try:
                spec.validate(list(spec.sets) + [f"{g.key}={t}"])
            except Exception as exc:    # noqa: BLE001 - any refusal of the scene loader
                raise _refuse(f"--grid {g.key}: value {t}", exc) from None
    points = expand(spec.grids)
    for p in points:
        try:
            spec.validate(list(spec.sets) + assignments(p))
        except Exception as exc:        # noqa: BLE001
            raise _refuse(f"sweep point {', '.join(assignments(p))}", exc) from None
    return points


def drive(spec: SweepSpec, workers=None, scheduler=None, batch=None, progress=True,
          processes=True, threads_per_worker=1, log=print) -> SweepOutcome:
    """Validate every point, then run those not yet in DIR/results.csv on the cluster."""
    import time

    from .io import check_out_dir

    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise SweepError(f"--workers {workers!r} is not allowed: it must be an integer >= 1 (or left out: one "
                         f"worker per core)")
    try:
        check_out_dir(spec.out)
    except ValueError as e:
        raise SweepError(str(e)) from None
    points = validate_points(spec)
    out = Path(spec.out)
    check_sweep_record(out, dict(kind=spec.kind, scene=str(spec.scene), sets=list(spec.sets)))
    keys = [g.key for g in spec.grids]
    res = Results(out / "results.csv", ["id", *keys, *spec.columns])
    by_id, order, items = {}, [], []
    for p in points:
        pid = point_id(p)
        if pid in by_id:
            continue
        by_id[pid] = p
        order.append(pid)
        items.append(dict(id=pid, sets=list(spec.sets) + assignments(p),
                          run_dir=str(out / "runs" / pid)))

    def merge(row):
        p = by_id[row["id"]]
        return {"id": row["id"], **dict(p), **row,
                "run_dir": os.path.relpath(out / "runs" / row["id"], out)}

    def finished(pid):
        r = res.rows.get(pid)
        return r is not None and r.get("status") not in spec.redo

    # Rows a worker wrote after the client's last write of results.csv (the client was killed
    # before it recorded them).  An older row.json belongs to a row that was recorded and then
    # deleted from results.csv by hand: that point runs again.
    csv_path = out / "results.csv"
    csv_mtime = csv_path.stat().st_mtime_ns if csv_path.exists() else -1
    for it in items:
        if not finished(it["id"]):
            row_path = Path(it["run_dir"]) / "row.json"
            if not row_path.exists() or row_path.stat().st_mtime_ns <= csv_mtime:
                continue
            row = read_run_row(Path(it["run_dir"]))
            if row is not None and row.get("status") not in spec.redo:
                res.add(merge(row))
    todo = [it for it in items if not finished(it["id"])]
    n_done = len(items) - len(todo)
    log(f"{n_done} done, {len(todo)} to run")
    res.write(order)
    run_seconds = warm_seconds = 0.0
    slots = 0
    if todo:
        with open_client(workers, scheduler, processes=processes,
                         threads_per_worker=threads_per_worker) as client:
            slots = n_slots(client)
            if spec.warm is not None:
                warm_seconds = warm_workers(client, spec.warm)
            k = batch or auto_batch(len(todo), slots)

            def on_rows(rows):
                for r in rows:
                    res.add(merge(r))
                res.write(order)

            t0 = time.perf_counter()
            run_batches(client, spec.task, todo, k, on_rows, desc=f"{spec.kind} sweep",
                        progress=progress)
            run_seconds = time.perf_counter() - t0
    return SweepOutcome(res, order, by_id, n_done, len(todo), run_seconds, warm_seconds, slots)

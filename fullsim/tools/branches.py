"""Steady-state branches of the 3D sheet: step a parameter up through its values, then back down.

    python -m fullsim.tools.branches SCENE --param KEY --values V1,V2,... [--set KEY=VALUE ...]
        --out DIR [--window MIN] [--tol DX] [--cap MIN] [--no-down] [--until MINUTES]

Each point runs SCENE with the fixed ``--set`` values and ``KEY = V`` from the end state of the point
before it (fluid, species, sheet, the simulated clock: not from t = 0), until the sheet is steady or
the cap is reached.  Steady: no node has moved more than ``--tol`` dx (default 0.1) over the last
``--window`` simulated minutes (default 30), i.e. the largest node speed averaged over the window is
below tol / window (0.1 dx / 30 min = 5.6 nm/s at dx = 0.1 mm; the chemical plumes run at 1-5 um/s).
The test is made every ``--check`` minutes (default 10) from one window in; ``--cap`` (default 240)
simulated minutes ends a point that does not become steady (``steady`` = false).  The up branch takes
the values in the order given, the down branch the same values back from the second-to-last.
``--down-only`` walks values given from the highest down, all as the down branch, the first from t = 0:
the down branch of a shape that only forms at the top of the range.

DIR/branches.csv, one row per finished point: ``index``, ``direction`` (up | down), the value,
``steady``, ``minutes`` (simulated, this point), ``t_min`` (the run's clock), ``rest_dx`` (the floor
rest height, spec.wall_r0), ``centre_dx``, ``midedge_dx``, ``corner_dx`` (mean of the four mid-edge
nodes and of the four corners), ``max_dx`` (heights above the floor, dx), ``drift_dx`` (the largest
node displacement over the last window), ``label`` and ``lifted_shape`` (fullsim.sheet.shape),
``fuel`` (each species that starts above zero, its mean over the box over its initial value at the
point's end, "H2O2=0.923": a point that follows others starts with what they left of the reactant),
``wall_s``, ``status`` (done | failed), ``message`` and ``start`` (t0, state: the previous point's
whole end state, or seed: its seed, below).  DIR/branches.png: centre height against the
value, the up and the down branch in two colours (filled: steady).  DIR/points/<id>/end.npz: the node
positions (``python -m fullsim.sheet.shape`` reads it), end.png the sheet, end_state.npz the whole end state
(the next point's start; large, so not kept in git) and seed.npz a compact one (fullsim.checkpoint.seed:
no populations, the fluid rebuilt at equilibrium; 0.26 MB for fig2b, kept in git for the last finished
point only, the one the next point starts from).

Resumable and killable: a point's state is checkpointed every ``--checkpoint-every`` wall minutes
(DIR/points/<id>/partial.npz, atomic), finished points are never rerun, and the same command again
continues where it stopped (a different scene, parameter, value list or criterion is refused).
With partial.npz the point resumes exactly.  Beside it partial_seed.npz (a seed plus the steadiness
history) lets a clone without the large files go on from the same place, warm but not exact
(``start`` = seed), as does seed.npz for the next point.
A key that sets the initial state (``species.<name>.C_init``, ``sheet.initial_height_r0``,
``sheet.centre_xy``) is not a parameter of the steady state: a point continued from the one before
keeps the fields it had, whatever the new value.  Such a key is refused unless ``--family``, which
runs every value from t = 0 (``start`` = t0), in the order given, with no down branch.
``--fresh-species`` starts every point that follows another with the species at their initial values
(the fluid and the sheet as the point before left them): then each point has the same fuel at its
start and its drive is its own value's, not what the points before it left of the reactant.  With it a
reactant's ``C_init`` is a branch parameter like a rate, up and down: each point starts its species at
its own value.  ``--param K1+K2`` gives several keys the same value (the reactants of a scene with more
than one, scaled together).
``--until`` stops after that many wall minutes with the point in progress checkpointed.  ``--precision``
(default single; a ``--set fluid.precision`` wins) is recorded in branches.json; a branch written
before the option, without it, is double unless its --set says otherwise.  A failed point
(a node outside the box, a non-finite field) ends the branch: the points after it have no start.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import savez_atomic, write_text_atomic

COLUMNS = ["index", "direction", "value", "steady", "minutes", "t_min", "rest_dx", "centre_dx", "midedge_dx",
           "corner_dx", "max_dx", "drift_dx", "label", "lifted_shape", "fuel", "wall_s", "status", "message", "start"]
STATE_PREFIX = "state."
STATE_FILE = "end_state.npz"   # the whole end state (fluid, species, sheet): the next point's start
SEED_FILE = "seed.npz"         # its compact form (fullsim.checkpoint.seed), kept in git


def points(values, down=True, down_only=False):
    """[(direction, value)]: the values up, then back down from the second-to-last; with down_only
    the values (highest first) as the down branch."""
    if down_only:
        return [("down", v) for v in values]
    up = [("up", v) for v in values]
    return up + ([("down", v) for v in values[-2::-1]] if down else [])


INITIAL_STATE_KEYS = re.compile(r"^(species\.[^.]+\.C_init|sheet\.initial_height_r0|sheet\.centre_xy)$")


SPECIES_START = re.compile(r"^species\.[^.]+\.C_init$")


def param_keys(key):
    """The scene keys of a --param: one key, or several joined by '+' that all take the value (a common
    drive of several reactants, e.g. 'species.H2O2.C_init+species.PNPP.C_init')."""
    keys = [k.strip() for k in key.split("+")]
    if not all(keys):
        raise ValueError(f"--param {key!r}: an empty key; give KEY or KEY1+KEY2+...")
    return keys


def param_sets(key, value):
    """The --set strings that give every key of `key` the value."""
    return [f"{k}={value!r}" for k in param_keys(key)]


def sets_initial_state(key, fresh=False):
    """True for a scene key that only sets the initial state (a branch point continued from the one before
    would not see it).  With fresh species a reactant's C_init is not: every point starts its species at
    the value (fresh_species), so it sets the point's drive."""
    return any(INITIAL_STATE_KEYS.match(k) and not (fresh and SPECIES_START.match(k)) for k in param_keys(key))


def point_id(k, direction, value):
    return f"{k:02d}_{direction}_{value:g}"


def edge_heights(pos, n_i, n_j):
    """(centre, mid-edge mean, corner mean, max) heights (z) of a sheet's node positions."""
    Z = np.asarray(pos)[:, 2].reshape(n_i, n_j)
    i0, i1 = (n_i - 1) // 2, n_i // 2
    j0, j1 = (n_j - 1) // 2, n_j // 2
    centre = float(Z[i0:i1 + 1, j0:j1 + 1].mean())
    mid = float(np.mean([Z[0, j0:j1 + 1].mean(), Z[-1, j0:j1 + 1].mean(),
                         Z[i0:i1 + 1, 0].mean(), Z[i0:i1 + 1, -1].mean()]))
    corners = float(np.mean([Z[0, 0], Z[-1, 0], Z[0, -1], Z[-1, -1]]))
    return centre, mid, corners, float(Z.max())


class Criterion:
    """Steady when no node moved more than tol dx over the last `window` minutes (checked every
    `check` minutes from one window in); a point ends unsteady at `cap` minutes."""

    def __init__(self, window=30.0, tol=0.1, cap=240.0, check=10.0):
        for name, v, lo in (("--window", window, 0), ("--tol", tol, 0), ("--cap", cap, 0), ("--check", check, 0)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise ValueError(f"{name} {v!r} is not allowed: it must be a finite number > 0")
        ratio = window / check
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"--window {window:g} is not allowed: it must be a whole number of --check "
                             f"intervals ({check:g} min)")
        if cap < window:
            raise ValueError(f"--cap {cap:g} is not allowed: it must be >= --window ({window:g} min)")
        self.window, self.tol, self.cap, self.check = float(window), float(tol), float(cap), float(check)
        self.lag = int(round(ratio))   # checks per window

    def as_dict(self):
        return {"window_min": self.window, "tol_dx": self.tol, "cap_min": self.cap, "check_min": self.check}

    def drift(self, history):
        """Largest node displacement over the last window (None before one window has passed)."""
        if len(history) <= self.lag:
            return None
        return float(np.sqrt(((history[-1] - history[-1 - self.lag]) ** 2).sum(axis=1)).max())


def _load_npz(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def _state_of(d):
    return {k[len(STATE_PREFIX):]: v for k, v in d.items() if k.startswith(STATE_PREFIX)}


def fuel(sim):
    """'NAME=f ...': each species that starts above zero, its box mean over its initial value."""
    if sim.conc is None:
        return ""
    return " ".join(f"{s.name}={float(np.mean(sim.conc[k])) / s.C_init:.4g}"
                    for k, s in enumerate(sim.species_specs) if s.C_init > 0)


def fresh_species(sim):
    """Every species back at its initial value (uniform C_init), the fluid and the sheet untouched."""
    if sim.conc is not None:
        for k, s in enumerate(sim.species_specs):
            sim.conc[k] = s.C_init


def run_point(scene, sets, key, value, start, crit, out, until_at=None, ckpt_wall_s=300.0, log=print,
              fresh=False):
    """One point: from the state `start` (None: t = 0) to steady or the cap.  Returns (row, done);
    done False when the wall-clock limit `until_at` (perf_counter) stopped it (partial.npz written).
    fresh: the species of `start` are set back to their initial values (fresh_species)."""
    from .. import checkpoint
    from ..scene import load_scene, setup_run
    from ..sheet import plots, shape

    out.mkdir(parents=True, exist_ok=True)
    cfg = load_scene(scene, list(sets) + param_sets(key, value) + ["scene.progress=false"])
    sim, _ = setup_run(cfg)
    cp = next(c for c in sim.couplers if hasattr(c, "positions"))
    n_i, n_j = cp.spec.nodes
    partial, partial_seed = out / "partial.npz", out / "partial_seed.npz"
    history, checks, wall_prior = [], 0, 0.0
    begun = "t0" if start is None else ("seed" if "seed" in start else "state")
    if partial.is_file() or partial_seed.is_file():
        d = _load_npz(partial if partial.is_file() else partial_seed)
        if partial.is_file():
            sim.load_state(_state_of(d))
        else:
            checkpoint.load_seed(sim, _state_of(d))
            log(f"  {key} = {value:g}: warm start from {partial_seed} (the fluid at equilibrium)")
            begun = "seed"
        history = list(d["history"])
        checks, wall_prior = int(d["checks"]), float(d["wall_s"])
        begun = str(d["start"]) if "start" in d and begun != "seed" else begun
    elif start is not None:
        if "seed" in start:
            checkpoint.load_seed(sim, start)
        else:
            sim.load_state(start)
        if fresh:
            fresh_species(sim)
    if not history:
        history = [cp.positions.copy()]
    steps = int(round(60.0 * crit.check / sim.units.dt))
    minutes_of = lambda n: sim.units.time_si(n * steps) / 60.0   # noqa: E731  (the check's whole steps)
    max_checks = int(math.ceil(crit.cap / crit.check - 1e-9))
    t0 = last_ckpt = time.perf_counter()

    def save_partial():
        state = sim.state()
        common = dict(history=np.array(history), checks=np.array(checks), start=np.array(begun),
                      wall_s=np.array(wall_prior + time.perf_counter() - t0))
        savez_atomic(partial, **common, **{STATE_PREFIX + k: v for k, v in state.items()})
        savez_atomic(partial_seed, **common, **{STATE_PREFIX + k: v for k, v in checkpoint.seed(state).items()},
                     compressed=True)

    status, message, steady, drift = "done", "", False, crit.drift(history)
    while True:
        if drift is not None and drift < crit.tol:
            steady = True
            break
        if checks >= max_checks:
            break
        if until_at is not None and time.perf_counter() > until_at:
            save_partial()
            return None, False
        try:
            sim.step(steps)
        except (FloatingPointError, ValueError, RuntimeError) as e:
            status, message = "failed", " ".join(str(e).split())
            break
        checks += 1
        history.append(cp.positions.copy())
        history = history[-(crit.lag + 1):]
        drift = crit.drift(history)
        if time.perf_counter() - last_ckpt >= ckpt_wall_s:
            save_partial()
            last_ckpt = time.perf_counter()
        c, m, k, _ = edge_heights(cp.positions, n_i, n_j)
        log(f"  {key} = {value:g}: {minutes_of(checks):.0f} min, centre {c:.2f}, mid-edges {m:.2f}, "
            f"corners {k:.2f} dx"
            + (f", drift {drift:.3f} dx / {crit.window:g} min" if drift is not None else ""))
    wall = wall_prior + time.perf_counter() - t0
    pos = cp.positions.copy()
    res = shape.classify(pos, (n_i, n_j), r0=cp.lat.r0_wall, b0=cp.lat.b0)
    c, m, k, mx = edge_heights(pos, n_i, n_j)
    t_min = sim.units.time_si(sim.time_step) / 60.0
    row = {"value": value, "steady": steady, "minutes": minutes_of(checks), "t_min": t_min,
           "rest_dx": cp.lat.r0_wall,
           "centre_dx": c, "midedge_dx": m, "corner_dx": k, "max_dx": mx,
           "drift_dx": drift if drift is not None else float("nan"), "label": res["label"],
           "lifted_shape": res.get("lifted_shape", ""), "fuel": fuel(sim), "wall_s": wall, "status": status,
           "message": message, "start": begun}
    if status == "done":
        savez_atomic(out / "end.npz", positions=pos, nodes=np.array([n_i, n_j]), label=np.array(res["label"]),
                     time_s=np.array(sim.units.time_si(sim.time_step)))
        state = sim.state()
        savez_atomic(out / STATE_FILE, **{STATE_PREFIX + k: v for k, v in state.items()})
        savez_atomic(out / SEED_FILE, **{STATE_PREFIX + k: v for k, v in checkpoint.seed(state).items()},
                     compressed=True)
        snap = cp.snapshot()
        plots.sheet_png(snap, (n_i, n_j), sim.units.time_si(sim.time_step), out / "end.png")
    write_text_atomic(out / "row.json", dumps(row))
    partial.unlink(missing_ok=True)
    partial_seed.unlink(missing_ok=True)
    return row, True


def _rows(outdir, pts):
    rows = []
    for k, (direction, v) in enumerate(pts):
        f = outdir / "points" / point_id(k, direction, v) / "row.json"
        if f.is_file():
            rows.append({"index": k, "direction": direction, **json.loads(f.read_text())})
    return rows


def write_table(outdir, rows, key):
    with open(outdir / "branches.csv.tmp", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[c if c != "value" else key for c in COLUMNS])
        w.writeheader()
        for r in rows:
            r = dict(r)
            r[key] = r.pop("value")
            w.writerow({c: (f"{v:.6g}" if isinstance(v, float) else v) for c, v in r.items()})
    (outdir / "branches.csv.tmp").replace(outdir / "branches.csv")


def plot(outdir, rows, key, title=""):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for direction, colour in (("up", "tab:blue"), ("down", "tab:orange")):
        rs = [r for r in rows if r["direction"] == direction and r["status"] == "done"]
        if not rs:
            continue
        x = [r["value"] for r in rs]
        y = [r["centre_dx"] for r in rs]
        ax.plot(x, y, "-", color=colour, label=direction)
        for r in rs:
            ax.plot(r["value"], r["centre_dx"], "o", color=colour, mfc=colour if r["steady"] else "white")
        for r in rs:
            ax.plot(r["value"], r["midedge_dx"], "s", color=colour, ms=3, alpha=0.6)
    if rows:
        ax.axhline(rows[0]["rest_dx"], color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(key)
    ax.set_ylabel("height above the floor (dx): centre o, mid-edges s")
    ax.set_title(title or "steady-state branches (filled: steady)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(outdir / "branches.png.tmp.png", dpi=90)
    plt.close(fig)
    (outdir / "branches.png.tmp.png").replace(outdir / "branches.png")


def precision_of(sets, default="double"):
    """The fluid.precision a list of --set values gives (the last one wins), else `default`."""
    found = [a.split("=", 1)[1].strip().strip("'\"") for a in sets if a.split("=", 1)[0].strip() == "fluid.precision"]
    return found[-1] if found else default


def branches(scene, key, values, sets=(), outdir="branches", crit=None, down=True, until_minutes=None,
             ckpt_wall_s=300.0, log=print, down_only=False, precision="single", family=False, fresh=False):
    """Run (or continue) the branches; returns the rows of the finished points.

    family: every value from t = 0, up only (required for a key that sets the initial state).
    fresh: every point after the first starts with the species at their initial values.

    precision: the fluid's (fluid.precision; a --set of it in `sets` wins).  Single is the default:
    on fig2b's dome it follows double to 8.3e-7 dx over 260 minutes
    (docs/results/2026-12-20-single-precision.md), far inside the time step's error, at 2.4 x the speed."""
    from ..sweep import validate_point

    user_sets = list(sets)
    sets = [f"fluid.precision={precision!r}", *user_sets]
    crit = crit or Criterion()
    values = [float(v) for v in values]
    if len(values) < 1 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"--values {values!r}: give one or more finite numbers")
    if down_only and any(b >= a for a, b in zip(values, values[1:])):
        raise ValueError(f"--values {values!r}: with --down-only give them from the highest down, each below "
                         f"the one before")
    if sets_initial_state(key, fresh) and not family:
        raise ValueError(f"--param {key} sets the initial state: a branch point goes on from the one before with "
                         f"the fields it had, whatever {key} says; use --family (every value from t = 0), or "
                         f"--fresh-species for a reactant's C_init")
    if family and down_only:
        raise ValueError("--family and --down-only: a family has no down branch; give one of them")
    pts = points(values, down and not family, down_only)
    for v in sorted(set(values)):   # every point's scene is checked before the first step
        validate_point(scene, list(sets) + param_sets(key, v))
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    spec = {"scene": scene, "param": key, "values": values, "sets": user_sets, "down": down, **crit.as_dict(),
            "precision": precision_of(sets)}
    if down_only:
        spec["down_only"] = True
    if family:
        spec["family"] = True
        spec["down"] = False
    if fresh:
        spec["fresh_species"] = True
    f = outdir / "branches.json"
    if f.is_file():
        old = json.loads(f.read_text())
        old.setdefault("precision", precision_of(old.get("sets", [])))   # branches from before the option: double
        if old != json.loads(dumps(spec)):
            diff = sorted(k for k in set(old) | set(spec) if old.get(k) != json.loads(dumps(spec)).get(k))
            hint = (f" (it runs in {old['precision']}: add --precision {old['precision']})"
                    if diff == ["precision"] else "; use another --out")
            raise ValueError(f"{outdir} holds branches of another command (differs in {diff}){hint}")
    else:
        write_text_atomic(f, dumps(spec))
    until_at = time.perf_counter() + 60.0 * until_minutes if until_minutes is not None else None
    start = None
    for k, (direction, v) in enumerate(pts):
        d = outdir / "points" / point_id(k, direction, v)
        if (d / "row.json").is_file():
            row = json.loads((d / "row.json").read_text())
            if row["status"] != "done":
                log(f"{point_id(k, direction, v)} failed before: {row['message']}; the branch ends there")
                break
            start = None   # loaded lazily: only the point after the last finished one needs it
            continue
        if family:
            start = None
        elif start is None and k > 0:
            prev = outdir / "points" / point_id(k - 1, *pts[k - 1]) / STATE_FILE
            if not prev.is_file():
                prev = prev.with_name(SEED_FILE)
            if not prev.is_file() and not any((d / f).is_file() for f in ("partial.npz", "partial_seed.npz")):
                raise ValueError(f"{prev} is missing: the point {point_id(k, direction, v)} starts from it; "
                                 f"rerun the branches into a new --out")
            start = _state_of(_load_npz(prev)) if prev.is_file() else None
        log(f"{point_id(k, direction, v)}: {key} = {v:g} ({direction})")
        row, done = run_point(scene, sets, key, v, start, crit, d, until_at, ckpt_wall_s, log, fresh)
        if not done:
            log(f"stopped by --until in {point_id(k, direction, v)} (checkpointed); run the command again to go on")
            break
        rows = _rows(outdir, pts)
        write_table(outdir, rows, key)
        plot(outdir, rows, key, f"{scene}: {key}")
        if row["status"] != "done":
            log(f"{point_id(k, direction, v)} failed: {row['message']}; the branch ends there")
            break
        if k > 0 and not family:   # only the last finished point's seed is needed to go on
            (outdir / "points" / point_id(k - 1, *pts[k - 1]) / SEED_FILE).unlink(missing_ok=True)
        start = None if family else _state_of(_load_npz(d / STATE_FILE))
    rows = _rows(outdir, pts)
    if rows:
        write_table(outdir, rows, key)
        plot(outdir, rows, key, f"{scene}: {key}")
    return rows


def main(argv=None):
    from ..units import SetupError

    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.branches", description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--param", required=True, metavar="KEY", help="the scene key to step (as --set takes it)")
    ap.add_argument("--values", required=True, metavar="V1,V2,...", help="its values, in the order of the up branch")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fixed scene overrides")
    ap.add_argument("--out", required=True, metavar="DIR")
    ap.add_argument("--window", type=float, default=30.0, help="simulated minutes of the steadiness test (30)")
    ap.add_argument("--tol", type=float, default=0.1, help="largest node displacement over a window, dx (0.1)")
    ap.add_argument("--cap", type=float, default=240.0, help="simulated minutes at most per point (240)")
    ap.add_argument("--check", type=float, default=10.0, help="simulated minutes between tests (10)")
    ap.add_argument("--no-down", action="store_true", help="the up branch only")
    ap.add_argument("--down-only", action="store_true",
                    help="the values, highest first, as the down branch, the first from t = 0")
    ap.add_argument("--family", action="store_true",
                    help="every value from t = 0, up only: for a key that sets the initial state (species.X.C_init)")
    ap.add_argument("--fresh-species", action="store_true",
                    help="every point after the first starts with the species at their initial values")
    ap.add_argument("--until", type=float, default=None, metavar="MINUTES", help="wall-clock limit of this call")
    ap.add_argument("--precision", choices=("single", "double"), default="single",
                    help="the fluid's precision (default single: 8.3e-7 dx from double on fig2b's dome at 2.4 x the "
                         "speed; a --set fluid.precision wins); branches run before this option are double")
    ap.add_argument("--checkpoint-every", type=float, default=5.0, metavar="MINUTES",
                    help="wall minutes between checkpoints of the point in progress (5)")
    a = ap.parse_args(argv)
    try:
        values = [float(v) for v in a.values.split(",") if v.strip()]
    except ValueError:
        ap.error(f"--values {a.values!r}: give numbers separated by commas")
    if a.until is not None and not (math.isfinite(a.until) and a.until > 0):
        ap.error(f"--until {a.until!r} is not allowed: it must be a finite number > 0 (wall minutes)")
    try:
        crit = Criterion(a.window, a.tol, a.cap, a.check)
        rows = branches(a.scene, a.param, values, a.set, a.out, crit, not a.no_down, a.until,
                        60.0 * a.checkpoint_every, log=lambda s: print(s, flush=True), down_only=a.down_only,
                        precision=a.precision, family=a.family, fresh=a.fresh_species)
    except (SetupError, ValueError) as e:
        print("error: " + " ".join(str(e).split()), file=sys.stderr)
        return 2
    n = len(points(values, not (a.no_down or a.family), a.down_only))
    print(f"{len(rows)} of {n} points in {a.out}/branches.csv")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""DIR/checkpoint.npz: the engine state plus the scene configuration it was made with.

Written atomically (chemomorph.io), so a run killed at any moment leaves either the previous
checkpoint or the new one. ``load`` refuses a checkpoint made by another configuration and
names the keys that differ; keys that only steer the run (how long, how many threads, which
outputs when) may change between the parts of a run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import savez_atomic

from .units import SetupError

__all__ = ["FILENAME", "RUN_CONTROL_KEYS", "write", "load", "wall_seconds", "config_differences", "unfinished",
           "seed", "load_seed"]

FILENAME = "checkpoint.npz"
CONFIG_KEY = "scene_config_json"
WALL_KEY = "run_wall_s"   # wall seconds the run had taken when the checkpoint was written
RUN_CONTROL_KEYS = frozenset({
    "scene.name", "scene.description", "scene.steps", "scene.duration", "scene.threads",
    "scene.progress", "output.every", "output.fields",
    "sheet.snapshots", "sheet.checkpoint_every", "sheet.sample_every",
})


def _public(cfg: dict) -> dict:
    """The configuration as written to JSON, without the keys the build derives (leading _)."""
    def strip(d):
        return {k: strip(v) if isinstance(v, dict) else v for k, v in d.items() if not k.startswith("_")}
    return json.loads(dumps(strip(cfg), indent=None))


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def config_differences(a: dict, b: dict) -> list[str]:
    """Dotted keys whose values differ between two configurations (run-control keys aside)."""
    fa, fb = _flatten(_public(a)), _flatten(_public(b))
    keys = (set(fa) | set(fb)) - RUN_CONTROL_KEYS
    return sorted(k for k in keys if fa.get(k, "<absent>") != fb.get(k, "<absent>"))


def write(sim, outdir, cfg: dict, wall_s: float | None = None) -> Path:
    """The engine state, the configuration and (wall_s) the run's wall seconds so far, so a
    run killed between checkpoints and resumed still reports its whole wall time."""
    state = sim.state()
    state[CONFIG_KEY] = np.array(dumps(_public(cfg), indent=None))
    if wall_s is not None:
        state[WALL_KEY] = np.array(float(wall_s))
    return savez_atomic(Path(outdir) / FILENAME, **state)


def wall_seconds(run_dir) -> float | None:
    """The run's wall seconds stored in run_dir/checkpoint.npz (None: none stored, or no checkpoint)."""
    path = Path(run_dir) / FILENAME
    try:
        with np.load(path) as z:
            return float(z[WALL_KEY]) if WALL_KEY in z.files else None
    except (OSError, ValueError):
        return None


def load(run_dir, cfg: dict) -> dict:
    """The state saved in run_dir/checkpoint.npz, after checking it was made by cfg."""
    path = Path(run_dir) / FILENAME
    if not path.is_file():
        raise SetupError(f"--resume {run_dir}: no {FILENAME} there (a run writes it at its end, "
                         "when --until stops it, and every sheet.checkpoint_every wall minutes)")
    try:
        with np.load(path) as z:
            state = {k: z[k] for k in z.files}
    except (OSError, ValueError) as e:
        raise SetupError(f"--resume {run_dir}: {FILENAME} cannot be read ({e})") from None
    state.pop(WALL_KEY, None)
    saved = state.pop(CONFIG_KEY, None)
    if saved is None:
        raise SetupError(f"--resume {run_dir}: {FILENAME} carries no scene configuration, so it "
                         "cannot be checked against this scene; rerun from the start")
    diff = config_differences(json.loads(str(saved)), cfg)
    if diff:
        old, new = _flatten(json.loads(str(saved))), _flatten(_public(cfg))
        shown = ", ".join(f"{k} (checkpoint {old.get(k, '<absent>')!r}, now {new.get(k, '<absent>')!r})"
                          for k in diff[:6])
        more = f" and {len(diff) - 6} more" if len(diff) > 6 else ""
        raise SetupError(f"--resume {run_dir}: the checkpoint was made by another configuration: "
                         f"{shown}{more}; only {sorted(RUN_CONTROL_KEYS)} may change on resume")
    return state


def unfinished(run_dir: Path) -> bool:
    """True when RUN_DIR holds a checkpoint of a run that has not reached its end (no meta.json:
    cut off after a checkpoint; or meta.json with a stop other than 'steps': --until, STOP)."""
    run_dir = Path(run_dir)
    if not (run_dir / FILENAME).is_file():
        return False
    meta = run_dir / "meta.json"
    if not meta.is_file():
        return True
    try:
        return json.loads(meta.read_text()).get("stopped_by", "steps") != "steps"
    except ValueError:
        return True


# ------------------------------------------------------------------ seeds
SEED_DTYPES = {"rho": np.float32, "u": np.float32}   # the fluid is rebuilt at equilibrium from these


def seed(state: dict) -> dict:
    """A compact warm start from an engine state: rho and u in single precision, the species and the
    sheet as they are, no populations (19 x the cells: most of a state's bytes).  A seed is about a
    sixth of the state, small enough to keep in git, so a long branch can go on in another session."""
    out = {}
    for k, v in state.items():
        if k in ("f", "body_force"):
            continue   # rebuilt: the populations at equilibrium, the held force at the next species update
        out[k] = np.asarray(v).astype(SEED_DTYPES[k]) if k in SEED_DTYPES else v
    out["seed"] = np.array(True)
    return out


def load_seed(sim, d: dict) -> None:
    """Start `sim` from a seed: the populations at equilibrium with the seed's rho and u (their
    non-equilibrium part relaxes within a few steps, tau ~ 1), the species, the sheet and the clock
    as kept.  Not an exact resume: a run from a seed differs from the uninterrupted run by that
    relaxation."""
    rho = np.asarray(d["rho"], float)
    if rho.shape != sim.shape:
        raise ValueError(f"seed fluid has shape {rho.shape}, simulation needs {sim.shape}")
    sim.set_equilibrium(rho, np.asarray(d["u"], float))
    sim.time_step = int(d["time_step"])
    if sim.conc is not None:
        if "conc" not in d or d["conc"].shape != sim.conc.shape:
            raise ValueError("seed has no species of the simulation's shape")
        sim.conc[:] = d["conc"]
        if sim.species_every > 1 and sim.time_step % sim.species_every:
            sim.time_step -= sim.time_step % sim.species_every   # a species update comes first
    for k, cp in enumerate(sim.couplers):
        if hasattr(cp, "load_state"):
            pre = f"coupler{k}."
            cp.load_state({key[len(pre):]: v for key, v in d.items() if key.startswith(pre)})

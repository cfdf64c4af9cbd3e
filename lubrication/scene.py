"""Scenes: TOML files that configure one run (or a sweep of runs), with ``--set`` overrides.

Every key is checked before any work starts; an unknown key or a value out of range is an
error that names the key and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from chemomorph.config import parse_assignment

from .model import Patch, SheetModel
from .options import SolverOptions
from .params import TIME_SCALES, PhysicalParameters
from .scene_common import SceneRuns

__all__ = ["Scene", "load_scene", "builtin_scenes"]

TOP_KEYS = {"name", "description", "n_chamber", "t_end", "outputs", "flow", "time_scale",
            "model", "solver", "physical", "sweep"}
MODEL_KEYS = {f.name for f in fields(SheetModel)} - {"patches"} | {"patches", "stripes"}
SOLVER_KEYS = {f.name for f in fields(SolverOptions)}
PHYSICAL_KEYS = {f.name for f in fields(PhysicalParameters)}
NUMBER_KEYS = ("Ra", "B", "D", "Q", "h0_over_H", "cini_over_C0", "KM_over_C0")


@dataclass(frozen=True)
class Scene(SceneRuns):
    name: str
    description: str
    n_chamber: int
    times: tuple[float, ...]
    flow: bool
    solver: SolverOptions
    runs: tuple[tuple[str, SheetModel], ...]       # (label, model); one for a plain scene
    config: dict = field(default_factory=dict)      # the resolved TOML, for meta.json

    @property
    def n(self) -> int:
        """Cells per chamber length (the argument of lubrication.solve)."""
        return self.n_chamber

    @property
    def physical(self) -> PhysicalParameters:
        """The physical inputs behind the dimensionless numbers: the scene's [physical] table, else the
        Methods' list (Table 4, from which the built-in scenes take their numbers)."""
        return PhysicalParameters(**self.config.get("physical", {}))


def builtin_scenes() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files("lubrication.scenes").iterdir()
                  if p.name.endswith(".toml"))


def _apply_override(cfg: dict, key: str, value) -> None:
    if "." in key:
        sec, sub = key.split(".", 1)
        if sec not in ("model", "solver", "physical", "sweep"):
            raise ValueError(f"unknown scene key {key!r}: sections are model, solver, physical, sweep")
        cfg.setdefault(sec, {})[sub] = value
        return
    if key in TOP_KEYS - {"model", "solver", "physical", "sweep"}:
        cfg[key] = value
        return
    homes = [s for s, keys in (("model", MODEL_KEYS), ("solver", SOLVER_KEYS),
                               ("physical", PHYSICAL_KEYS)) if key in keys]
    if not homes:
        allowed = sorted((TOP_KEYS - {"model", "solver", "physical", "sweep"}) | MODEL_KEYS
                         | SOLVER_KEYS)
        raise ValueError(f"unknown scene key {key!r}; allowed: {allowed} (or section.key)")
    if "physical" in homes and "physical" in cfg and key not in MODEL_KEYS:
        cfg["physical"][key] = value
    else:
        cfg.setdefault(homes[0], {})[key] = value


def _check_keys(d: dict, allowed: set, where: str) -> None:
    unknown = set(d) - allowed
    if unknown:
        raise ValueError(f"unknown key(s) {sorted(unknown)} in {where}; allowed: {sorted(allowed)}")


def _patches(model_cfg: dict) -> tuple[Patch, ...]:
    if "stripes" in model_cfg and "patches" in model_cfg:
        raise ValueError("model: give either 'patches' or 'stripes', not both")
    if "stripes" in model_cfg:
        st = model_cfg["stripes"]
        _check_keys(st, {"count", "active"}, "model.stripes")
        n = st["count"]
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"model.stripes.count = {n!r} is not allowed: it must be an integer >= 1")
        s0, s1 = model_cfg["sheet_start"], model_cfg["sheet_end"]
        w = (s1 - s0) / n
        out = []
        for k in st["active"]:
            if not (isinstance(k, int) and 1 <= k <= n):
                raise ValueError(f"model.stripes.active entry {k!r} is not allowed: stripes are "
                                 f"numbered 1..{n}")
            out.append(Patch(s0 + (k - 1) * w, s0 + k * w))
        return tuple(out)
    out = []
    for p in model_cfg.get("patches", []):
        if not (isinstance(p, (list, tuple)) and len(p) == 2):
            raise ValueError(f"model.patches entry {p!r} is not allowed: each patch is [start, end]")
        out.append(Patch(float(p[0]), float(p[1])))
    return tuple(out)


def _number(name, v, lo=None, integer=False):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float)) and not isinstance(v, bool)
    if not ok or not math.isfinite(v) or (lo is not None and v < lo):
        kind = "an integer" if integer else "a finite number"
        raise ValueError(f"{name} = {v!r} is not allowed: it must be {kind}"
                         + (f" >= {lo}" if lo is not None else ""))


def scene_from_config(cfg: dict) -> Scene:
    _check_keys(cfg, TOP_KEYS, "the scene")
    for sec, keys in (("model", MODEL_KEYS), ("solver", SOLVER_KEYS), ("physical", PHYSICAL_KEYS)):
        _check_keys(cfg.get(sec, {}), keys, sec)
    n_chamber = cfg.get("n_chamber", 256)
    _number("n_chamber", n_chamber, 8, integer=True)
    t_end = cfg.get("t_end")
    _number("t_end", t_end)
    if t_end <= 0:
        raise ValueError(f"t_end = {t_end} is not allowed: the final time must be after the start "
                         "t~ = 0")
    outs = cfg.get("outputs", [t_end])
    for t in outs:
        _number("outputs entry", t)
    times = tuple(sorted({float(t) for t in outs if 0 < t < t_end} | {float(t_end)}))
    solver = SolverOptions.from_dict(cfg.get("solver", {}))
    model_cfg = dict(cfg.get("model", {}))
    base = {k: v for k, v in model_cfg.items() if k not in ("patches", "stripes")}
    base["patches"] = _patches(model_cfg)
    runs = []
    if "physical" in cfg or "sweep" in cfg:
        ts = cfg.get("time_scale", "Ra")
        if ts not in TIME_SCALES:
            raise ValueError(f"time_scale = {ts!r} is not allowed: it must be one of {TIME_SCALES}")
        sweep = cfg.get("sweep", {})
        _check_keys(sweep, PHYSICAL_KEYS, "sweep")
        if len(sweep) > 1:
            raise ValueError("sweep: only one physical parameter may be swept at a time")
        items = [(k, v) for k, vals in sweep.items() for v in vals] or [(None, None)]
        for key, val in items:
            phys = dict(cfg.get("physical", {}))
            if key is not None:
                phys[key] = val
            numbers = PhysicalParameters(**phys).numbers(ts)
            numbers.pop("tau")
            label = f"{key}={val:g}" if key is not None else "run"
            m = {**numbers, **base}
            runs.append((label, SheetModel(**m)))
    else:
        runs.append(("run", SheetModel(**base)))
    return Scene(name=str(cfg.get("name", "scene")), description=str(cfg.get("description", "")),
                 n_chamber=n_chamber, times=times, flow=bool(cfg.get("flow", False)),
                 solver=solver, runs=tuple(runs), config=cfg)


def load_scene(scene: str, overrides: list[str] | tuple = ()) -> Scene:
    """A built-in scene name or a path to a TOML file, with KEY=VALUE overrides."""
    path = Path(scene)
    if path.suffix == ".toml" or path.exists():
        if not path.exists():
            raise ValueError(f"scene file {scene!r} does not exist")
        text = path.read_text()
    elif scene in builtin_scenes():
        text = resources.files("lubrication.scenes").joinpath(f"{scene}.toml").read_text()
    else:
        raise ValueError(f"unknown scene {scene!r}: give a TOML path or one of {builtin_scenes()}")
    cfg = tomllib.loads(text)
    if cfg.get("kind", "strip") == "plate":   # the 2D model (lubrication.plate_scene)
        from .plate_scene import apply_override, plate_scene_from_config
        for item in overrides:
            apply_override(cfg, *parse_assignment(item))
        return plate_scene_from_config(cfg)
    kind = cfg.pop("kind", "strip")
    if kind != "strip":
        raise ValueError(f"kind = {kind!r} is not allowed: it must be 'strip' (1D) or 'plate' (2D)")
    for item in overrides:
        _apply_override(cfg, *parse_assignment(item))
    return scene_from_config(cfg)

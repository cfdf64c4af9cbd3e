"""What a scene table is made of (see fullsim.scene for how tables are used)."""
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

REQUIRED = object()  # marks a key without default


@dataclass(frozen=True)
class Section:
    """keys: allowed keys -> default; named: table of named subtables;
    prepare(cfg); attach(sim, table, ctx); finish(sim, table, ctx) -> dict for meta.json."""
    name: str
    keys: dict
    named: bool = False
    prepare: Callable | None = None
    attach: Callable | None = None
    finish: Callable | None = None


@dataclass
class RunContext:
    outdir: Path | None
    meta: dict = field(default_factory=dict)
    monitors: list = field(default_factory=list)  # (every, fn(sim) -> True to stop the run)

"""What a scene table is made of (see fullsim.scene for how tables are used)."""
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REQUIRED = object()  # marks a key without default


@dataclass(frozen=True)
class Section:
    """keys: allowed keys -> default; named: a table of named subtables;
    prepare(cfg) edits the resolved config before the build;
    attach(sim, table, ctx) after the build adds couplers to sim and trackers to ctx
    (chemomorph.trackers: their finish() returns what goes into meta.json)."""
    name: str
    keys: dict
    named: bool = False
    prepare: Callable | None = None
    attach: Callable | None = None


@dataclass
class RunContext:
    """What the attach functions see: where outputs go (None: write nothing), the scene's
    resolved configuration (checkpoints store it), the run's trackers and its clock: the wall
    seconds of the parts before a --resume plus this part's, which checkpoints also store."""
    outdir: Path | None
    config: dict = field(default_factory=dict)
    trackers: list = field(default_factory=list)
    prior_wall_s: float = 0.0
    t_start: float = field(default_factory=time.perf_counter)

    def wall_s(self) -> float:
        """Wall seconds of the whole run so far, over every --resume."""
        return self.prior_wall_s + time.perf_counter() - self.t_start

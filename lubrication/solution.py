"""The result of one lubrication run: times, fields, statistics and why it stopped."""

from __future__ import annotations

from dataclasses import dataclass, field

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

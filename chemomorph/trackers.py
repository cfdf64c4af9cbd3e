"""Run trackers, shared by the lubrication solver and the 3D run loop (py-pde's model).

A tracker is an object with
  ``interval``               how often ``handle`` runs: every ``interval`` steps of the run
                             (lattice steps in fullsim, accepted integrator steps in lubrication);
  ``start(state, t)``        once, before the first step;
  ``handle(state, t)``       at every multiple of ``interval``; raise ``StopRun(reason)`` to end
                             the run early (the run then finishes normally and says why);
  ``finish(state, t)``       once at the end, also after StopRun or a failure; returns a dict
                             that the run merges into its metadata / statistics.
``state`` is what the model steps: the ``fullsim.engine.Simulation`` in 3D, a
``lubrication.solvers.StepState`` (discretisation and state vector) in lubrication; ``t`` is
the time step in 3D and t~ in lubrication.
"""

from __future__ import annotations

import time

__all__ = ["StopRun", "Tracker", "ProgressTracker", "WallClockTracker", "StopFileTracker", "CallbackTracker",
           "start_all", "finish_all"]


class StopRun(Exception):
    """Raised by a tracker's handle() to end the run; the message is the reason."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Tracker:
    interval: int = 1

    def start(self, state, t) -> None:
        pass

    def handle(self, state, t) -> None:
        pass

    def finish(self, state, t) -> dict:
        return {}


class ProgressTracker(Tracker):
    """A tqdm bar over the run's time; ``value(state, t)`` maps to the bar's units."""

    def __init__(self, total, interval: int = 1, value=None, postfix=None, **tqdm_options):
        self.total, self.interval, self.options = total, int(interval), tqdm_options
        self.value = value or (lambda state, t: t)
        self.postfix, self.bar = postfix, None

    def start(self, state, t):
        import sys

        from tqdm import tqdm
        self.bar = tqdm(total=self.total, initial=self.value(state, t),
                        **{"mininterval": 0.5, "file": sys.stderr, **self.options})

    def handle(self, state, t):
        self.bar.update(self.value(state, t) - self.bar.n)   # update() honours tqdm's refresh rate
        if self.postfix is not None:
            self.bar.set_postfix_str(self.postfix(state, t), refresh=False)

    def finish(self, state, t):
        if self.bar is not None:
            self.handle(state, t)
            self.bar.close()
        return {}


class WallClockTracker(Tracker):
    """Ends the run with StopRun('until') once ``minutes`` of wall-clock time have passed
    (0: at its first check)."""

    def __init__(self, minutes: float, interval: int = 1):
        if not minutes >= 0:
            raise ValueError(f"until = {minutes!r} is not allowed: it must be >= 0 wall-clock minutes")
        self.seconds, self.interval, self.deadline = 60.0 * float(minutes), int(interval), None

    def start(self, state, t):
        self.deadline = time.perf_counter() + self.seconds

    def handle(self, state, t):
        if time.perf_counter() > self.deadline:
            raise StopRun("until")


class StopFileTracker(Tracker):
    """Ends the run with StopRun('stop file') once the file ``path`` exists (``touch RUN/STOP``:
    a graceful stop that keeps the checkpoint).  A stop file left from before is removed at the
    start, so a resumed run goes on."""

    def __init__(self, path, interval: int = 1):
        from pathlib import Path

        self.path, self.interval = Path(path), int(interval)

    def start(self, state, t):
        self.path.unlink(missing_ok=True)

    def handle(self, state, t):
        if self.path.exists():
            self.path.unlink(missing_ok=True)
            raise StopRun("stop file")


class CallbackTracker(Tracker):
    """``fn(state, t)`` at every interval (return True to stop the run)."""

    def __init__(self, fn, interval: int = 1):
        self.fn, self.interval = fn, int(interval)

    def handle(self, state, t):
        if self.fn(state, t):
            raise StopRun("callback")


def start_all(trackers, state, t) -> None:
    for tr in trackers:
        tr.start(state, t)


def finish_all(trackers, state, t) -> dict:
    out = {}
    for tr in trackers:
        out.update(tr.finish(state, t) or {})
    return out

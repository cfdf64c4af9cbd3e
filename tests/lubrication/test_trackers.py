"""The run trackers in the lubrication solver: called at accepted steps, can stop the run."""
import numpy as np
import pytest

from chemomorph.trackers import CallbackTracker, StopRun, Tracker
from lubrication.model import SheetModel
from lubrication.solvers import solve


class Recorder(Tracker):
    def __init__(self, interval=1):
        self.interval, self.seen, self.started, self.finished = interval, [], None, None

    def start(self, state, t):
        self.started = (t, state.disc.unpack(state.y)[0].copy())

    def handle(self, state, t):
        self.seen.append(t)

    def finish(self, state, t):
        self.finished = t
        return {f"recorded_every_{self.interval}": len(self.seen)}


@pytest.mark.parametrize("method", ["cvode", "ida"])
def test_trackers_see_every_accepted_step_in_order(method):
    every, third = Recorder(), Recorder(interval=3)
    sol = solve(SheetModel(), 64, [0.004, 0.008], method_options(method), trackers=[every, third])
    assert sol.status == "completed"
    assert every.started[0] == 0.0 and np.all(every.started[1] == 1.0)   # h~ = 1 at the start
    assert len(every.seen) == sol.stats["steps"] and np.all(np.diff(every.seen) > 0)
    assert third.seen == every.seen[2::3]
    assert every.finished == pytest.approx(0.008) and sol.stats["recorded_every_1"] == len(every.seen)
    assert sol.stats["recorded_every_3"] == len(third.seen)


def test_stop_run_ends_with_status_stopped_and_keeps_the_outputs():
    def stop_late(state, t):
        return t > 0.005

    sol = solve(SheetModel(), 64, [0.004, 0.008, 0.012], trackers=[CallbackTracker(stop_late)])
    assert sol.status == "stopped" and "t~ = " in sol.message
    assert 0.005 < sol.t[-1] < 0.008 and 0.004 in sol.t


def test_a_tracker_error_is_not_swallowed():
    class Broken(Tracker):
        def handle(self, state, t):
            raise StopRun("enough")

    sol = solve(SheetModel(), 64, [0.004], trackers=[Broken()])
    assert sol.status == "stopped" and "enough" in sol.message


def method_options(method):
    from lubrication.options import SolverOptions
    return SolverOptions(method=method)

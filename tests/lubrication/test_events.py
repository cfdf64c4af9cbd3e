"""Terminal events and failures: named outcomes, partial results kept, no bad heights."""
import numpy as np

from lubrication.model import SheetModel
from lubrication.options import SolverOptions
from lubrication.solvers import solve


def test_touchdown_is_reported_with_time_and_position():
    model = SheetModel(cini_over_C0=10.0)       # flat sheet unstable, touches the bottom
    sol = solve(model, 128, [0.5, 1.0], SolverOptions())
    assert sol.status == "touchdown"
    ev = sol.event
    assert 0 < ev.time < 1.0 and model.sheet_start <= ev.position <= model.sheet_end
    assert abs(ev.value - SolverOptions().touchdown_height) < 1e-3
    assert sol.t[-1] == ev.time and np.all(sol.h > 0) and np.all(np.isfinite(sol.h))


def test_ceiling_contact_is_reported():
    model = SheetModel(cini_over_C0=10.0, h0_over_H=0.5)  # ceiling at 2 h0
    sol = solve(model, 128, [1.0], SolverOptions(ceiling_gap=0.5))
    assert sol.status in ("ceiling", "touchdown")
    assert np.all(sol.h < model.ceiling) and np.all(sol.h > 0)


def test_integrator_failure_keeps_results_and_says_when():
    sol = solve(SheetModel(), 128, [0.004, 0.008, 0.012], SolverOptions(max_num_steps=10))
    assert sol.status == "failed"
    assert "t~ =" in sol.message and "steps" in sol.message
    assert sol.t[0] == 0 and sol.t.size >= 2 and np.all(np.isfinite(sol.h))

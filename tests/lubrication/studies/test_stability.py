"""Stiff and extreme cases end in honest outcomes; contact regularisation; linear growth."""
import numpy as np
import pytest

from lubrication.discretisation import Discretisation
from lubrication.model import SheetModel
from lubrication.options import SolverOptions
from lubrication.solvers import solve
from lubrication.studies.stability import (
    C_BALANCE_TOL,
    CASES,
    H_BALANCE_TOL,
    BalanceTracker,
    fastest_mode_growth,
    run_case,
    tracked_balance_errors,
)


@pytest.mark.parametrize("case", [pytest.param(c, id=c.name, marks=pytest.mark.slow if c.slow else ())
                                  for c in CASES])
def test_case_ends_in_an_honest_outcome(case, tmp_path):
    row = run_case(case, tmp_path)
    assert row["honest"], row
    assert row["outcome"] in ("completed", "touchdown", "ceiling")
    assert row["h_min"] > 0 and row["h_max"] < 1 / SheetModel(**{
        k: v for k, v in case.changes.items() if k == "h0_over_H"}).h0_over_H
    saved = list(tmp_path.glob("*/solution.npz"))
    assert len(saved) == 1
    data = np.load(saved[0])
    assert data["t"][-1] == pytest.approx(row["t_reached"])


def test_balance_tracker_detects_a_broken_balance():
    """The check can fail: a solution whose c~ was tampered with breaks the c~ balance."""
    m = SheetModel()
    sol = solve(m, 128, [0.006, 0.012], SolverOptions(), trackers=[BalanceTracker()])
    disc = Discretisation(m, 128)
    ec, eh = tracked_balance_errors(sol, disc)
    assert ec < C_BALANCE_TOL and eh < H_BALANCE_TOL
    sol.c[-1] *= 1.01
    sol.h[-1] += 1e-4
    ec2, eh2 = tracked_balance_errors(sol, disc)
    assert ec2 > C_BALANCE_TOL and eh2 > H_BALANCE_TOL


def test_without_contact_regularisation_cini10_touches_down():
    sol = solve(SheetModel(cini_over_C0=10.0), 256, [1.0])
    assert sol.status == "touchdown" and sol.event.time < 0.1


def test_contact_regularisation_lets_cini10_run_to_t1():
    model = SheetModel(cini_over_C0=10.0, contact_strength=1e-3)
    sol = solve(model, 256, list(np.linspace(0.1, 1.0, 10)))
    assert sol.status == "completed" and sol.t[-1] == 1.0
    # the sheet rests on the wall inside the repulsive layer, not through it
    assert 0.1 * model.contact_range < sol.h.min() < model.contact_range


@pytest.mark.parametrize("cini", [10.0, 100.0])
def test_fastest_mode_grows_at_the_dispersion_rate(cini):
    g = fastest_mode_growth(cini)
    assert abs(g["k"] - g["k_max"]) < np.pi          # the integer mode nearest k_max
    assert g["relative_error"] < 5e-3, g


def test_balance_tracker_integrates_two_samples_by_the_trapezoid_rule():
    """A run that tracks exactly two steps: the integral of a linear rate is exact."""
    from lubrication.solvers import StepState
    disc = Discretisation(SheetModel(), 64)
    tr = BalanceTracker()
    y = disc.initial_state()
    tr.start(StepState(disc, y), 0.0)
    r0 = tr.rates[0][0]
    tr.handle(StepState(disc, y), 0.5)
    out = tr.finish(StepState(disc, y), 0.5)
    assert out["tracked_steps"] == 2 and out["reaction_integral"] == pytest.approx(0.5 * r0, rel=1e-12)

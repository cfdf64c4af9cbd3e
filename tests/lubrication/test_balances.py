"""Integral balances of eqns (23)-(24), symmetry, and solver agreement."""
import numpy as np
import pytest
from scipy.integrate import simpson

from lubrication.discretisation import Discretisation
from lubrication.model import SheetModel
from lubrication.options import SolverOptions
from lubrication.reference import rhs_reference, sheet_flux_reference
from lubrication.solvers import solve

MODEL = SheetModel()
TIMES = np.linspace(0.0, 0.012, 121)[1:]


@pytest.fixture(scope="module")
def fine_run():
    return solve(MODEL, 256, TIMES, SolverOptions(rtol=1e-10, atol=1e-14))


def test_reactant_balance_instantaneous_to_round_off():
    disc = Discretisation(MODEL, 256)
    rng = np.random.default_rng(0)
    y = disc.pack(1 + 1e-3 * rng.standard_normal(disc.n_sheet), 0.1 * rng.random(256))
    _, dc = disc.unpack(rhs_reference(disc, y))
    _, c = disc.unpack(y)
    m = MODEL
    reaction = m.Q * disc.patch_fraction * (m.cini_over_C0 - c) / (m.KM_over_C0 + m.cini_over_C0 - c)
    # diffusion sums to zero up to round-off in the terms themselves
    assert abs(dc.sum() - reaction.sum()) < 64 * np.finfo(float).eps * np.abs(dc).sum()


def test_reactant_balance_over_time(fine_run):
    """integral of c~ at t equals the time integral of the integrated reaction term."""
    sol, m = fine_run, MODEL
    disc = Discretisation(m, 256)
    dx = disc.dx
    total = sol.c.sum(axis=1) * dx
    react = (m.Q * disc.patch_fraction[None, :] * (m.cini_over_C0 - sol.c)
             / (m.KM_over_C0 + m.cini_over_C0 - sol.c)).sum(axis=1) * dx
    produced = simpson(react, x=sol.t)
    assert abs(total[-1] - produced) < 1e-7 * produced


def test_sheet_volume_changes_by_the_end_fluxes(fine_run):
    """d/dt of the integral of h~ equals q(right end) - q(left end): fluid enters under the
    sheet from the sides (not conservation)."""
    sol = fine_run
    disc = Discretisation(MODEL, 256)
    ends = np.array([sheet_flux_reference(disc, sol.h[k], sol.c[k])[[0, -1]]
                     for k in range(sol.t.size)])
    inflow = simpson(ends[:, 1] - ends[:, 0], x=sol.t)
    change = (sol.h[-1] - sol.h[0]).sum() * disc.dx
    assert abs(inflow) > 1e-6                       # the balance is not trivially zero
    assert abs(change - inflow) < 1e-4 * abs(inflow)


def test_symmetric_scene_stays_symmetric(fine_run):
    sol = fine_run
    # round-off breaks the mirror symmetry; the integrator keeps it within its tolerance
    rtol = 1e-10
    assert np.abs(sol.h[-1] - sol.h[-1][::-1]).max() < 10 * rtol * np.abs(sol.h[-1]).max()
    assert np.abs(sol.c[-1] - sol.c[-1][::-1]).max() < 1e-6 * sol.c[-1].max()
    assert np.abs(sol.h[-1] - 1).max() > 1e-4        # and the profile is not trivially flat


@pytest.mark.parametrize("method, linsolver", [("cvode", "sparse"), ("ida", "band"),
                                               ("scipy-bdf", "band"), ("scipy-radau", "band"),
                                               ("cvode-plain", "sparse")])
def test_integrators_agree_within_tolerance(fine_run, method, linsolver):
    t = [0.004, 0.008, 0.012]
    ref = fine_run
    sol = solve(MODEL, 256, t, SolverOptions(method=method, linsolver=linsolver,
                                             rtol=1e-8, atol=1e-12))
    assert sol.success, sol.message
    k = [int(np.argmin(abs(ref.t - tt))) for tt in t]
    dh = np.abs(sol.h[1:] - ref.h[k]).max() / np.abs(ref.h[k] - 1).max()
    dc = np.abs(sol.c[1:] - ref.c[k]).max() / ref.c[k].max()
    assert dh < 1e-3 and dc < 1e-4, (dh, dc)


def test_cvode_band_equals_sparse_linear_solver():
    t = [0.012]
    a = solve(MODEL, 128, t, SolverOptions(linsolver="band", rtol=1e-9, atol=1e-13))
    b = solve(MODEL, 128, t, SolverOptions(linsolver="sparse", rtol=1e-9, atol=1e-13))
    assert np.abs(a.h - b.h).max() < 1e-9

"""Flow reconstruction (eqns 15-18) against the solver's flux; Table 4 against the paper."""
import numpy as np
import pytest

from lubrication.discretisation import Discretisation
from lubrication.flow import reconstruct_flow, sheet_flux_at_centres
from lubrication.model import SheetModel
from lubrication.params import PhysicalParameters
from lubrication.solvers import solve


@pytest.fixture(scope="module")
def state():
    m = SheetModel()
    sol = solve(m, 256, [0.012])
    return m, Discretisation(m, 256), sol.h[-1], sol.c[-1]


def test_flux_under_the_sheet_equals_the_solvers_flux(state):
    """psi-(x, h) = -q(x) + const: the volume flux below the sheet from eqn (16b) is the flux
    of eqn (23) (kinematic condition), computed independently."""
    m, disc, h, c = state
    flow = reconstruct_flow(disc, h, c)
    q = sheet_flux_at_centres(disc, h, c)
    d = flow.sheet_flux + q
    inner = slice(5, -5)
    assert np.ptp(d[inner]) < 2e-3 * np.ptp(q[inner])


def test_zero_net_flux_through_each_section(state):
    """psi is zero on both walls: the flux above equals minus the flux below (eqn 18)."""
    m, disc, h, c = state
    flow = reconstruct_flow(disc, h, c)
    assert np.allclose(flow.psi_above[:, 0], flow.psi_below[:, -1], atol=1e-12 * np.abs(flow.psi_below).max() + 1e-300)
    assert np.allclose(flow.u_below[:, 0], 0) and np.allclose(flow.u_above[:, -1], 0)


def test_two_vortices_above_the_patch(state):
    m, disc, h, c = state
    flow = reconstruct_flow(disc, h, c)
    mid = flow.psi_above[:, flow.psi_above.shape[1] // 2]
    left, right = mid[disc.x < 0.5], mid[disc.x > 0.5]
    assert np.sign(left[np.argmax(abs(left))]) == -np.sign(right[np.argmax(abs(right))])


def test_table4_from_the_methods_parameters():
    p = PhysicalParameters()
    expect = {"B": dict(tau=9.7e9, Ra=4.7e6, D=8.7e5),
              "Ra": dict(tau=2.1e3, B=2.1e-7, D=0.19, Q=0.19),
              "D": dict(tau=1.1e4, B=1.1e-6, Ra=5.4),
              "Q": dict(tau=1.1e4, B=1.1e-6, Ra=5.4)}
    for ts, vals in expect.items():
        n = p.numbers(ts)
        for k, v in vals.items():
            # the paper prints two digits, sometimes truncated (B on tau_D is 1.15e-6)
            assert n[k] == pytest.approx(v, rel=0.05), (ts, k, n[k])
    tau = p.time_scale("Ra")
    assert [round(t * tau) for t in (0.004, 0.008, 0.012)] == [8, 17, 25]
    assert p.numbers("Ra")["Ra"] == pytest.approx(1.0)


def test_physical_parameters_reject_bad_values():
    with pytest.raises(ValueError, match="h0"):
        PhysicalParameters(h0=2e-3)
    with pytest.raises(ValueError, match="mu"):
        PhysicalParameters(mu=-1)

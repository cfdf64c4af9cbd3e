"""The held-net leak (fullsim.tools.permeability): momentum balance, Darcy scaling, a denser net leaks less."""
import numpy as np
import pytest

from fullsim.tools import permeability as pm


@pytest.fixture(scope="module")
def coarse():
    return pm.measure(3.0, 3.0, box=6, height=12)


def test_the_net_carries_the_whole_drive(coarse):
    # periodic box at steady state: the nodes' forces balance the body force on every cell
    assert coarse["steady"]
    assert abs(coarse["force_balance"]) < 1e-4
    assert coarse["max_displacement_dx"] < 0.1


def test_kappa_is_a_property_of_the_net_not_of_the_drive_or_the_box(coarse):
    # Darcy: <u_z> = kappa dp / eta with dp = G H.  Twice the height doubles dp at the same G; twice
    # the drive doubles dp at the same H.  kappa must stay put in both (creeping flow)
    tall = pm.measure(3.0, 3.0, box=6, height=24)
    strong = pm.measure(3.0, 3.0, box=6, height=12, drive=2 * pm.DRIVE)
    assert coarse["kappa_dx"] > 0
    assert tall["kappa_dx"] == pytest.approx(coarse["kappa_dx"], rel=0.05)
    assert strong["kappa_dx"] == pytest.approx(coarse["kappa_dx"], rel=1e-3)
    assert strong["uz_mean"] == pytest.approx(2 * coarse["uz_mean"], rel=1e-3)


def test_a_denser_net_leaks_less(coarse):
    dense = pm.measure(1.5, 3.0, box=6, height=12)
    assert dense["steady"]
    assert 0 < dense["kappa_dx"] < 0.1 * coarse["kappa_dx"]


def test_bad_input_is_refused_before_a_run():
    with pytest.raises(ValueError, match="spacing = 2.5"):
        pm.net_positions(6, 2.5, 12)
    with pytest.raises(ValueError, match="tau"):
        pm.measure(3.0, 0.5, box=6, height=12)
    with pytest.raises(ValueError, match="height"):
        pm.measure(3.0, 3.0, box=6, height=6)


def test_own_weight_leak_scales_with_kappa_and_weight():
    # v = kappa (rho_s - rho0) t g / eta: 1 dx of kappa under the fig2b sheet's weight
    v = pm.own_weight_leak(1.0, excess_density=0.011, thickness=0.26e-3, dx=1e-4, nu=1e-6)
    assert v == pytest.approx(1e-4 * 0.011 * 0.26e-3 * 9.81 / 1e-3 / 1e-4 * 1800, rel=1e-12)
    assert pm.own_weight_leak(2.0, excess_density=0.022) == pytest.approx(4 * pm.own_weight_leak(1.0), rel=1e-12)


def test_a_run_still_falling_is_flagged_as_an_upper_bound():
    decaying = {"steady": False, "uz_history": list(1e-9 * 0.99 ** np.arange(40))}
    assert pm.falling(decaying)
    assert not pm.falling({**decaying, "steady": True})
    wobbling = {"steady": False, "uz_history": [1e-9 * (1 + 0.01 * (-1) ** i) for i in range(40)]}
    assert not pm.falling(wobbling)
    rows = [{"tau": 1.0, "spacing_dx": 1.5, "kappa_dx": 1e-4, "own_weight_dx_per_30min": 5e-3, **decaying}]
    assert "1 still falling" in pm.summary(rows)

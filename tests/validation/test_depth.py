"""The floor drive of a depth profile (validation.depth) against a second method: the long-wave
Stokes layer solved by finite differences."""
import numpy as np
import pytest

from validation import depth


def _stokes_floor_gradient(anomaly_x, H, n):
    """P0_x / (g rho0 beta) from mu u'' = P_x(z) = P0_x - int_0^z a, u(0) = u(H) = 0 and zero net flux, on
    n interior nodes (second-order differences, trapezoid flux)."""
    z = np.linspace(0.0, H, n + 2)
    h = z[1] - z[0]
    a = anomaly_x(z)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * h)])        # int_0^z a
    lap = (np.diag(-2.0 * np.ones(n)) + np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1)) / h**2

    def flux(p0):
        u = np.concatenate([[0.0], np.linalg.solve(lap, (p0 - cum)[1:-1]), [0.0]])
        return np.trapezoid(u, z)

    f0, f1 = flux(0.0), flux(1.0)
    return -f0 / (f1 - f0)          # flux is linear in P0_x


def _near_floor(z):
    return np.exp(-((z - 0.15) / 0.1) ** 2) + 0.3 * z


def test_the_weight_is_the_stokes_layers_floor_gradient_at_second_order():
    H = 1.0
    zf = (np.arange(20000) + 0.5) / 20000 * H
    exact = depth.floor_pressure_gradient(_near_floor(zf), zf, H)
    errs = [abs(_stokes_floor_gradient(_near_floor, H, n) - exact) for n in (25, 50, 100, 200)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert orders == pytest.approx([2.0, 2.0, 2.0], abs=0.1)       # the difference is the solver's h^2 error
    assert errs[-1] < 1e-4 * abs(exact)
    # the depth-mixed weight (1/2 everywhere) misses the near-floor profile by 25 %: the test can tell them apart
    assert abs(0.5 * _near_floor(zf).mean() - exact) > 0.2 * exact


def test_mixed_and_floor_held_columns():
    """A column mixed over its depth gives the lubrication's drive (factor 1); one held in the bottom cell
    of many, twice it; a product f(x) g(z) gives 2 int g phi / int g."""
    x = np.linspace(0.0, 1.0, 40)
    f = np.cos(2 * np.pi * x)
    assert depth.drive_factor(np.outer(f, np.ones(15))) == pytest.approx(1.0, rel=1e-12)
    nz = 400
    g = np.zeros(nz)
    g[0] = 1.0
    assert depth.drive_factor(np.outer(f, g)) == pytest.approx(2.0, abs=1e-4)
    s = (np.arange(15) + 0.5) / 15
    g = np.exp(-s / 0.2)
    assert depth.drive_factor(np.outer(f, g) + 3.0) == pytest.approx(
        2 * (g * depth.pressure_weight(s)).sum() / g.sum(), rel=1e-12)
    assert depth.depth_centroid(np.outer(1 + 0 * f, np.ones(15))) == pytest.approx(0.5)


@pytest.mark.parametrize("case, match", [("fig6", "LAYOUT:LENGTH"), ("fig7:40", "fig8sN"), ("fig8s4:100", "odd"),
                                         ("fig6:8", "integer >= 16")])
def test_a_bad_case_is_refused(case, match):
    with pytest.raises(ValueError, match=match):
        depth.parse_case(case)


def test_a_field_without_drive_is_refused():
    with pytest.raises(ValueError, match="does not vary in x"):
        depth.drive_factor(np.ones((10, 15)))

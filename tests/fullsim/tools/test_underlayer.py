"""Density deficit of the fluid under the sheet (fullsim.tools.underlayer) on fields of known value."""
import numpy as np
import pytest

from fullsim.tools.underlayer import density_field, underlayer

BETA = 1.056e-5  # m^3/mol (H2O2)


def _sheet(nx=30, n=8, z=1.3, spacing=1.5):
    """Flat n x n nodes centred in an nx x nx box, at height z."""
    s = (np.arange(n) - (n - 1) / 2) * spacing + nx / 2
    x, y = np.meshgrid(s, s, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def test_density_field_is_the_boussinesq_sum():
    conc = np.stack([np.full((3, 3, 2), 2.0), np.full((3, 3, 2), 5.0)])
    rho = density_field(conc, [1e-5, -2e-5], 1000.0)
    assert np.allclose(rho, 1000.0 * (2.0 * 1e-5 - 5.0 * 2e-5))


def test_deficit_and_load_of_a_depleted_gap():
    nx, nz, dC = 30, 6, 1.5
    pos = _sheet(nx)
    conc = np.full((1, nx, nx, nz), 50.0)
    i, j = pos[:, 0].astype(int), pos[:, 1].astype(int)
    conc[0, i, j, 0] -= dC                      # depleted cells under the nodes only
    conc[0, :, :, 1:] -= 3.0                    # layers above: must not enter the deficit
    u = underlayer(conc, [BETA], 1000.0, pos, excess_density=0.008, thickness_dx=2.6)
    want = 1000.0 * BETA * dC
    assert u["resting_nodes"] == len(pos)
    assert u["deficit"] == pytest.approx(want, rel=1e-12)
    assert u["load"] == pytest.approx(want * 1.3 / (0.008 * 2.6), rel=1e-12)
    # a sheet twice as heavy carries half the load index
    u2 = underlayer(conc, [BETA], 1000.0, pos, excess_density=0.016, thickness_dx=2.6)
    assert u2["load"] == pytest.approx(u["load"] / 2, rel=1e-12)


def test_lifted_nodes_are_not_resting_and_a_full_box_is_refused():
    conc = np.full((1, 30, 30, 6), 50.0)
    u = underlayer(conc, [BETA], 1000.0, _sheet(z=5.0), 0.008, 2.6)
    assert u["resting_nodes"] == 0 and np.isnan(u["deficit"])
    with pytest.raises(ValueError, match="far"):
        underlayer(conc, [BETA], 1000.0, _sheet(nx=30, n=20, spacing=1.5), 0.008, 2.6)

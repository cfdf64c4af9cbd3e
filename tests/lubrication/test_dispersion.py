"""Linear growth of small perturbations against s(k) = M(1)(2 Ra e c_ini k^2 - B k^6)."""
import numpy as np
import pytest

from lubrication import kernels
from lubrication.discretisation import Discretisation
from lubrication.model import SheetModel


def _growth_rate(model, n, mode, t_end):
    """Growth rate of cos(2 pi mode x) on a periodic sheet, from an integration with CVODE."""
    import sksundae as sun
    disc = Discretisation(model, n)
    args = disc.arrays()
    eps = 1e-5
    y0 = disc.pack(1 + eps * np.cos(2 * np.pi * mode * disc.x), np.zeros(n))

    def rhs(t, y, yp):
        kernels.rhs_ode(y, yp, *args)

    r = sun.cvode.CVODE(rhs, rtol=1e-12, atol=1e-18, linsolver="dense",
                        max_num_steps=100000).solve([0, t_end], y0)
    h = r.y[-1][disc.h_index] - 1
    amp = 2 * np.mean(h * np.cos(2 * np.pi * mode * disc.x))
    return np.log(amp / eps) / t_end


@pytest.mark.parametrize("cini, mode", [(1.0, 4), (1.0, 6), (10.0, 6), (0.0, 3)])
def test_growth_rate_matches_dispersion_relation(cini, mode):
    model = SheetModel(sheet_start=0.0, sheet_end=1.0, sheet_ends="periodic", patches=(),
                       cini_over_C0=cini)
    k = 2 * np.pi * mode
    s_exact = model.growth_rate(k)
    t_end = 1.0 / abs(s_exact)
    s = {n: _growth_rate(model, n, mode, t_end) for n in (128, 256)}
    err = {n: abs(s[n] - s_exact) / abs(s_exact) for n in s}
    assert err[256] < (k / 256) ** 2, (s, s_exact)   # second-order error bound
    assert err[128] / err[256] > 3.5       # the discrete rate converges at second order


def test_fastest_mode_is_where_the_relation_peaks():
    m = SheetModel(cini_over_C0=2.0)
    k = m.fastest_wavenumber()
    assert m.growth_rate(k) > m.growth_rate(0.99 * k)
    assert m.growth_rate(k) > m.growth_rate(1.01 * k)


@pytest.mark.parametrize("cini, buoyancy, mode", [(10.0, -2.0, 4), (1.0, 10.0, 6)])
def test_the_sheets_own_buoyancy_sets_the_growth(cini, buoyancy, mode):
    """With sheet_buoyancy_over_C0 the h_x term takes the sheet's buoyancy, not c_ini: a sheet heavier
    than the solution (< 0) damps every mode, whatever c_ini."""
    model = SheetModel(sheet_start=0.0, sheet_end=1.0, sheet_ends="periodic", patches=(),
                       cini_over_C0=cini, sheet_buoyancy_over_C0=buoyancy)
    k = 2 * np.pi * mode
    s_exact = model.growth_rate(k)
    assert (s_exact < 0) == (buoyancy < 0)
    s = _growth_rate(model, 256, mode, 1.0 / abs(s_exact))
    assert abs(s - s_exact) / abs(s_exact) < (k / 256) ** 2, (s, s_exact)


def test_a_heavy_sheet_has_no_fastest_mode():
    with pytest.raises(ValueError, match="no mode grows"):
        SheetModel(sheet_buoyancy_over_C0=-0.01).fastest_wavenumber()

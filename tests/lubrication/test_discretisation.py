"""Discretisation: numba vs numpy, exact Jacobian, bandwidth, observed spatial order."""
import numpy as np
import pytest

from lubrication import kernels
from lubrication.discretisation import Discretisation
from lubrication.model import Patch, SheetModel
from lubrication.options import SolverOptions
from lubrication.reference import rhs_reference
from lubrication.solvers import solve

PERIODIC = SheetModel(sheet_start=0.0, sheet_end=1.0, sheet_ends="periodic",
                      patches=(Patch(0.3, 0.7),))


def _random_state(disc, seed=0):
    rng = np.random.default_rng(seed)
    h = 1 + 0.02 * np.sin(9 * disc.x) + 1e-3 * rng.standard_normal(disc.n_sheet)
    c = 0.05 * rng.random(disc.n_chamber)
    return disc.pack(h, c)


@pytest.mark.parametrize("model", [SheetModel(), PERIODIC], ids=["free", "periodic"])
def test_numba_rhs_matches_numpy_reference(model):
    disc = Discretisation(model, 128)
    y = _random_state(disc)
    out = np.empty(disc.size)
    kernels.rhs_ode(y, out, *disc.arrays())
    ref = rhs_reference(disc, y)
    assert np.max(np.abs(out - ref)) <= 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize("model", [SheetModel(), PERIODIC], ids=["free", "periodic"])
def test_analytic_jacobian_matches_finite_differences(model):
    disc = Discretisation(model, 64)
    y = _random_state(disc, 1)
    slots = np.zeros(disc.jac_cols.shape)
    kernels.jac_ode(y, slots, disc.jac_cols, *disc.arrays())
    J = np.zeros((disc.size, disc.size))
    kernels.jac_to_dense(slots, disc.jac_cols, J)
    Jfd = np.zeros_like(J)
    for k in range(disc.size):
        step = 1e-7 * max(1.0, abs(y[k]))
        yp, ym = y.copy(), y.copy()
        yp[k] += step
        ym[k] -= step
        Jfd[:, k] = (rhs_reference(disc, yp) - rhs_reference(disc, ym)) / (2 * step)
    scale = np.max(np.abs(Jfd))
    assert np.max(np.abs(J - Jfd)) < 1e-7 * scale
    # the sparsity pattern holds every structural nonzero
    assert np.all(Jfd[disc.sparsity.toarray() == 0] == 0)


def test_state_layout_is_banded_with_half_bandwidth_six():
    disc = Discretisation(SheetModel(), 256)
    assert (disc.lband, disc.uband) == (6, 6)
    # c does not depend on h (one-way coupling)
    dense = disc.sparsity.toarray()
    assert not dense[np.ix_(disc.c_index, disc.h_index)].any()


def test_free_end_ghosts_satisfy_the_end_conditions():
    """A cubic is reproduced only if its h_xx, h_xxx vanish at the end: the ghosts make the
    discrete h_xx, h_xxx, h_xxxx zero on the end face."""
    from lubrication.reference import ghost_extend
    rng = np.random.default_rng(3)
    h = rng.random(10)
    he = ghost_extend(h, periodic=False)
    g = he[:6]  # h_-3 .. h_2
    hxx = (g[1] - g[2] - g[3] + g[4]) / 2
    hxxx = -g[1] + 3 * g[2] - 3 * g[3] + g[4]
    hxxxx = (g[0] - 3 * g[1] + 2 * g[2] + 2 * g[3] - 3 * g[4] + g[5]) / 2
    assert abs(hxx) < 1e-14 and abs(hxxx) < 1e-14 and abs(hxxxx) < 1e-14


def test_observed_spatial_order_is_two_including_the_end_rows():
    """Richardson on a grid sequence (patch edges on faces of every grid): the max-norm
    error of h~ - 1, which sits at the sheet's end rows, and of c~ fall by ~4 per halving."""
    model = SheetModel(patches=(Patch(0.3125, 0.6875),))
    opts = SolverOptions(rtol=1e-11, atol=1e-15)
    sols = [solve(model, n, [0.012], opts) for n in (128, 256, 512, 1024)]
    assert all(s.success for s in sols)

    def coarsen(a):
        return 0.5 * (a[0::2] + a[1::2])

    eh = [np.abs(a.h[-1] - coarsen(b.h[-1])) for a, b in zip(sols, sols[1:])]
    ec = [np.abs(a.c[-1] - coarsen(b.c[-1])).max() for a, b in zip(sols, sols[1:])]
    order_h = [np.log2(eh[k].max() / eh[k + 1].max()) for k in range(2)]
    order_end = [np.log2(eh[k][0] / eh[k + 1][0]) for k in range(2)]
    order_c = [np.log2(ec[k] / ec[k + 1]) for k in range(2)]
    assert min(order_h) > 1.85, order_h
    assert min(order_end) > 1.85, order_end
    assert min(order_c) > 1.85, order_c


def test_jacobian_with_contact_regularisation_matches_finite_differences():
    model = SheetModel(contact_strength=1e-3, contact_range=0.1, contact_width=40.0)
    disc = Discretisation(model, 64)
    rng = np.random.default_rng(5)
    h = 0.06 + 0.08 * rng.random(disc.n_sheet)      # straddles the repulsive layer
    y = disc.pack(h, 0.05 * rng.random(64))
    slots = np.zeros(disc.jac_cols.shape)
    kernels.jac_ode(y, slots, disc.jac_cols, *disc.arrays())
    J = np.zeros((disc.size, disc.size))
    kernels.jac_to_dense(slots, disc.jac_cols, J)
    out = np.empty(disc.size)
    kernels.rhs_ode(y, out, *disc.arrays())
    ref = rhs_reference(disc, y)
    assert np.max(np.abs(out - ref)) <= 1e-12 * np.max(np.abs(ref))
    for k in disc.h_index[::5]:
        step = 1e-8
        yp, ym = y.copy(), y.copy()
        yp[k] += step
        ym[k] -= step
        col = (rhs_reference(disc, yp) - rhs_reference(disc, ym)) / (2 * step)
        assert np.max(np.abs(J[:, k] - col)) < 1e-5 * np.max(np.abs(col))


def test_numba_dae_residual_vanishes_on_the_numpy_reference_rates():
    """IDA's residual F(y, y') is zero when y' is the numpy reference right-hand side and
    p = B h_xxxx: the DAE form is the same discretisation as the ODE form."""
    from lubrication.solvers import _dae_args
    model = SheetModel()
    ode, dae = Discretisation(model, 128), Discretisation(model, 128, form="dae")
    y = _random_state(ode, 2)
    h, c = ode.unpack(y)
    dh, dc = ode.unpack(rhs_reference(ode, y))
    yd, ypd = dae.pack(h, c), np.zeros(dae.size)
    ypd[dae.h_index], ypd[dae.c_index] = dh, dc
    res = np.empty(dae.size)
    kernels.residual_dae(yd, ypd, res, *_dae_args(dae))
    assert np.max(np.abs(res[dae.h_index])) < 1e-12 * np.max(np.abs(dh))
    assert np.max(np.abs(res[dae.c_index])) < 1e-12 * np.max(np.abs(dc))
    assert np.max(np.abs(res[dae.p_index])) < 1e-12 * np.max(np.abs(yd[dae.p_index]))

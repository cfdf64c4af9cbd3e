"""Steady sheets and their branches (lubrication.plate_steady) against the plate's own time integration."""
import numpy as np
import pytest

from lubrication.options import SolverOptions
from lubrication.plate import PlateModel, Rect
from lubrication.plate_discretisation import PlateDiscretisation
from lubrication.plate_solver import solve_plate
from lubrication.plate_steady import (
    SteadyFailed,
    chamber_field,
    continue_branch,
    flat_start,
    loaded_sheet,
    pseudo_arclength,
    steady_sheet,
)

TIGHT = SolverOptions(method="ida", linsolver="gmres", rtol=1e-7, atol=1e-10)


def _frozen(n=16, weight=6.7e-3):
    """A weighted sheet on the floor's contact over a chamber whose reactant stands still (Q = D = 0): a
    Gaussian deficit c* under the sheet's centre, so the time integration holds c* too."""
    m = PlateModel(Ra=1.0, B=4.9e-7, D=0.0, Q=0.0, h0_over_H=0.24, sheet=Rect(0.125, 0.875, 0.125, 0.875),
                   patches=(), sheet_buoyancy_over_C0=-0.0194, sheet_weight=weight, contact_strength=1e-3,
                   contact_range=0.95)
    d = PlateDiscretisation(m, n)
    X, Y = np.meshgrid(d.xc, d.yc, indexing="ij")
    c = (0.4 * np.exp(-((X - 0.5) ** 2 + (Y - 0.5) ** 2) / 0.02)).ravel()
    return m, d, c


def _u(d, y):
    return np.concatenate([y[d.h_index], y[d.p_index]])


def test_the_steady_sheet_is_where_the_time_integration_settles():
    """From the flat sheet, the steady solve and IDA run to t~ = 20 reach the same lifted sheet (h~ to 1e-4;
    the dome rises to about 3 h0, far from the start)."""
    m, d, c = _frozen()
    y0 = d.consistent(np.ones((d.nx, d.ny)), c.reshape(d.Nx, d.Ny))
    sol = solve_plate(m, d.n, [10.0, 20.0], TIGHT, initial=y0)
    assert sol.success
    u, _ = steady_sheet(d, c, _u(d, y0))
    h = u[:d.n_sheet].reshape(d.nx, d.ny)
    assert h.max() > 2.5
    assert np.abs(h - sol.h[-1]).max() < 1e-4
    assert np.abs(sol.h[-1] - sol.h[-2]).max() < 1e-4            # and the run has settled there


def test_a_branch_point_is_where_the_time_integration_settles():
    """Continued in the sheet's weight from 6.7e-3 to 2 x, the branch's last point is the sheet that IDA
    reaches from flat at that weight (h~ to 1e-4)."""
    m, d, c = _frozen()
    y0 = d.consistent(np.ones((d.nx, d.ny)), c.reshape(d.Nx, d.Ny))
    w0 = m.sheet_weight
    br = continue_branch(lambda w: (d.with_model(sheet_weight=w), c), _u(d, y0), w0, 2 * w0,
                         param="sheet_weight", ds=0.1, ds_max=0.3)
    assert br.status == "completed", br.message
    w_end = float(br.lam[-1])
    assert w_end >= 2 * w0 * (1 - 1e-9) and br.lam.size >= 4
    m2 = m.replace(sheet_weight=w_end)
    sol = solve_plate(m2, d.n, [20.0], TIGHT, initial=PlateDiscretisation(m2, d.n).consistent(
        np.ones((d.nx, d.ny)), c.reshape(d.Nx, d.Ny)))
    assert sol.success
    assert np.abs(br.h[-1] - sol.h[-1]).max() < 1e-4


def test_the_chamber_field_is_the_runs():
    """chamber_field, the reactant's own integration, gives the plate run's c~ (no flow carries it)."""
    m = PlateModel(Ra=1.0, B=2.1e-7, D=0.19, Q=0.19, sheet=Rect(0.25, 0.75, 0.25, 0.75),
                   patches=(Rect(0.375, 0.625, 0.375, 0.625),))
    d = PlateDiscretisation(m, 16)
    sol = solve_plate(m, 16, [0.1], TIGHT)
    assert sol.success
    assert np.abs(chamber_field(d, 0.1) - sol.c[-1].ravel()).max() < 1e-6 * np.abs(sol.c[-1]).max()


def test_with_model_refuses_what_the_operators_hold():
    _, d, _ = _frozen(16)
    with pytest.raises(ValueError, match=r"\['B'\] are held by the operators"):
        d.with_model(B=1.0)
    with pytest.raises(ValueError, match="may not switch the contact"):
        d.with_model(contact_strength=0.0)


def test_a_steady_solve_that_fails_says_so():
    _, d, c = _frozen(16)
    u0 = np.concatenate([np.ones(d.n_sheet), np.zeros(d.n_chamber)])
    with pytest.raises(SteadyFailed, match="iterations without converging"):
        steady_sheet(d, c, u0, max_iter=2)


def test_pseudo_arclength_finds_the_folds_of_an_s_curve():
    """u^3 - u + lam = 0 (three uncoupled copies): the branch from lam = -1 (u = 1.3247) to lam = 1 turns at
    the folds lam = +-2 / (3 sqrt 3) and ends on the lower sheet, u = -1.3247, at lam = 1."""
    import scipy.sparse as sp

    G = lambda u, lam: u**3 - u + lam                     # noqa: E731
    J = lambda u, lam: sp.diags(3 * u**2 - 1).tocsc()     # noqa: E731
    u0 = np.full(3, 1.324717957244746)
    r = pseudo_arclength(G, J, u0, -1.0, 1.0, np.full(3, 1 / 3), ds=0.02, ds_max=0.05, max_points=500)
    assert r["status"] == "completed", r["message"]
    fold = 2 / (3 * np.sqrt(3))
    assert [f["lam"] for f in r["folds"]] == pytest.approx([fold, -fold], abs=2e-3)
    assert r["lam"][-1] >= 1.0 and np.all(r["u"][-1] < -1.3)
    assert np.abs(G(r["u"], r["lam"][:, None])).max() < 1e-8     # every point on the curve


@pytest.mark.parametrize("bending", ["plate", "network"])
def test_the_lifts_steady_sheet_carries_its_column_as_a_load(bending):
    """A lift (an upward force on the fluid over the sheet's centre) with no reactant and no sheet buoyancy
    in the drive: the upper layer's drive is then a gradient, so at steady state both layers are at rest and
    the sheet carries the force's column integral Phi as its load.  The full steady problem (fluxes,
    pressure, open chamber) gives the sheet alone under Phi (loaded_sheet) to 1e-7, and a dome."""
    m = PlateModel(Ra=1.0, B=4.9e-7, D=0.0, Q=0.0, h0_over_H=0.24, sheet=Rect(0.125, 0.875, 0.125, 0.875),
                   patches=(), sheet_buoyancy_over_C0=0.0, sheet_weight=6.7e-3, contact_strength=1e-3,
                   contact_range=0.95, lift=0.3, lift_sigma=0.06, bending=bending)
    d = PlateDiscretisation(m, 32)
    c = np.zeros(d.n_c)
    u, _ = steady_sheet(d, c, flat_start(d, c))
    h = u[:d.n_sheet]
    phi = (d.lift_total * d.phi_unit).reshape(d.Nx, d.Ny)[d.ia:d.ia + d.nx, d.ja:d.ja + d.ny]
    assert phi[0].max() < 1e-7 * phi.max()                     # the force's column is off the sheet's edges
    alone = loaded_sheet(d, phi)
    assert h.max() > 1.5                                       # a dome, not a dent
    np.testing.assert_allclose(h, alone, rtol=0, atol=1e-7)   # the steady solve stops at |G| < 1e-10

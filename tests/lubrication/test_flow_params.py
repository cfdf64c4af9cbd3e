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


# the Methods' list in a 3D scene's own terms: F = kappa_b / b0 with b0 = 1.5 dx, h0 = 1.2 x r0 dx,
# r = 2 r_m / H, beta(H2O2) = 1e-5 m^3/mol (the box is already L = 4 mm, H = 1.5 mm, D = 1.43e-9)
METHODS_IN_3D = ["sheet.kappa_b=2.25e-19", "sheet.r0_dx=1.25", "sheet.wall_r0_dx=1.25", "sheet.rates.CAT=3.75e-6",
                 "species.H2O2.beta=1e-5"]


def test_the_3d_scene_with_the_methods_inputs_gives_table4():
    from lubrication.params import from_3d_scene

    p, where = from_3d_scene("fig2b", METHODS_IN_3D)
    m = PhysicalParameters(K_M=p.K_M, c_ini=p.c_ini)       # K_M and c_ini do not enter Table 4
    for f in ("L", "H", "h0", "F", "r", "beta", "D", "mu", "rho", "g"):
        assert getattr(p, f) == pytest.approx(getattr(m, f), rel=1e-12), f
    for ts in ("B", "Ra", "D", "Q"):
        for k, v in m.numbers(ts).items():
            assert p.numbers(ts)[k] == pytest.approx(v, rel=1e-12), (ts, k)
    assert p.numbers("Ra")["tau"] == pytest.approx(2.1e3, rel=0.05)      # Table 4's tau_Ra
    assert where["r"] == "2 sheet.rates.CAT / H" and where["K_M"] == "Table 2 (CAT)"


def test_the_3d_scene_as_it_is_and_its_contact_height():
    from lubrication.params import from_3d_scene

    p, _ = from_3d_scene("fig2b")
    assert p.r == pytest.approx(2 * 3.6e-6 / 1.5e-3)
    assert p.h0 == pytest.approx(1.2 * 3.0e-4)        # the scene's contact, sheet.wall_r0_dx = 3
    bending = p.F
    assert bending == pytest.approx(0.22e-18 / 1.5e-4)
    assert p.c_ini == 94.0
    assert p.beta == pytest.approx(1.056e-5)
    q, _ = from_3d_scene("fig2b", ["sheet.wall_r0_dx=3.0"])
    assert q.h0 == pytest.approx(1.2 * 3.0e-4)
    p, _ = from_3d_scene("fig2b", ["sheet.wall_r0_dx=1.3"])
    assert p.h0 == pytest.approx(1.2 * 1.3e-4)
    # B ~ h0^3 and Ra ~ h0^2 on a fixed time scale
    assert q.numbers("D")["B"] / p.numbers("D")["B"] == pytest.approx((3.0 / 1.3) ** 3)
    assert q.numbers("D")["Ra"] / p.numbers("D")["Ra"] == pytest.approx((3.0 / 1.3) ** 2)


def test_from_3d_refuses_an_enzyme_without_its_substrate():
    from lubrication.params import from_3d_scene

    with pytest.raises(ValueError, match="enzyme = 'AP'.*CAT"):
        from_3d_scene("fig2b", enzyme="AP")       # fig2b has H2O2 only: the AP rim has no PNPP
    p, _ = from_3d_scene("fig2c", enzyme="AP")
    km, diffusivity = p.K_M, p.D
    assert km == pytest.approx(1.25)
    assert diffusivity == pytest.approx(0.209e-9)
    assert p.r == pytest.approx(2 * 4.7e-8 / 1.5e-3)

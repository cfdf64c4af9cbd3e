"""Fluid: Numba vs numpy, Poiseuille against the parabola, mass and momentum balance."""
import numpy as np
import pytest

from fullsim import lbm
from fullsim.engine import Simulation
from fullsim.lattice import d3q19
from fullsim.units import Units

UNIT = Units(1.0, 1.0)


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, True)])
@pytest.mark.parametrize("collision", ["bgk", "trt"])
def test_numba_step_agrees_with_numpy_reference(periodic, collision):
    shape = (6, 5, 7)
    rng = np.random.default_rng(0)
    wp, wm = lbm.relaxation_rates(0.8, collision)
    f = 1e-3 * rng.standard_normal((19,) + shape)
    F = 1e-4 * rng.standard_normal((3,) + shape)
    fp = np.zeros(lbm.padded_shape(shape))
    lbm.interior(fp)[:] = f
    fd = np.zeros_like(fp)
    rho, u = np.zeros(shape), np.zeros((3,) + shape)
    step = lbm.make_fused_step(shape, "double", periodic)
    for _ in range(3):
        step(fp, fd, rho, u, F, wp, wm)
        f, rr, ur = lbm.reference_step(f, F, wp, wm, periodic)
        fp, fd = fd, fp
        np.testing.assert_allclose(lbm.interior(fp), f, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rho, rr, rtol=0, atol=1e-14)
        np.testing.assert_allclose(u, ur, rtol=0, atol=1e-16)


def test_single_precision_step_agrees_to_float32_roundoff():
    shape = (5, 6, 4)
    rng = np.random.default_rng(1)
    wp, wm = lbm.relaxation_rates(0.7, "trt")
    f = 1e-3 * rng.standard_normal((19,) + shape)
    F = 1e-5 * rng.standard_normal((3,) + shape)
    fp = np.zeros(lbm.padded_shape(shape), np.float32)
    lbm.interior(fp)[:] = f
    fd = np.zeros_like(fp)
    rho, u = np.zeros(shape, np.float32), np.zeros((3,) + shape, np.float32)
    lbm.make_fused_step(shape, "single")(fp, fd, rho, u, F.astype(np.float32), wp, wm)
    fr, rr, ur = lbm.reference_step(f, F, wp, wm)
    assert fd.dtype == np.float32
    # deviations f - w are stored, so the error is a few float32 eps relative to f - w (~1e-3), not to f (~0.1)
    eps = np.finfo(np.float32).eps
    assert np.abs(lbm.interior(fd) - fr).max() < 8 * eps * np.abs(fr).max()
    assert np.abs(u - ur).max() < 8 * eps * np.abs(ur).max()


def poiseuille(tau, collision, H=8, Fx=1e-6):
    nu = (tau - 0.5) / 3.0
    sim = Simulation((3, H, 3), UNIT, tau, collision=collision, periodic=(True, False, True),
                     external_force=(Fx, 0.0, 0.0), check_every=0)
    y = np.arange(H) + 0.5
    parabola = Fx / (2 * nu) * y * (H - y)
    rate = nu * np.pi**2 / H**2  # slowest decay of the start-up transient (starting from rest)
    sim.step(int(36.0 / rate) + 200)
    return sim.u[0, 1, :, 1], parabola, sim, nu


@pytest.mark.parametrize("tau", [0.55, 0.8, 1.0, 1.7, 3.0])
def test_poiseuille_trt_magic_is_exact(tau):
    ux, parabola, sim, _ = poiseuille(tau, "trt")
    assert np.abs(ux - parabola).max() < 1e-12 * parabola.max()
    assert np.abs(sim.u[1:]).max() < 1e-16


@pytest.mark.parametrize("tau", [0.6, 1.0, 1.5])
def test_poiseuille_bgk_error_is_the_known_slip(tau):
    """BGK with halfway bounce-back gives u = F/(2 nu) [y (H - y) + (16 Lambda - 3)/12], Lambda = (tau - 1/2)^2
    (Ginzburg & d'Humieres 2003): a slip that TRT removes with Lambda = 3/16."""
    ux, parabola, _, nu = poiseuille(tau, "bgk")
    Fx, lam = 1e-6, (tau - 0.5) ** 2
    slip = Fx / (2 * nu) * (16 * lam - 3) / 12
    rel = np.abs(ux - parabola).max() / parabola.max()
    print(f"BGK tau={tau}: max relative error vs parabola {rel:.3e}")
    assert rel > 1e-3
    assert np.abs(ux - parabola - slip).max() < 1e-12 * parabola.max()


def test_mass_and_momentum_balance_closed_box():
    """Closed box, random start and force: mass constant; momentum changes by the body force plus
    the bounce-back momentum exchange 2 c_i f*_opp(i) of every wall link (round-off)."""
    shape = (7, 6, 5)
    rng = np.random.default_rng(3)
    sim = Simulation(shape, UNIT, 0.7, collision="trt", check_every=0)
    sim.f[:] = 1e-3 * rng.standard_normal(sim.f.shape)
    force = 1e-5 * rng.standard_normal((3,) + shape)

    class Push:
        def apply(self, s):
            s.body_force += force

    sim.couplers.append(Push())
    vs = d3q19()
    c = vs.c.astype(float)
    links = lbm.build_links(shape)
    sim.step(1)
    m0 = sim.rho.sum()
    for _ in range(20):
        fpost = sim._f.reshape(19, -1).copy()  # post-collision state, before streaming
        mom_post = np.einsum("qd,qxyz->d", c, lbm.interior(sim._f))
        q, _, qs, ps = links
        wall = np.einsum("kd,k->d", 2.0 * c[q], fpost[qs, ps])  # all links are walls here
        sim.step(1)
        # streamed momentum m = rho u - F/2 (u is half-force corrected)
        m = (sim.rho * sim.u).sum(axis=(1, 2, 3)) - 0.5 * force.sum(axis=(1, 2, 3))
        np.testing.assert_allclose(m, mom_post + wall, rtol=0, atol=1e-15)
        assert abs(sim.rho.sum() - m0) < 1e-12
    # and the collision adds exactly the force
    mom_new = np.einsum("qd,qxyz->d", c, lbm.interior(sim._f))
    np.testing.assert_allclose(mom_new, m + force.sum(axis=(1, 2, 3)), rtol=0, atol=1e-15)

"""Chemistry: Numba vs numpy ADR, Gaussian diffusion with observed order, wall balances."""
import numpy as np
import pytest

from fullsim import adr
from fullsim.engine import Simulation, SpeciesSpec, WallReaction
from fullsim.units import Units


def _random_fields(seed, kinds):
    """Random concentration, velocity and source on a 5 x 6 x 7 box, and the wall arrays."""
    rng = np.random.default_rng(seed)
    C = rng.random((5, 6, 7))
    u = 0.02 * rng.standard_normal((3, 5, 6, 7))
    src = 1e-3 * rng.random((5, 6, 7))
    return C, u, src, np.array(kinds), np.arange(6.0), np.empty_like(C)

@pytest.mark.parametrize("upwind", [False, True])
@pytest.mark.parametrize("kinds", [[0, 0, 0, 0, 0, 0], [1, 0, 0, 1, 1, 1], [2, 2, 1, 0, 2, 2]])
def test_numba_adr_agrees_with_numpy(upwind, kinds):
    C, u, src, kinds, cw, Cn = _random_fields(2, kinds)
    adr.adr_update(C, Cn, u, src, 0.1, upwind, kinds, cw)
    np.testing.assert_allclose(Cn, adr.reference_adr_update(C, u, src, 0.1, upwind, kinds, cw), rtol=0, atol=1e-15)


def gaussian_images(n, sigma2, L=1.0):
    """Point values at cell centres of a Gaussian in a zero-flux box (method of images, one image per wall)."""
    x = (np.arange(n) + 0.5) / n * L
    c = L / 2
    g1 = sum(np.exp(-(x - xc) ** 2 / (2 * sigma2)) for xc in (c, -c, 2 * L - c))
    return np.einsum("i,j,k->ijk", g1, g1, g1)


def gaussian_error(n, sigma0=0.1, D_lu=0.1, growth=1.0):
    C = gaussian_images(n, sigma0**2)
    u = np.zeros((3, n, n, n))
    src = np.zeros_like(C)
    kinds, cw = np.zeros(6, np.int64), np.zeros(6)
    steps = int(round(growth * (sigma0 * n) ** 2 / (2 * D_lu)))  # lattice time for sigma^2 to grow by growth sigma0^2
    Cn = np.empty_like(C)
    mass0 = C.sum()
    for _ in range(steps):
        adr.adr_update(C, Cn, u, src, D_lu, False, kinds, cw)
        C, Cn = Cn, C
    sigma2 = sigma0**2 + 2 * D_lu * steps / n**2
    exact = (sigma0**2 / sigma2) ** 1.5 * gaussian_images(n, sigma2)
    assert abs(C.sum() - mass0) < 1e-12 * mass0  # zero-flux walls: mass to round-off
    return np.abs(C - exact).max() / exact.max()


def test_gaussian_diffusion_second_order():
    e1, e2 = gaussian_error(20), gaussian_error(40)
    order = np.log2(e1 / e2)
    print(f"Gaussian diffusion: errors {e1:.3e} (n=20), {e2:.3e} (n=40), observed order {order:.2f}")
    assert e2 < 2e-3
    assert 1.8 < order < 2.2


@pytest.mark.slow
def test_gaussian_diffusion_second_order_fine():
    e2, e3 = gaussian_error(40), gaussian_error(80)
    order = np.log2(e2 / e3)
    print(f"Gaussian diffusion: errors {e2:.3e} (n=40), {e3:.3e} (n=80), observed order {order:.2f}")
    assert 1.9 < order < 2.1


def test_fixed_walls_give_linear_profile_and_unit_nusselt():
    from fullsim.cavity import nusselt
    n = 8
    sp = SpeciesSpec("T", 0.15, 0.0, 0.5, 0.5, walls={"x_lo": 1.0, "x_hi": 0.0})
    sim = Simulation((n, 4, 3), Units(1.0, 1.0), 0.8, species=[sp], check_every=0)
    sim.step(int(30 * n * n / 0.15))
    x = (np.arange(n) + 0.5) / n
    np.testing.assert_allclose(sim.conc[0], np.broadcast_to((1 - x)[:, None, None], sim.shape), rtol=0, atol=1e-12)
    nu = nusselt(sim, {"T_hot": 1.0, "T_cold": 0.0})
    assert abs(nu["nusselt_hot"] - 1) < 1e-10 and abs(nu["nusselt_cold"] - 1) < 1e-10


@pytest.mark.parametrize("kinetics", ["michaelis-menten", "first-order"])
def test_wall_reaction_balance(kinetics):
    """AP on two walls: PNPP lost each step = integrated wall flux r C/(K_M + C); PNP and NaH2PO4 gain it.
    Buoyancy on, so the flow advects the species while they react."""
    un = Units(1e-4, 1.67e-3)
    specs = [SpeciesSpec("PNPP", 0.05, 1.462e-4, 5.0, 5.0), SpeciesSpec("PNP", 0.04, 2.957e-5, 0.0, 0.0),
             SpeciesSpec("NaH2PO4", 0.03, 7.092e-5, 0.0, 0.0)]
    r_lu, K = 2e-3, 1.25
    first = kinetics == "first-order"
    wr = [WallReaction(f, "AP", "PNPP", {"PNP": 1.0, "NaH2PO4": 1.0}, r_lu, K, first) for f in ("x_lo", "z_lo")]
    sim = Simulation((8, 6, 7), un, 0.8, species=specs, wall_reactions=wr, gravity_lu=0.27, check_every=0)
    sim.step(5)
    expected_loss = 0.0
    tot0 = sim.conc.sum(axis=(1, 2, 3))
    for _ in range(50):
        C = sim.conc[0]
        wall = np.concatenate([C[0].ravel(), C[:, :, 0].ravel()])
        expected_loss += (r_lu * wall if first else r_lu * wall / (K + wall)).sum()
        sim.step(1)
    tot = sim.conc.sum(axis=(1, 2, 3))
    assert np.abs(sim.u).max() > 0
    assert expected_loss > 0.1
    np.testing.assert_allclose(tot0[0] - tot[0], expected_loss, rtol=1e-12)
    np.testing.assert_allclose(tot[1] - tot0[1], expected_loss, rtol=1e-12)
    np.testing.assert_allclose(tot[2] - tot0[2], expected_loss, rtol=1e-12)


def test_upwind_is_bounded_where_central_overshoots():
    """Step profile advected at cell Peclet number 300: upwind keeps 0 <= C <= 1, central FTCS does not."""
    n = 40
    C0 = np.zeros((n, 2, 2))
    C0[5:15] = 1.0
    u = np.zeros((3, n, 2, 2))
    u[0] = 0.3
    kinds, cw = np.full(6, adr.PERIODIC, np.int64), np.zeros(6)
    out = {}
    for upwind in (True, False):
        C, Cn = C0.copy(), np.empty_like(C0)
        for _ in range(20):
            adr.adr_update(C, Cn, u, np.zeros_like(C), 0.001, upwind, kinds, cw)
            C, Cn = Cn, C
        out[upwind] = C
        assert abs(C.sum() - C0.sum()) < 1e-12  # conservative either way
    assert out[True].min() >= 0.0 and out[True].max() <= 1.0
    assert out[False].max() > 1.05 or out[False].min() < -0.05


def test_buoyancy_sign_heavy_solute_sinks_light_rises():
    un = Units(1e-4, 1.67e-3)
    for beta, sign in ((1e-4, -1.0), (-1e-4, 1.0)):
        sp = SpeciesSpec("X", 0.01, beta, 0.0, 0.0)
        sim = Simulation((9, 9, 9), un, 0.8, species=[sp], gravity_lu=0.27, check_every=0)
        sim.conc[0, 3:6, 3:6, 3:6] = 10.0
        sim.step(20)
        assert sign * sim.u[2, 4, 4, 4] > 0
        # uniform concentration at its reference value: no force, fluid stays at rest
    sp = SpeciesSpec("X", 0.01, 1e-4, 5.0, 5.0)
    sim = Simulation((6, 6, 6), un, 0.8, species=[sp], gravity_lu=0.27, check_every=0)
    sim.step(10)
    assert np.abs(sim.u).max() == 0.0


@pytest.mark.parametrize("kinds", [[0, 0, 0, 0, 0, 0], [1, 0, 0, 1, 1, 1], [2, 2, 1, 0, 2, 2]])
def test_numba_minmod_agrees_with_numpy(kinds):
    C, u, src, kinds, cw, Cn = _random_fields(4, kinds)
    adr.adr_update_minmod(C, Cn, u, src, 0.1, kinds, cw)
    np.testing.assert_allclose(Cn, adr.reference_adr_update_minmod(C, u, src, 0.1, kinds, cw), rtol=0, atol=1e-15)


def test_minmod_is_bounded_and_sharper_than_upwind():
    """Smooth bump and step advected once around a periodic box at cell Peclet 300: minmod stays in [0, 1]
    and is closer to the exact (shifted) profile than upwind."""
    n = 64
    x = np.arange(n)
    prof = np.exp(-((x - 16) / 4.0) ** 2) + ((x >= 36) & (x < 48))
    C0 = np.broadcast_to(prof[:, None, None], (n, 2, 2)).copy()
    u = np.zeros((3, n, 2, 2))
    u[0] = 0.25
    kinds, cw = np.full(6, adr.PERIODIC, np.int64), np.zeros(6)
    res = {}
    for scheme in ("upwind", "minmod"):
        C, Cn = C0.copy(), np.empty_like(C0)
        for _ in range(4 * n):  # one full turn: the exact solution is the initial profile
            if scheme == "minmod":
                adr.adr_update_minmod(C, Cn, u, np.zeros_like(C), 0.0, kinds, cw)
            else:
                adr.adr_update(C, Cn, u, np.zeros_like(C), 0.0, True, kinds, cw)
            C, Cn = Cn, C
        assert C.min() >= -1e-14 and C.max() <= 1 + 1e-14 and abs(C.sum() - C0.sum()) < 1e-10
        res[scheme] = np.abs(C - C0).sum() / np.abs(C0).sum()
    print(f"L1 error after one turn: upwind {res['upwind']:.3f}, minmod {res['minmod']:.3f}")
    assert res["minmod"] < 0.5 * res["upwind"]


def test_engine_runs_minmod_species_conservatively():
    sp = [SpeciesSpec("X", 0.02, 1e-4, 1.0, 1.0, "minmod")]
    sim = Simulation((8, 7, 6), Units(1e-4, 1.67e-3), 0.8, species=sp, gravity_lu=0.27, check_every=0)
    sim.conc[0, 2:4, 2:4, 2:4] = 3.0
    m0 = sim.conc.sum()
    sim.step(30)
    assert np.abs(sim.u).max() > 0
    assert abs(sim.conc.sum() - m0) < 1e-12 * m0
    # (no bound check here: the flux form changes a uniform C by C div u, and the lattice velocity is only
    # weakly divergence-free; boundedness is tested above with a solenoidal field)

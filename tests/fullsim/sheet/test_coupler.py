import numpy as np
import pytest

from fullsim.engine import Simulation, SpeciesSpec
from fullsim.sheet.coupler import SheetCoupler
from fullsim.sheet.spec import Patch, SheetSpec, parse_sheet, to_lattice
from fullsim.units import Units

UNITS = Units(dx=1e-4, dt=1.67e-3)


def _sim(shape=(16, 16, 14), periodic=(False, False, False), species=()):
    sim = Simulation(shape, UNITS, tau=1.0, collision="trt", periodic=periodic, gravity_lu=0.2736,
                     species=species, check_every=0)
    sim.set_equilibrium()
    return sim


def test_node_moves_with_uniform_flow():
    sim = _sim(periodic=(True, True, True))
    u0 = np.array([0.01, -0.004, 0.002])
    sim.set_equilibrium(u=u0.reshape(3, 1, 1, 1) * np.ones((3,) + sim.shape))
    spec = SheetSpec(nodes=(3, 3), excess_density=0.0, initial_height_r0=4.0)
    cp = SheetCoupler(spec, sim)
    sim.couplers.append(cp)
    x0 = cp.positions.copy()
    n = 25
    sim.step(n)
    # unstressed sheet: no force, the flow stays uniform and every node moves with it
    assert np.max(np.abs(sim.body_force)) < 1e-17   # round-off of the bond lengths
    assert np.allclose(sim.u, u0.reshape(3, 1, 1, 1), atol=1e-15)
    assert np.allclose(cp.positions - x0, (n - 1) * u0, atol=1e-13)


def test_spread_force_equals_node_force_total():
    sim = _sim()
    spec = SheetSpec(nodes=(5, 4), excess_density=50.0, initial_height_r0=4.0)
    cp = SheetCoupler(spec, sim)
    cp.positions += 0.2 * np.random.default_rng(0).normal(size=cp.positions.shape)  # stressed sheet
    sim.couplers.append(cp)
    sim.step(1)
    f, *_ = cp._forces(cp.positions)
    total = sim.body_force.sum(axis=(1, 2, 3))
    assert np.allclose(total, f.sum(axis=0), rtol=0, atol=1e-15)
    assert abs(total[2] + 20 * cp.lat.weight) < 1e-12 * 20 * cp.lat.weight   # only gravity is external


def _chem_sim():
    sp = [SpeciesSpec("PNPP", 0.209e-9 * UNITS.dt / UNITS.dx ** 2, 0.1462e-3, 10.0, 10.0),
          SpeciesSpec("PNP", 0.92e-9 * UNITS.dt / UNITS.dx ** 2, 0.02957e-3, 0.0, 0.0),
          SpeciesSpec("NaH2PO4", 0.88e-9 * UNITS.dt / UNITS.dx ** 2, 0.07092e-3, 0.0, 0.0)]
    sim = _sim(shape=(14, 12, 8), species=sp)
    spec = SheetSpec(nodes=(6, 5), rates={"AP": 5e-5, "CAT": 1e-6}, excess_density=20.0,
                     patches=(Patch("AP", (0, 5), (0, 4)), Patch("CAT", (2, 3), (1, 3))))
    sim.couplers.append(SheetCoupler(spec, sim))
    return sim


def test_species_balance_in_the_coupled_run():
    sim = _chem_sim()
    cp = sim.couplers[0]
    assert [r.enzyme for r in cp.reactions] == ["AP"]   # no H2O2: catalase idle
    m0 = sim.conc.sum(axis=(1, 2, 3))
    consumed = 0.0
    for _ in range(30):
        sim.step(1)
        consumed += cp.last_rates["AP"] * cp.lat.to_conc
    m = sim.conc.sum(axis=(1, 2, 3))
    assert consumed > 0
    # closed box, zero-flux walls: substrate lost = products made = node total, to round-off
    assert abs((m0[0] - m[0]) - consumed) < 1e-12 * m0[0]
    assert abs(m[1] - consumed) < 1e-12 * m0[0] and abs(m[2] - consumed) < 1e-12 * m0[0]


def test_checkpoint_resume_is_bit_identical():
    a = _chem_sim()
    a.step(40)
    b = _chem_sim()
    b.step(17)
    saved = {k: np.array(v, copy=True) for k, v in b.state().items()}
    c = _chem_sim()
    c.load_state(saved)
    c.step(23)
    assert np.array_equal(a.couplers[0].positions, c.couplers[0].positions)
    assert np.array_equal(a.f, c.f) and np.array_equal(a.conc, c.conc)
    assert not np.array_equal(a.couplers[0].positions, b.couplers[0].positions)


@pytest.mark.slow
def test_sheet_settles_under_gravity_in_fluid():
    # tau = 0.6 (6x less viscous than the paper's water) only to settle within minutes
    sim = Simulation((14, 14, 10), UNITS, tau=0.6, collision="trt", gravity_lu=0.2736, check_every=0)
    sim.set_equilibrium()
    spec = SheetSpec(nodes=(5, 5), excess_density=0.5, epsilon=4e-15)   # heavier, stiffer wall: settles within the test
    cp = SheetCoupler(spec, sim)
    sim.couplers.append(cp)
    z0 = cp.positions[:, 2].copy()
    lat = cp.lat
    # rest height from the Morse force balance 2 eps om (1 - e) e = -weight, e = exp(-om (d - r0))
    e = 0.5 * (1.0 + np.sqrt(1.0 + 2.0 * lat.weight / (lat.epsilon * lat.omega)))
    d_rest = lat.r0 - np.log(e) / lat.omega
    assert abs(d_rest - lat.r0) < 0.05 * lat.r0
    zc = []
    zc = [z0.mean()]
    for _ in range(40):
        sim.step(500)
        zc.append(cp.positions[:, 2].mean())
    z = cp.positions[:, 2]
    assert np.all(z < z0)
    rate = -np.diff(zc)
    assert np.all(rate > 0) and rate[-1] < 0.01 * rate[0], rate   # settling, now nearly at rest
    assert np.all(np.abs(z - d_rest) < 0.01 * lat.r0), (z, d_rest)
    # flat: the centre still drains a little slower than the rim (0.3 % of r0 after 20000 steps)
    assert np.ptp(z) < 5e-3 * lat.r0


def test_bad_sheet_inputs_refused():
    sim = _sim()
    with pytest.raises(ValueError, match="outside the sheet"):
        parse_sheet({"nodes": [4, 4], "rates": {"CAT": 1e-6},
                     "patch": [{"enzyme": "CAT", "i": [0, 4], "j": [0, 3]}]})
    with pytest.raises(KeyError, match="unknown enzyme"):
        parse_sheet({"nodes": [4, 4], "rates": {"CAT": 1e-6},
                     "patch": [{"enzyme": "GOX", "i": [0, 3], "j": [0, 3]}]})
    with pytest.raises(ValueError, match="no rate"):
        parse_sheet({"nodes": [4, 4], "patch": [{"enzyme": "CAT", "i": [0, 3], "j": [0, 3]}]})
    with pytest.raises(ValueError, match="unknown key"):
        parse_sheet({"kappa": 1.0})
    with pytest.raises(ValueError, match="kappa_b"):
        parse_sheet({"kappa_b": -1.0})
    with pytest.raises(ValueError, match="outside the box"):
        to_lattice(SheetSpec(nodes=(16, 16)), UNITS, sim.shape)     # 22.5 dx sheet in a 16 dx box
    with pytest.raises(ValueError, match="outside the box"):
        to_lattice(SheetSpec(nodes=(4, 4), initial_height_r0=20.0), UNITS, sim.shape)


def test_reaction_offset_moves_the_source_up_by_the_offset():
    """reaction_offset_dx = d: a flat sheet's products are released d dx above the node line."""
    def source_height(offset):
        sp = [SpeciesSpec("PNPP", 0.209e-9 * UNITS.dt / UNITS.dx ** 2, 0.1462e-3, 10.0, 10.0),
              SpeciesSpec("PNP", 0.92e-9 * UNITS.dt / UNITS.dx ** 2, 0.02957e-3, 0.0, 0.0),
              SpeciesSpec("NaH2PO4", 0.88e-9 * UNITS.dt / UNITS.dx ** 2, 0.07092e-3, 0.0, 0.0)]
        sim = _sim(shape=(14, 12, 12), species=sp)
        spec = SheetSpec(nodes=(4, 3), rates={"AP": 5e-5}, initial_height_r0=3.0, reaction_offset_dx=offset,
                         patches=(Patch("AP", (0, 3), (0, 2)),))
        cp = SheetCoupler(spec, sim)
        sim.source[:] = 0.0
        cp.apply(sim)
        made = sim.source[1]                       # PNP made this step, per cell
        z = np.arange(sim.shape[2]) + 0.5
        return (made.sum(axis=(0, 1)) * z).sum() / made.sum(), cp.positions[0, 2], made.sum(), cp.last_rates["AP"]

    z0, node_z, m0, r0 = source_height(0.0)
    z1, _, m1, r1 = source_height(1.3)
    assert z0 == pytest.approx(node_z, abs=1e-12)          # zero first moment of the kernel
    assert z1 == pytest.approx(node_z + 1.3, abs=1e-12)
    assert m1 == pytest.approx(m0, rel=1e-12) and r1 == pytest.approx(r0, rel=1e-12)   # uniform C: same rate
    with pytest.raises(ValueError, match="reaction_offset_dx"):
        parse_sheet({"reaction_offset_dx": 3.0})


def _slip_pair(node_radius):
    sim = _sim()
    spec = SheetSpec(nodes=(4, 3), excess_density=50.0, initial_height_r0=4.0, node_radius=node_radius)
    cp = SheetCoupler(spec, sim)
    cp.positions += 0.1 * np.random.default_rng(1).normal(size=cp.positions.shape)  # stressed sheet
    sim.couplers.append(cp)
    return sim, cp


def test_node_slip_adds_mobility_times_force():
    # dr/dt = u + mu F: after two steps (the first places the sheet, the second moves it) the
    # run with a node radius differs from the pure-IB run by exactly mu F(X^0); the fluid has
    # seen the same force in both, so the interpolated u is the same.
    a = 1.3e-4
    sim0, cp0 = _slip_pair(0.0)
    sim1, cp1 = _slip_pair(a)
    f0, *_ = cp0._forces(cp0.positions)
    sim0.step(2)
    sim1.step(2)
    eta = (sim1.tau - 0.5) / 3.0                          # lattice dynamic viscosity (rho0 = 1)
    mu = 1.0 / (6.0 * np.pi * eta * a / UNITS.dx)
    assert cp0.mobility == 0.0 and cp1.mobility == pytest.approx(mu, rel=1e-14)
    assert np.abs(f0).max() > 1e-6                       # the check below is not vacuous
    assert np.allclose(cp1.positions - cp0.positions, mu * f0, rtol=0, atol=1e-13)


def test_node_slip_settles_a_heavy_sheet_through_quiescent_fluid():
    # a heavy sheet far from the walls, on its first steps, sinks faster with slip than without,
    # by mu x weight per step (the fluid's own response is the same in both runs)
    a = 1.3e-4
    runs = []
    for r in (0.0, a):
        sim = _sim()
        cp = SheetCoupler(SheetSpec(nodes=(3, 3), excess_density=50.0, initial_height_r0=5.0, node_radius=r), sim)
        sim.couplers.append(cp)
        z0 = cp.positions[:, 2].copy()
        sim.step(6)
        runs.append((cp, (cp.positions[:, 2] - z0).mean()))
    (c0, dz0), (c1, dz1) = runs
    assert dz1 < dz0 < 0.0
    # 5 slip increments (steps 2..6); the weight is the only net force of a flat unstressed sheet
    assert dz1 - dz0 == pytest.approx(-5 * c1.mobility * c1.lat.weight, rel=0.02)


def test_node_radius_refused_when_negative_or_too_small():
    sim = _sim()
    with pytest.raises(ValueError, match="node_radius"):
        parse_sheet({"node_radius": -1e-4})
    with pytest.raises(ValueError, match=r"node_radius = .* explicit slip step needs < 1"):
        SheetCoupler(SheetSpec(nodes=(3, 3), node_radius=1e-12), sim)

import numpy as np

from fullsim import adr
from fullsim.engine import Simulation, SpeciesSpec
from fullsim.sheet.incompressible import IncompressibleAdvection, _add_correction, divergence_reference
from fullsim.units import Units


def test_numba_divergence_matches_reference():
    rng = np.random.default_rng(0)
    for per in [(False, False, False), (True, False, True)]:
        u = rng.normal(size=(3, 6, 5, 4))
        c = np.ones((1, 6, 5, 4))
        src = np.zeros_like(c)
        _add_correction(c, u, src, *per)
        assert np.allclose(src[0], divergence_reference(u, per), atol=1e-14)


def _sim(correct):
    sp = [SpeciesSpec("A", 0.01, 0.0, 55.6, 55.6, "central"), SpeciesSpec("B", 0.01, 0.0, 3.0, 3.0, "upwind")]
    sim = Simulation((8, 7, 6), Units(1e-4, 1.67e-3), tau=1.0, species=sp, check_every=0)
    rng = np.random.default_rng(1)
    sim.set_equilibrium()
    sim.u[:] = 0.01 * rng.normal(size=sim.u.shape)   # compressible (div u != 0) velocity
    if correct:
        sim.couplers.append(IncompressibleAdvection())
    return sim


def _one_adr(sim):
    sim.source.fill(0.0)
    for cp in sim.couplers:
        cp.apply(sim)
    out = np.empty_like(sim.conc)
    for k, s in enumerate(sim.species_specs):
        adr.adr_update(sim.conc[k], out[k], sim.u, sim.source[k], s.D_lu, s.advection == "upwind",
                       sim._face_kinds[k], sim._face_values[k])
    return out


def test_uniform_concentration_stays_uniform_only_with_the_correction():
    plain = _one_adr(_sim(False))
    fixed = _one_adr(_sim(True))
    assert np.ptp(plain[0]) > 1e-2                     # the artefact: C follows div(u)
    assert np.ptp(fixed[0]) < 1e-12 and np.ptp(fixed[1]) < 1e-13

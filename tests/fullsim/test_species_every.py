"""The species updated every k fluid steps by k dt (domain.species_every): the FTCS dispersion relation
of the update, the observed order of its error against k = 1, and the limits that refuse a k."""
import numpy as np
import pytest

from fullsim.engine import Simulation, SpeciesSpec
from fullsim.scene import build_simulation, load_scene, setup_run
from fullsim.units import SetupError, Units

SMALL = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", "sheet.sample_every=0.1", "scene.threads=1"]
CAT = ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]']


@pytest.mark.parametrize("jitted", [False, True])
@pytest.mark.parametrize("every", [1, 3, 4])
def test_a_diffusing_mode_decays_by_the_ftcs_factor_of_k_dt(every, jitted):
    """Fluid at rest, one species, periodic box: C = 1 + a cos(2 pi x / N).  One FTCS update by k dt
    multiplies a by g = 1 - 4 k D sin^2(pi / N); n k steps give g^n (k = 1: the factor of 1 step)."""
    n_x, D = 16, 0.01
    sim = Simulation((n_x, 4, 4), Units(dx=1e-4, dt=1e-2), tau=1.0, collision="trt", periodic=(True, True, True),
                     species=[SpeciesSpec("A", D, 0.0, 1.0, 1.0)], species_every=every)
    sim.set_equilibrium()
    x = np.arange(n_x)
    mode = np.cos(2 * np.pi * x / n_x)[:, None, None]
    sim.conc[0] = 1.0 + 0.1 * mode
    sim.jitted = jitted
    updates = 10
    sim.step(updates * every)
    a = float((sim.conc[0] - 1.0).mean(axis=(1, 2)) @ np.cos(2 * np.pi * x / n_x) * 2 / n_x)
    g = 1.0 - 4.0 * every * D * np.sin(np.pi / n_x) ** 2
    assert a == pytest.approx(0.1 * g ** updates, rel=1e-12)
    assert np.abs(sim.u).max() == 0.0


def test_the_error_against_every_step_grows_as_k_minus_1():
    """fig2b's chemistry and sheet on a small box, 480 steps: the relative L2 difference from k = 1 of
    the concentration change, the sheet's displacement and the flow, at k = 2, 4, 8.  The update uses
    the velocity of its first step for all k and the buoyancy is held over the k - 1 steps after it,
    so the error of the concentrations and the sheet is first order in (k - 1) dt: e_k / (k - 1) is
    the same at every k.  The flow's error grows faster (e_8 / e_2 = 30 where 7 is linear: the force
    changes in jumps every k steps); it is held to shrinking with k and to its size at k = 2."""
    runs = {}
    for k in (1, 2, 4, 8):
        sim, _ = setup_run(load_scene("fig2b", SMALL + CAT + [f"domain.species_every={k}"]))
        c0, x0 = sim.conc.copy(), sim.couplers[0].positions.copy()
        sim.step(480)
        runs[k] = (sim.conc - c0, sim.couplers[0].positions - x0, sim.u.copy())
    ref = runs[1]
    for m in range(3):
        e = {k: np.linalg.norm(runs[k][m] - ref[m]) / np.linalg.norm(ref[m]) for k in (2, 4, 8)}
        assert 0 < e[2] < e[4] < e[8] and e[2] < 5e-3, (m, e)
        if m < 2:
            slope = [e[k] / (k - 1) for k in (2, 4, 8)]
            assert max(slope) / min(slope) < 1.3, (m, e)


def test_species_every_beyond_the_ftcs_limit_is_refused_before_the_run():
    with pytest.raises(SetupError, match="species_every"):
        build_simulation(load_scene("fig2b", ["domain.species_every=100"]))
    for bad in ("0", "2.5", '"5"'):
        with pytest.raises(SetupError, match=r"\[domain\] species_every"):
            load_scene("fig2b", [f"domain.species_every={bad}"])


def test_a_state_without_the_held_force_is_refused_mid_cycle():
    a, _ = setup_run(load_scene("fig2b", SMALL + CAT + ["domain.species_every=1"]))
    a.step(5)
    saved = a.state()
    b, _ = setup_run(load_scene("fig2b", SMALL + CAT + ["domain.species_every=4"]))
    with pytest.raises(ValueError, match="species_every"):
        b.load_state(saved)

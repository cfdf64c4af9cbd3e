"""The jitted multi-step driver (fullsim.stepper) against the Python step it replaces, and its new
kernels against their numpy references."""
import numba
import numpy as np
import pytest

from fullsim import adr, stepper
from fullsim.scene import build_simulation, load_scene, setup_run
from fullsim.sheet import kernel, network

SMALL = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", "sheet.sample_every=0.1", "scene.threads=1"]
CAT = ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]']


def _pair(scene, sets=(), edit=None):
    """The same run twice: on the Python step and on the jitted driver."""
    sims = []
    for jitted in (False, True):
        sim, _ = setup_run(load_scene(scene, list(sets)))
        if edit is not None:
            edit(sim)
        sim.jitted = jitted
        sims.append(sim)
    return sims


def _assert_same(a, b):
    assert a.time_step == b.time_step
    sa, sb = a.state(), b.state()
    for k in sa:
        assert np.array_equal(sa[k], sb[k]), k
    assert np.array_equal(a.body_force, b.body_force)
    for ca, cb in zip(a.couplers, b.couplers):
        if hasattr(ca, "last_energies"):
            assert ca.last_energies == cb.last_energies and ca.last_rates == cb.last_rates


CASES = {
    # sheet + incompressible correction + plane-mean buoyancy + urease walls (as fig2b)
    "fig2b": ("fig2b", SMALL + ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]']),
    # three upwind species, AP sheet
    "fig2c": ("fig2c", SMALL + ['sheet.patch=[{enzyme = "AP", i = [0, 5], j = [0, 5]}]']),
    # node slip (mobility) and a reaction offset along the normal
    "slip_offset": ("fig1c", SMALL + ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
                                      "sheet.node_radius=1.3e-4", "sheet.reaction_offset_dx=0.8"]),
    # fixed buoyancy reference
    "fixed": ("fig1c", SMALL + ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
                                'fluid.buoyancy_reference="fixed"']),
    # single precision fluid
    "single": ("fig1c", SMALL + ['sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
                                 'fluid.precision="single"']),
    # the solid sheet's buoyancy, the floor contact apart from the nodes' r0
    "displaced": ("fig2b", SMALL + CAT + ['sheet.buoyancy="displaced"', "sheet.wall_r0_dx=3.0"]),
    # a prescribed lift (a fixed force field), no chemistry
    "lift": ("lift", SMALL + ["sheet.wall_r0_dx=3.0"]),
    # the chemistry every 4 (3) steps: the held force, the reactions by k dt, the scaled velocity
    "every4": ("fig2b", SMALL + CAT + ["domain.species_every=4"]),
    # a sheet across a periodic y axis: the kernel wraps at the seam, no y walls
    "periodic_y": ("fig2b", SMALL + ["domain.shape=[16, 6, 10]", "domain.periodic=[false, true, false]",
                                     "sheet.nodes=[6, 4]", 'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [0, 3]}]',
                                     "sheet.wall_r0_dx=3.0", "sheet.centre_xy=[8.0e-4, 1.0e-4]"]),
    "every3_slip_single": ("fig1c", SMALL + CAT + ["domain.species_every=3", "sheet.node_radius=1.3e-4",
                                                   'fluid.precision="single"']),
}


@pytest.mark.parametrize("case", list(CASES))
def test_jitted_steps_are_bit_identical_to_the_python_step(case):
    scene, sets = CASES[case]
    a, b = _pair(scene, sets)
    for n in (1, 7, 30):   # the driver keeps its state (kernel weights, plane sums) between calls
        a.step(n)
        b.step(n)
    _assert_same(a, b)
    assert np.abs(a.u).max() > 0


def _no_sheet(sim):
    """Species, minmod advection, a periodic axis, an external force, no couplers but the correction."""
    sim.couplers = sim.couplers[1:]


def test_bit_identical_without_sheet_with_minmod_and_periodic_axis():
    sets = ["domain.shape=[12, 9, 8]", "domain.periodic=[false, true, false]", "scene.threads=1",
            'species.urea.advection="minmod"', "fluid.force=[0.0, 2e-3, 0.0]", "fluid.u_char=1e-6"]

    def make(jitted):
        cfg = load_scene("urease_walls", sets)
        sim = build_simulation(cfg)
        sim.set_equilibrium()
        rng = np.random.default_rng(5)
        sim.conc *= 1.0 + 0.1 * rng.random(sim.conc.shape)
        from fullsim.sheet.incompressible import IncompressibleAdvection
        sim.couplers.append(IncompressibleAdvection())
        sim.jitted = jitted
        return sim

    a, b = make(False), make(True)
    assert b._jit_couplers() is not None
    a.step(25)
    b.step(25)
    _assert_same(a, b)


def test_unknown_coupler_runs_the_python_step():
    class Probe:
        def apply(self, sim):
            pass

    sim, _ = setup_run(load_scene("fig1c", SMALL + CAT))
    assert sim._jit_couplers() is not None
    sim.couplers.append(Probe())
    assert sim._jit_couplers() is None


@pytest.mark.parametrize("case", ["fig2b", "every4"])
def test_resume_on_the_jitted_path_is_bit_identical(case):
    scene, sets = CASES[case]   # every4: saved at step 21, mid-cycle: the held force
    a, _ = setup_run(load_scene(scene, sets))
    a.step(21)
    saved = {k: np.array(v, copy=True) for k, v in a.state().items()}
    a.step(15)
    b, _ = setup_run(load_scene(scene, sets))
    b.load_state(saved)
    b.step(15)
    _assert_same(a, b)


def test_species_pass_matches_numpy_reference():
    rng = np.random.default_rng(7)
    ns, shape = 3, (7, 6, 5)
    C = rng.random((ns,) + shape)
    u = 0.02 * rng.standard_normal((3,) + shape)
    src = 1e-3 * rng.random((ns,) + shape)
    D = np.array([0.05, 0.1, 0.02])
    scheme = np.array([0, 1, 2])
    kinds = np.array([[1, 0, 0, 1, 1, 1], [2, 2, 0, 0, 1, 0], [0, 0, 2, 2, 0, 0]])
    cw = rng.random((ns, 6))
    beta, C_ref, g = np.array([1e-3, -2e-3, 5e-4]), rng.random(ns), 0.3
    ext = np.array([1e-5, 0.0, -2e-5])
    for periodic in [(False, False, False), (True, False, False), (False, True, False)]:
        k = kinds.copy()
        for a in range(3):
            k[:, 2 * a: 2 * a + 2] = np.where(periodic[a], adr.PERIODIC, np.where(kinds[:, 2 * a: 2 * a + 2] == 2, 0,
                                                                                   kinds[:, 2 * a: 2 * a + 2]))
        for buoyancy in (adr.BUOYANCY_NONE, adr.BUOYANCY_FIXED, adr.BUOYANCY_PLANE_MEAN):
            for incompressible in (False, True):
                P, mean = np.zeros((shape[0], shape[2])), np.empty(5)
                adr.plane_row_sums(C, beta, P)
                adr.plane_means(P, shape[1], mean)
                Cn, F, s = np.empty_like(C), np.full((3,) + shape, np.nan), src.copy()
                adr.species_pass(C, Cn, u, s, D, scheme, k, cw, incompressible, *periodic, buoyancy, beta, C_ref, g,
                                 mean, F, ext, True, P)
                Cr, Fr = adr.reference_species_pass(C, u, src, D, scheme, k, cw, incompressible, periodic, buoyancy,
                                                    beta, C_ref, g, ext)
                np.testing.assert_allclose(Cn, Cr, rtol=0, atol=1e-15)
                np.testing.assert_allclose(F, Fr, rtol=0, atol=1e-15)
                assert not s.any()    # the source is consumed
                if buoyancy == adr.BUOYANCY_PLANE_MEAN:  # the plane sums of the new field, for the next step
                    P2 = np.empty_like(P)
                    adr.plane_row_sums(Cn, beta, P2)
                    assert np.array_equal(P, P2)


def test_steric_sweep_is_the_all_pairs_loop():
    rng = np.random.default_rng(0)
    box = np.array([10.0, 9.0, 8.0])
    for trial in range(30):
        n = int(rng.integers(2, 60))
        pos = rng.uniform(0.2, 1, size=(n, 3)) * box
        if trial % 2:   # a clump: many pairs inside r0
            pos[: n // 2] = pos[0] + 0.5 * rng.normal(size=(n // 2, 3))
        f1, f2 = np.zeros((n, 3)), np.zeros((n, 3))
        r0w = 1.3 if trial % 3 else 2.7   # the walls' r0 apart from the nodes'
        per = np.array([False, trial % 4 == 1, False])   # a periodic axis has no walls
        e1 = network._steric(pos, box, per, 0.3, 2.0, 1.3, r0w, f1)
        e2 = network._steric_sorted(pos, box, per, 0.3, 2.0, 1.3, r0w, f2)
        assert e1 == e2 and np.array_equal(f1, f2)


def test_face_points_numba_matches_numpy():
    rng = np.random.default_rng(2)
    net = network.square_network(5, 4, 1.5)
    pos = network.flat_positions(net, (2.0, 2.0, 2.0)) + 0.3 * rng.normal(size=(20, 3))
    pos[7] = pos[8]   # a degenerate normal somewhere
    box = np.array([12.0, 11.0, 6.0])
    ref = network.face_points(pos, 5, 4, 0.9, box)
    out = network.face_points_into(pos, 5, 4, 0.9, box, np.empty_like(pos))
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-15)


def test_weights_once_give_interpolate_and_spread():
    rng = np.random.default_rng(4)
    shape = (9, 8, 7)
    pos = rng.uniform(0.6, 1, size=(15, 3)) * (np.array(shape) - 1.2)
    I0, W = kernel.weights_arrays(15)
    kernel.node_weights(pos, *shape, kernel.NOT_PERIODIC, I0, W)
    u = rng.normal(size=(3,) + shape)
    assert np.array_equal(kernel.interpolate_weighted(u, I0, W, np.empty((15, 3))), kernel.interpolate(u, pos))
    vals = rng.normal(size=(15, 3))
    spread = kernel.spread(vals, pos, np.zeros_like(u))
    assert np.array_equal(kernel.spread_weighted(vals, I0, W, np.zeros_like(u)), spread)
    np.testing.assert_allclose(kernel.interpolate(u, pos), kernel.interpolate_reference(u, pos), atol=1e-14)


def _spread_serial(vals, I0, W, out):
    """The node-by-node spreading, in the loop order of spread_weighted (numpy, for bit-comparison)."""
    for p in range(I0.shape[0]):
        for q in range(3):
            for a in range(4):
                for b in range(4):
                    r = (W[p, 0, a] * W[p, 1, b]) * vals[p, q]
                    for c in range(4):
                        out[q, I0[p, 0, a], I0[p, 1, b], I0[p, 2, c]] += r * W[p, 2, c]
    return out


@pytest.mark.parametrize("threads", [1, 2])
def test_spreading_by_slabs_keeps_every_cells_sum_in_node_order(threads):
    """The threads' x-slabs write disjoint cells and add in node order: bit-identical to the serial
    loop, also for nodes next to the walls (supports shifted into the box) and for any partition into slabs."""
    rng = np.random.default_rng(7)
    shape = (11, 6, 5)
    n = 40
    pos = rng.uniform(0.05, 1, size=(n, 3)) * (np.array(shape) - 0.1)
    pos[:4, 0] = [0.1, 0.6, shape[0] - 0.2, shape[0] - 0.7]       # against the x walls
    I0, W = kernel.weights_arrays(n)
    kernel.node_weights(pos, *shape, kernel.NOT_PERIODIC, I0, W)
    vals = rng.normal(size=(n, 3))
    ref = _spread_serial(vals, I0, W, np.zeros((3,) + shape))
    slabs = np.zeros((3,) + shape)
    for lo, hi in ((0, 1), (1, 4), (4, 5), (5, 11)):
        kernel._spread3_slab(vals, I0, W, slabs, lo, hi)
    assert np.array_equal(slabs, ref)
    before = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        got = kernel.spread_weighted(vals, I0, W, np.zeros((3,) + shape))
        u = rng.normal(size=(3,) + shape)
        interp = kernel.interpolate_weighted(u, I0, W, np.empty((n, 3)))
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(got, ref)
    assert np.array_equal(interp, kernel.interpolate(u, pos))


def test_node_leaving_the_box_stops_with_the_coupler_message():
    sim, _ = setup_run(load_scene("fig1c", SMALL + CAT))
    sim.couplers[0].positions[3, 2] = -0.5
    with pytest.raises(ValueError, match="outside the box"):
        sim.step(2)
    sim, _ = setup_run(load_scene("fig1c", SMALL + CAT))
    sim.step(1)
    sim.u[:] = np.nan
    with pytest.raises(FloatingPointError, match="not finite"):
        sim.step(1)


def test_driver_cache_key_follows_the_modules_it_calls():
    cache = stepper.advance._cache
    assert isinstance(cache, stepper._DependentCache)
    assert "adr.py" in cache.DEPENDENCIES and len(cache._deps) == 64

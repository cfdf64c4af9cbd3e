"""Engine and scenes: what gets built, checkpoint/resume, setup checks, CLI."""
import json

import numpy as np
import pytest

from fullsim import cli
from fullsim.engine import Simulation, SpeciesSpec, add_buoyancy_plane_mean, buoyancy_plane_mean_numpy
from fullsim.scene import apply_sets, build_simulation, load_scene, run
from fullsim.units import SetupError, Units


def small_urease(**over):
    sets = ["domain.shape=[10, 8, 6]", "scene.duration=0.05"] + [f"{k}={v}" for k, v in over.items()]
    return load_scene("urease_walls", sets)


def test_urease_scene_builds_only_needed_species_and_kernels():
    sim = build_simulation(small_urease())
    assert list(sim.species) == ["(NH2)2CO", "NH4HCO3"]  # urea and its tracked product, nothing else
    assert [w.face for w in sim.wall_reactions] == ["x_lo", "x_hi"]
    assert sim.conc.shape == (2, 10, 8, 6)


def test_no_species_no_concentration_arrays():
    cfg = small_urease()
    del cfg["species"], cfg["walls"]
    cfg["output"]["fields"] = ["u"]
    sim = build_simulation(cfg)
    assert sim.conc is None and sim.source is None and sim.species == {} and sim.wall_reactions == []


def test_coated_walls_without_substrate_build_nothing():
    cfg = small_urease()
    cfg["species"] = {"H2O2": dict(cfg["species"]["urea"], C_init=1000.0)}
    sim = build_simulation(cfg)
    assert list(sim.species) == ["H2O2"] and sim.wall_reactions == []


class Counter:
    """A stateful coupler: pushes the fluid up in a small patch, with a force that changes in time."""

    def __init__(self):
        self.calls = 0

    def apply(self, sim):
        self.calls += 1
        sim.body_force[2, 2:4, 2:4, 1:3] += 1e-6 * (1 + np.sin(0.1 * self.calls))
        if sim.source is not None:
            sim.source[0, 3, 3, 3] += 1e-3

    def state(self):
        return {"calls": np.array(self.calls)}

    def load_state(self, d):
        self.calls = int(d["calls"])


@pytest.mark.parametrize("precision", ["double", "single"])
def test_resume_is_bit_identical(precision):
    def make():
        cfg = small_urease(**{"fluid.precision": f'"{precision}"'})
        sim = build_simulation(cfg)
        sim.couplers.append(Counter())
        return sim

    a = make()
    a.step(30)
    saved = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in a.state().items()}
    a.step(25)
    b = make()
    b.load_state(saved)
    b.step(25)
    assert a.time_step == b.time_step == 55
    for k, v in a.state().items():
        assert np.array_equal(v, b.state()[k]), k
    assert np.abs(a.u).max() > 0 and a.u.dtype == (np.float32 if precision == "single" else np.float64)


def test_couplers_see_fields_of_current_time_and_their_force_is_used():
    sp = [SpeciesSpec("X", 0.1, 0.0, 1.0, 1.0)]
    sim = Simulation((5, 5, 5), Units(1.0, 1.0), 0.9, species=sp, check_every=0)
    seen = []

    class Probe:
        def apply(self, s):
            seen.append((s.time_step, s.u.copy(), s.conc.copy()))
            assert not s.body_force.any() and not s.source.any()  # zeroed before couplers
            s.body_force[0] += 1e-5

    sim.couplers.append(Probe())
    sim.step(1)
    u1 = sim.u.copy()
    sim.step(1)
    assert seen[1][0] == 1 and np.array_equal(seen[1][1], u1)
    # first step from rest: momentum = half the force (half-force correction), uniform
    np.testing.assert_allclose(u1[0], 0.5e-5, rtol=1e-10)


@pytest.mark.parametrize("sets, words", [
    (["fluid.nu=1e-3"], "tau"),
    (["fluid.u_char=1"], "Mach"),
    (["species.urea.D=1.2e-6"], "FTCS"),
    (["fluid.u_char=2e-4"], "Peclet"),
    (["fluid.bogus=1"], "unknown keys"),
    (["walls.x_lo.kinetics='zero-order'"], "kinetics"),
    (["fluid.buoyancy_reference='mean'"], "buoyancy_reference"),
])
def test_bad_setups_are_refused_with_the_number(sets, words):
    with pytest.raises(SetupError, match=words):
        build_simulation(small_urease(**dict(s.split("=", 1) for s in sets)))


def test_unknown_table_and_bare_set_keys():
    with pytest.raises(SetupError, match="unknown scene table"):
        load_scene("urease_walls", ["nonsense.x=1"])
    cfg = apply_sets({"cavity": {"Ra": 1.0}, "fluid": {}}, ["Ra=1e5"])
    assert cfg["cavity"]["Ra"] == 1e5


def test_cli_run_writes_meta_and_fields(tmp_path, capsys):
    rc = cli.main(["run", "urease_walls", "--out", str(tmp_path), "--no-progress",
                   "--set", "domain.shape=[8,8,6]", "--set", "scene.steps=40"])
    assert rc == 0
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["time_step"] == 40 and meta["lattice"]["collision"] == "bgk"
    # what computed it: the versions installed here and the hash of the source as it is now
    import numba

    from fullsim import _cache
    assert meta["code"]["versions"]["numba"] == numba.__version__
    assert meta["code"]["fullsim_source_sha256"] == _cache.source_hash(_cache.PACKAGE)
    with np.load(tmp_path / "fields.npz") as z:
        assert z["conc"].shape == (2, 8, 8, 6) and z["u"].shape == (3, 8, 8, 6)
    assert cli.main(["run", "urease_walls", "--set", "fluid.nu=1e-3", "--no-progress"]) == 2
    assert "tau" in capsys.readouterr().err


def test_until_and_resume_continue_the_run(tmp_path):
    # the wall-clock limit is checked every PROGRESS_STRIDE (1000) steps: 0 minutes stops at 1000
    sets = ["domain.shape=[8,8,6]", "scene.steps=1500"]
    _, m1 = run(load_scene("urease_walls", sets), tmp_path / "a", until_minutes=0.0, progress=False)
    assert m1["stopped_by"] == "until" and m1["time_step"] == 1000
    assert (tmp_path / "a" / "checkpoint.npz").exists()
    sim_b, m2 = run(load_scene("urease_walls", sets), tmp_path / "b", resume=tmp_path / "a", progress=False)
    sim_c, _ = run(load_scene("urease_walls", sets), tmp_path / "c", progress=False)
    assert m2["time_step"] == 1500 and m2["stopped_by"] == "steps"
    assert np.array_equal(sim_b.conc, sim_c.conc) and np.array_equal(sim_b.u, sim_c.u)
    # the resumed run's total wall time includes the first part's
    assert m2["timing"]["wall_total_s"] > m1["timing"]["wall_total_s"] > 0
    assert m2["timing"]["wall_total_s"] > m2["timing"]["run_s"] + m1["timing"]["run_s"]


def test_resume_takes_the_earlier_wall_time_from_the_checkpoint(tmp_path):
    # a run killed between checkpoints leaves no meta.json; the checkpoint carries its wall time
    from fullsim import checkpoint
    sets = ["domain.shape=[8,8,6]", "scene.steps=1500"]
    _, m1 = run(load_scene("urease_walls", sets), tmp_path / "a", until_minutes=0.0, progress=False)
    stored = checkpoint.wall_seconds(tmp_path / "a")
    assert 0 < stored <= m1["timing"]["wall_total_s"]
    (tmp_path / "a" / "meta.json").unlink()
    _, m2 = run(load_scene("urease_walls", sets), tmp_path / "b", resume=tmp_path / "a", progress=False)
    assert m2["timing"]["wall_total_s"] > stored + m2["timing"]["run_s"]
    # a meta.json older than the checkpoint (here: one claiming a day) is not what is resumed
    (tmp_path / "a" / "meta.json").write_text(json.dumps({"timing": {"wall_total_s": 86400.0}}))
    _, m3 = run(load_scene("urease_walls", sets), tmp_path / "c", resume=tmp_path / "a", progress=False)
    assert stored + m3["timing"]["run_s"] < m3["timing"]["wall_total_s"] < 3600.0
    assert checkpoint.wall_seconds(tmp_path / "nowhere") is None


def test_runtime_check_stops_when_cell_peclet_is_exceeded():
    sp = [SpeciesSpec("X", 0.01, 0.0, 1.0, 1.0)]
    sim = Simulation((6, 6, 6), Units(1.0, 1.0), 0.8, species=sp, check_every=10)
    sim.set_equilibrium(u=np.array([0.05, 0.0, 0.0]).reshape(3, 1, 1, 1) * np.ones((3, 6, 6, 6)))
    with pytest.raises(FloatingPointError, match="cell Peclet number"):
        sim.step(10)


def test_plane_mean_buoyancy_kernel_matches_numpy_reference():
    rng = np.random.default_rng(3)
    conc = rng.normal(size=(2, 7, 5, 4))
    beta = np.array([1.3e-3, -4.0e-4])
    F = np.zeros((3, 7, 5, 4))
    add_buoyancy_plane_mean(F, conc, beta, 0.7)
    np.testing.assert_allclose(F[2], buoyancy_plane_mean_numpy(conc, beta, 0.7), rtol=1e-12, atol=1e-15)
    assert not F[:2].any()
    np.testing.assert_allclose(F[2].mean(axis=(0, 1)), 0.0, atol=1e-15)


def _depleted_box(reference):
    """A closed box whose reactant is uniformly 4.4 mol/m^3 below C_ref (as late in a sheet run),
    at 10 x the paper's dt: physically hydrostatic, no flow."""
    dt = 1.67e-2
    un = Units(dx=1e-4, dt=dt, rho0=1000.0)
    sp = SpeciesSpec("H2O2", un.diffusivity(1.4e-9), 1.056e-5, 9.5, 13.9)
    sim = Simulation((12, 12, 17), un, 0.5 + 3 * un.viscosity(1e-6), gravity_lu=un.acceleration(9.81),
                     species=[sp], buoyancy_reference=reference)
    sim.set_equilibrium()
    sim.step(600)   # 10 s, several viscous times H^2/nu
    return float(np.abs(un.velocity_si(sim.u)).max())


def test_plane_mean_buoyancy_removes_the_hydrostatic_spurious_current():
    # fixed reference: the LBM carries the hydrostatic load as a density stratification and a
    # spurious current appears; plane-mean reference: the same physics, no load, no current
    assert _depleted_box("fixed") > 1e-8
    assert _depleted_box("plane_mean") < 1e-15


def test_plane_mean_refused_with_periodic_z():
    un = Units(dx=1e-4, dt=1e-2, rho0=1000.0)
    with pytest.raises(SetupError, match="periodic z"):
        Simulation((4, 4, 4), un, 1.0, periodic=(False, False, True), buoyancy_reference="plane_mean")

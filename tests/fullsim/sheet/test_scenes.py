"""The eleven paper scenes build and step from the scene loader; bad scenes are refused."""
import json

import numpy as np
import pytest

from fullsim.scene import load_scene, run
from fullsim.units import SetupError

SCENES = ["fig1c", "fig1d", "fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d", "fig4b", "fig4c", "fig4d"]


@pytest.mark.parametrize("name", SCENES)
def test_scene_runs(name, tmp_path):
    cfg = load_scene(name, ["scene.steps=3"])
    sim, meta = run(cfg, tmp_path, progress=False)
    assert sim.time_step == 3
    cp = sim.couplers[0]
    active = set(meta["sheet_active_enzymes"])
    present = set(sim.species)
    # only what the scene needs: an enzyme works iff its substrate is present; no idle wall kernels
    from fullsim import chemistry
    for e in meta["sheet_node_enzymes"]:
        assert (e in active) == (chemistry.enzyme(e).substrate in present)
    for w in sim.wall_reactions:
        assert w.substrate in present
    assert (tmp_path / "snapshot_final.png").stat().st_size < 300_000
    assert json.loads((tmp_path / "meta.json").read_text())["sheet"]["kappa_s"] == 20e-12
    assert np.isfinite(cp.positions).all()


def test_fig2_reactants_select_the_patches():
    want = {"fig2b": ({"CAT"}, []), "fig2c": ({"AP"}, []), "fig2d": (set(), ["UR", "UR"])}
    for name, (enz, walls) in want.items():
        cfg = load_scene(name, ["scene.steps=0"])
        sim, meta = run(cfg, None, progress=False)
        assert set(meta["sheet_active_enzymes"]) == enz
        assert [w.enzyme for w in sim.wall_reactions] == walls
    assert set(sim.species) == {"(NH2)2CO", "NH4HCO3"}    # no field for absent species


@pytest.mark.parametrize("slip", [[], ["sheet.node_radius=1.3e-4"]])   # the slip keeps F^{n-1} as state
def test_resume_through_the_run_loop_is_bit_identical(tmp_path, slip):
    small = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", "domain.dt=1.67e-2",
             'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "sheet.sample_every=0.1"] + slip
    cfg = load_scene("fig1c", small + ["scene.steps=60"])
    full, _ = run(cfg, tmp_path / "a", progress=False)
    cfg = load_scene("fig1c", small + ["scene.steps=25"])
    run(cfg, tmp_path / "b", progress=False)
    cfg = load_scene("fig1c", small + ["scene.steps=60"])
    resumed, _ = run(cfg, tmp_path / "b", resume=tmp_path / "b", progress=False)
    assert np.array_equal(full.couplers[0].positions, resumed.couplers[0].positions)
    assert np.array_equal(full.f, resumed.f) and np.array_equal(full.conc, resumed.conc)
    sa, sb = np.load(tmp_path / "a" / "series.npz"), np.load(tmp_path / "b" / "series.npz")
    assert np.array_equal(sa["centre_height"], sb["centre_height"]) and len(sa["time_s"]) == 11


@pytest.mark.parametrize("sets, match", [
    (["domain.shape=[20, 42, 17]"], "outside the box"),                         # sheet does not fit
    (['sheet.patch=[{enzyme = "CAT", i = [0, 16], j = [0, 15]}]'], "outside the sheet"),
    (['sheet.patch=[{enzyme = "GOX", i = [0, 15], j = [0, 15]}]'], "unknown enzyme"),
    (["species.XYZ.C_init=1.0"], "XYZ"),                                          # unknown species
    (["domain.dt=0.2"], "tau"),                                                  # unstable lattice numbers
    (["fluid.u_char=1e-2"], "Mach"),
    (["sheet.kappa_b=-1.0"], "kappa_b"),
    (["sheet.initial_height_r0=20.0"], "outside the box"),
    (['sheet.buoyancy="solid"'], r"buoyancy = 'solid' is not allowed: it must be one of printed, displaced"),
    (["sheet.wall_r0_dx=0.0"], "wall_r0_dx = 0.0 is not allowed"),
    (["sheet.wall_r0_dx=13.0"], "initial height 15.6 dx is outside the box"),
    (["lift.weights=-1.0"], r"\[lift\] weights = -1.0 is not allowed"),
    (["lift.weights=1.0", "sheet.excess_density=0.0"], "needs a sheet with weight"),
])
def test_bad_scenes_refused(sets, match):
    with pytest.raises(SetupError, match=match):
        run(load_scene("fig1c", sets + ["scene.steps=1"]), None, progress=False)


def test_snapshots_land_on_their_own_time_step(tmp_path):
    # dt = 1.67e-2 s; sample_every = 0.5 s = 30 steps; snapshots at 0, 0.01 min (36 steps) and 0.02 min
    # (72 steps), not multiples of the sample interval: each file holds the state of its own step
    small = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", "sheet.sample_every=0.5", "domain.dt=1.67e-2",
             'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "scene.steps=80",
             "sheet.snapshots=[0, 0.01, 0.02]", "sheet.snapshot_fields=true"]
    _, meta = run(load_scene("fig1c", small), tmp_path, progress=False)
    steps = {}
    for f in sorted(tmp_path.glob("snapshot_0*min.npz")):
        with np.load(f) as z:
            steps[f.name] = int(z["time_step"])
            assert str(z["label"]) == "flat" and list(z["nodes"]) == [6, 6]   # 1.3 s: nothing has moved yet
    assert meta["sheet_final"]["shape"]["label"] == "flat"
    assert steps == {"snapshot_00000.00min.npz": 0, "snapshot_00000.01min.npz": 36, "snapshot_00000.02min.npz": 72}
    with np.load(tmp_path / "fluid_00000.02min.npz") as z:   # the fluid beside the sheet, same step
        assert int(z["time_step"]) == 72 and z["velocity"].shape == (3, 16, 16, 10)


def test_stop_file_stops_with_a_checkpoint_and_the_run_resumes(tmp_path, monkeypatch):
    from chemomorph.trackers import StopFileTracker
    small = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]",
             'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "scene.steps=2500"]
    full, _ = run(load_scene("fig1c", small), tmp_path / "a", progress=False)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "STOP").touch()
    start = StopFileTracker.start
    monkeypatch.setattr(StopFileTracker, "start", lambda self, state, t: None)   # keep the file: stop at once
    stopped, meta = run(load_scene("fig1c", small), tmp_path / "b", progress=False)
    assert meta["stopped_by"] == "stop file" and stopped.time_step == 1000
    assert not (tmp_path / "b" / "STOP").exists() and (tmp_path / "b" / "checkpoint.npz").exists()
    monkeypatch.setattr(StopFileTracker, "start", start)
    (tmp_path / "b" / "STOP").touch()                  # stale: removed when the resumed run starts
    resumed, meta = run(load_scene("fig1c", small), tmp_path / "b", resume=tmp_path / "b", progress=False)
    assert meta["stopped_by"] == "steps" and resumed.time_step == 2500
    assert np.array_equal(full.f, resumed.f)

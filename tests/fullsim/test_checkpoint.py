"""checkpoint.npz carries the scene configuration; --resume refuses another configuration."""
import numpy as np
import pytest

from fullsim import checkpoint, cli
from fullsim.scene import load_scene, run
from fullsim.units import SetupError

SMALL = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]",
         'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "scene.steps=12"]


@pytest.fixture(scope="module")
def fig1c_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig1c")
    run(load_scene("fig1c", SMALL), d, progress=False)
    return d


def test_checkpoint_stores_the_configuration(fig1c_run):
    with np.load(fig1c_run / checkpoint.FILENAME) as z:
        assert checkpoint.CONFIG_KEY in z.files and int(z["time_step"]) == 12


def test_resume_with_another_scene_is_refused_naming_the_keys(fig1c_run, tmp_path):
    other = load_scene("fig2b", SMALL)    # same box, another reactant and sheet
    with pytest.raises(SetupError, match="another configuration") as e:
        run(other, tmp_path / "b", resume=fig1c_run, progress=False)
    assert "sheet.kappa_b" in str(e.value)
    assert not (tmp_path / "b").exists()   # refused before anything is written


def test_resume_with_a_changed_physical_value_names_it(fig1c_run, tmp_path):
    cfg = load_scene("fig1c", SMALL + ["sheet.excess_density=0.005"])
    with pytest.raises(SetupError, match=r"sheet\.excess_density \(checkpoint"):
        run(cfg, tmp_path / "c", resume=fig1c_run, progress=False)


def test_run_control_keys_may_change_on_resume(fig1c_run, tmp_path):
    cfg = load_scene("fig1c", SMALL[:-1] + ["scene.steps=18", "scene.threads=2", "sheet.snapshots=[0.1]"])
    sim, meta = run(cfg, tmp_path / "d", resume=fig1c_run, progress=False)
    assert meta["time_step"] == 18


def test_config_differences_ignores_derived_and_run_control_keys():
    a = {"scene": {"steps": 1, "name": "x"}, "fluid": {"nu": 1e-6}, "_reactions": ["CAT"]}
    b = {"scene": {"steps": 5, "name": "y"}, "fluid": {"nu": 2e-6}}
    assert checkpoint.config_differences(a, b) == ["fluid.nu"]
    assert checkpoint.config_differences(a, a | {"_x": 1}) == []


def test_resume_from_a_folder_without_checkpoint_exits_2(tmp_path, capsys):
    out = tmp_path / "out"
    rc = cli.main(["run", "fig1c", "--out", str(out), "--resume", str(tmp_path), "--no-progress",
                   *sum((["--set", s] for s in SMALL), [])])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "checkpoint.npz" in err[0] and str(tmp_path) in err[0]
    assert not out.exists()

"""Steady-state branches: each point from the one before, the steadiness test, killable and resumable."""
import csv
import json

import numpy as np
import pytest

from fullsim.tools import branches

# the lift scene on the small box of tests/fullsim/sheet/test_contact.py, the contact resolved (3 dx)
BASE = ["domain.shape=[24, 24, 16]", "sheet.nodes=[8, 8]", "scene.threads=1", "sheet.snapshots=[]",
        "domain.dt=3.34e-2", "sheet.initial_height_r0=1.0", "sheet.wall_r0_dx=3.0"]
# double, as test_contact's numbers are, and as the rest of the suite compiles the driver
SMALL = BASE + ["fluid.precision='double'"]
CRIT = dict(window=5.0, tol=0.05, cap=10.0, check=5.0)


class Killed(Exception):
    pass


def test_points_go_up_then_back_down():
    assert branches.points([1.0, 2.0, 3.0]) == [("up", 1.0), ("up", 2.0), ("up", 3.0), ("down", 2.0), ("down", 1.0)]
    assert branches.points([1.0, 2.0], down=False) == [("up", 1.0), ("up", 2.0)]
    assert branches.points([3.0, 2.0], down_only=True) == [("down", 3.0), ("down", 2.0)]
    with pytest.raises(ValueError, match="highest down"):
        branches.branches("lift", "lift.weights", [1.0, 2.0], SMALL, "/tmp/x-never", down_only=True)


def test_criterion_refuses_bad_values():
    with pytest.raises(ValueError, match="--window"):
        branches.Criterion(window=25.0, check=10.0)
    with pytest.raises(ValueError, match="--cap"):
        branches.Criterion(window=30.0, cap=20.0)
    with pytest.raises(ValueError, match="--tol"):
        branches.Criterion(tol=-1.0)


def test_branch_rest_then_lift_then_rest(tmp_path):
    out = tmp_path / "b"
    rows = branches.branches("lift", "lift.weights", [0.0, 4.0], SMALL, out, branches.Criterion(**CRIT),
                             log=lambda s: None)
    assert [(r["direction"], r["value"]) for r in rows] == [("up", 0.0), ("up", 4.0), ("down", 0.0)]
    rest, lifted, back = rows
    # no lift: the sheet lies still at its rest height, steady after one window
    assert rest["steady"] and rest["minutes"] == pytest.approx(5.0, rel=1e-3)
    assert abs(rest["centre_dx"] - rest["rest_dx"]) < 0.05
    # four weights: the centre rises (test_contact: 1.67 dx in 20 min), not steady within the 10-min cap
    assert not lifted["steady"] and lifted["minutes"] == pytest.approx(10.0, rel=1e-3)
    assert lifted["centre_dx"] > rest["centre_dx"] + 0.3
    assert abs(lifted["corner_dx"] - lifted["rest_dx"]) < 0.1
    # each point goes on from the one before: the run's clock adds up
    assert back["t_min"] == pytest.approx(rest["minutes"] + lifted["minutes"] + back["minutes"], rel=1e-6)
    assert back["centre_dx"] < lifted["centre_dx"]      # the lift is off: the dome comes down
    with open(out / "branches.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [r["lift.weights"] for r in table] == ["0", "4", "0"]
    assert (out / "branches.png").stat().st_size > 0
    with np.load(out / "points" / "01_up_4" / "end.npz") as z:
        assert z["positions"].shape == (64, 3)
    # another command into the same folder is refused
    with pytest.raises(ValueError, match="another command"):
        branches.branches("lift", "lift.weights", [0.0, 2.0], SMALL, out, branches.Criterion(**CRIT))


def test_killed_point_resumes_exactly(tmp_path):
    crit = branches.Criterion(**CRIT)
    ref = tmp_path / "ref"
    branches.branches("lift", "lift.weights", [4.0], SMALL, ref, crit, down=False, log=lambda s: None)

    def kill_after_first_check(s):
        if " min, centre" in s:
            raise Killed

    out = tmp_path / "killed"
    with pytest.raises(Killed):   # killed after the point's first check, with its checkpoint written (every check)
        branches.branches("lift", "lift.weights", [4.0], SMALL, out, crit, down=False, ckpt_wall_s=0.0,
                          log=kill_after_first_check)
    part = out / "points" / "00_up_4" / "partial.npz"
    assert part.is_file() and not (out / "points" / "00_up_4" / "row.json").exists()
    rows = branches.branches("lift", "lift.weights", [4.0], SMALL, out, crit, down=False, log=lambda s: None)
    assert not part.exists() and rows[0]["minutes"] == pytest.approx(10.0, rel=1e-3)
    with np.load(ref / "points" / "00_up_4" / "end.npz") as a, np.load(out / "points" / "00_up_4" / "end.npz") as b:
        np.testing.assert_array_equal(a["positions"], b["positions"])
    with np.load(ref / "points" / "00_up_4" / "end_state.npz") as a, \
            np.load(out / "points" / "00_up_4" / "end_state.npz") as b:
        np.testing.assert_array_equal(a["state.f"], b["state.f"])
    assert json.loads((out / "branches.json").read_text())["param"] == "lift.weights"


@pytest.mark.slow   # five lift runs (about 280 s); the exact resume is test_killed_point_resumes_exactly's
def test_clone_without_large_files_goes_on_from_the_seeds(tmp_path):
    """A clone of a branch directory keeps only the small files (seed.npz, partial_seed.npz): the branch
    goes on from them, warm (the fluid at equilibrium), and ends close to the uninterrupted branch."""
    crit = branches.Criterion(**CRIT)
    ref = tmp_path / "ref"
    ref_rows = branches.branches("lift", "lift.weights", [4.0, 2.0], SMALL, ref, crit, log=lambda s: None,
                                 down_only=True)

    def kill_in_second_point(s):
        if "= 2: 5 min" in s:
            raise Killed

    out = tmp_path / "cut"
    with pytest.raises(Killed):
        branches.branches("lift", "lift.weights", [4.0, 2.0], SMALL, out, crit, ckpt_wall_s=0.0,
                          log=kill_in_second_point, down_only=True)
    first, second = out / "points" / "00_down_4", out / "points" / "01_down_2"
    state_bytes = (first / "end_state.npz").stat().st_size
    assert (first / "seed.npz").stat().st_size < state_bytes / 4
    for f in (first / "end_state.npz", second / "partial.npz"):   # what git does not keep
        f.unlink()
    rows = branches.branches("lift", "lift.weights", [4.0, 2.0], SMALL, out, crit, log=lambda s: None,
                             down_only=True)
    assert [r["start"] for r in rows] == ["t0", "seed"] and [r["start"] for r in ref_rows] == ["t0", "state"]
    assert rows[1]["t_min"] == pytest.approx(ref_rows[1]["t_min"], rel=1e-6)
    with np.load(ref / "points" / "01_down_2" / "end.npz") as a, np.load(second / "end.npz") as b:
        moved = np.abs(a["positions"] - np.load(first / "end.npz")["positions"]).max()
        gap = np.abs(a["positions"] - b["positions"]).max()
    assert moved > 0.05          # the second point moves the sheet ...
    assert gap < 0.02 * moved    # ... and the warm start follows it to within 2 % of that motion
    assert not (second / "partial_seed.npz").exists()
    assert (second / "seed.npz").is_file() and not (first / "seed.npz").exists()   # the last point's seed only


def test_cli_refuses_bad_values(capsys):
    assert branches.main(["lift", "--param", "lift.weights", "--values", "0,-1", "--out", "/tmp/x-never"]) == 2
    err = capsys.readouterr().err
    assert "weights" in err


def test_precision_is_recorded_and_a_double_branch_is_not_continued_in_single(tmp_path):
    assert branches.precision_of(["a=1", "fluid.precision='single'", 'fluid.precision = "double"']) == "double"
    assert branches.precision_of(["a=1"]) == "double"
    out = tmp_path / "old"
    out.mkdir()
    crit = branches.Criterion(**CRIT)
    # a branch written before the option: no precision key, no fluid.precision among its sets
    old = {"scene": "lift", "param": "lift.weights", "values": [0.0], "sets": BASE, "down": True,
           **crit.as_dict()}
    (out / "branches.json").write_text(json.dumps(old))
    with pytest.raises(ValueError, match=r"differs in \['precision'\].*--precision double"):
        branches.branches("lift", "lift.weights", [0.0], BASE, out, crit, log=lambda s: None)
    with pytest.raises(ValueError, match="another command"):   # what single would have written
        branches.branches("lift", "lift.weights", [0.0], BASE + ["fluid.precision='single'"], out, crit,
                          precision="double", log=lambda s: None)


def test_a_key_of_the_initial_state_is_refused_unless_a_family(tmp_path):
    """species.X.C_init only sets the fields at t = 0: a point continued from the one before would keep
    the fields it had, whatever the value.  Refused before any run, with the way out named."""
    with pytest.raises(ValueError, match="sets the initial state.*--family"):
        branches.branches("fig2b", "species.H2O2.C_init", [20.0, 40.0], [], tmp_path / "b")
    assert branches.sets_initial_state("species.PNPP.C_init") and branches.sets_initial_state("sheet.centre_xy")
    assert not branches.sets_initial_state("sheet.rates.CAT")


def test_a_family_runs_every_value_from_t0(tmp_path):
    """--family: each point is its own run from t = 0, so its end is that of the value run alone."""
    crit = branches.Criterion(window=2.0, tol=0.05, cap=4.0, check=2.0)   # short points: only the start matters
    fam = branches.branches("lift", "lift.weights", [0.0, 4.0], SMALL, tmp_path / "fam", crit, log=lambda s: None,
                            family=True)
    assert [(r["direction"], r["value"], r["start"]) for r in fam] == [("up", 0.0, "t0"), ("up", 4.0, "t0")]
    assert fam[1]["t_min"] == pytest.approx(fam[1]["minutes"], rel=1e-9)      # its own clock
    alone = tmp_path / "alone"
    branches.branches("lift", "lift.weights", [4.0], SMALL, alone, crit, down=False, log=lambda s: None)
    with np.load(tmp_path / "fam" / "points" / "01_up_4" / "end.npz") as a, \
            np.load(alone / "points" / "00_up_4" / "end.npz") as b:
        np.testing.assert_array_equal(a["positions"], b["positions"])
    assert json.loads((tmp_path / "fam" / "branches.json").read_text())["family"] is True


CHEM = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", "scene.threads=1", "sheet.snapshots=[]",
        'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "fluid.precision='double'"]


def _spent(rows):
    return [1.0 - float(r["fuel"].split("=")[1]) for r in rows]


@pytest.mark.parametrize("fresh", [False, True])
def test_the_fuel_column_and_fresh_species(tmp_path, fresh):
    """Two equal points of a catalase branch.  Carried on, the second spends the reactant on top of what
    the first left, so twice as much is gone at its end; with --fresh-species it starts full again and
    ends where the first did (the flow it starts in changes the uptake only a little)."""
    crit = branches.Criterion(window=1.0, tol=1e-9, cap=1.0, check=1.0)    # never steady: 1 min each
    rows = branches.branches("fig2b", "sheet.rates.CAT", [1e-4, 1e-4], CHEM, tmp_path / "b", crit, down=False,
                             log=lambda s: None, fresh=fresh)
    assert [r["fuel"].split("=")[0] for r in rows] == ["H2O2", "H2O2"]
    first, second = _spent(rows)
    assert 1e-3 < first < 0.2
    if fresh:
        assert second == pytest.approx(first, rel=0.1)
        assert json.loads((tmp_path / "b" / "branches.json").read_text())["fresh_species"] is True
    else:
        assert second == pytest.approx(2 * first, rel=0.1)
    with open(tmp_path / "b" / "branches.csv", newline="") as fh:
        assert [r["fuel"] for r in csv.DictReader(fh)] == [r["fuel"] for r in rows]


def test_a_reactants_start_is_a_branch_parameter_with_fresh_species(tmp_path):
    """With --fresh-species every point starts its species at the point's own C_init, so C_init is a drive
    like a rate: the second point (40 after 20) ends with about all of its 40 left, not with the half that
    the 20 of the point before would give."""
    crit = branches.Criterion(window=1.0, tol=1e-9, cap=1.0, check=1.0)
    key = "species.H2O2.C_init"
    assert not branches.sets_initial_state(key, fresh=True) and branches.sets_initial_state(key)
    rows = branches.branches("fig2b", key, [20.0, 40.0], CHEM + ["sheet.rates.CAT=1e-4"], tmp_path / "b", crit,
                             down=False, log=lambda s: None, fresh=True)
    left = [float(r["fuel"].split("=")[1]) for r in rows]
    assert 0.8 < left[0] < 1.0 and 0.8 < left[1] < 1.0


def test_a_param_of_several_keys_gives_each_the_value(tmp_path):
    assert branches.param_sets("species.H2O2.C_init+species.PNPP.C_init", 5.0) == [
        "species.H2O2.C_init=5.0", "species.PNPP.C_init=5.0"]
    # every key is checked: one key of the initial state is enough to need --family (or fresh species)
    assert branches.sets_initial_state("sheet.rates.CAT+sheet.centre_xy", fresh=True)
    with pytest.raises(ValueError, match="empty key"):
        branches.param_keys("species.H2O2.C_init+")

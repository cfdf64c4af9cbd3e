"""python -m fullsim sweep: validation before any run, rows, agreement with a single run, resume."""
import csv

import numpy as np
import pytest

import fullsim.scene as fs
from fullsim import sweep as S
from fullsim.cli import main
from fullsim.sheet import shape

# 20 steps of fig2b (0.33 s simulated), one sample at the end; a snapshot at 18 steps
# (snapshot_00000.01min.npz: the file names round to 0.01 min)
SETS = ["scene.steps=20", "sheet.sample_every=0.334", "sheet.snapshots=[0.005]"]


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("grid, named", [("species.H2O2.C_init=40,-3", "-3"),
                                         ("sheet.kappa_z=1", "kappa_z"),
                                         ("sheet.nodes=[16,16],[2,2]", "[2,2]")])
def test_bad_point_refused_before_any_run(tmp_path, capsys, monkeypatch, grid, named):
    monkeypatch.setattr(fs, "run", lambda *a, **k: pytest.fail("a run started"))
    out = tmp_path / "sw"
    assert main(["sweep", "fig2b", "--grid", grid, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert grid.split("=")[0] in err and named in err
    assert not (out / "results.csv").exists()


def test_sweep_rows_until_and_resume(tmp_path, monkeypatch, capsys):
    calls = []
    real = fs.run

    def recording(cfg, outdir=None, until_minutes=None, resume=None, progress=None):
        calls.append((str(outdir), None if resume is None else str(resume)))
        return real(cfg, outdir, until_minutes=until_minutes, resume=resume, progress=progress)

    monkeypatch.setattr(fs, "run", recording)
    out = tmp_path / "sw"
    grid = ["species.H2O2.C_init=40,47"]
    # one in-process worker: the runs' own PNGs (matplotlib) must not be drawn from two threads
    # of one process at once; the command line's workers are processes
    kw = dict(workers=1, processes=False, progress=False, warm_up=False)

    # the sweep's wall-clock limit passes before any point starts: both left unfinished
    S.sweep("fig2b", grid, SETS, out, until=1e-9, **kw)
    assert calls == [] and [r["status"] for r in _rows(out / "results.csv")] == ["unfinished"] * 2

    # point 47 was stopped half way by hand (a checkpoint at step 10, no finished row)
    pid = [r["id"] for r in _rows(out / "results.csv")][1]
    cfg = fs.load_scene("fig2b", ["scene.steps=10", *SETS[1:], "scene.threads=1",
                                  "scene.progress=false", "species.H2O2.C_init=47"])
    real(cfg, out / "runs" / pid, progress=False)
    capsys.readouterr()
    S.sweep("fig2b", grid, SETS, out, **kw)
    assert "0 done, 2 to run" in capsys.readouterr().out
    assert dict(calls) == {str(out / "runs" / r["id"]): (str(out / "runs" / pid) if r["id"] == pid
                                                         else None)
                           for r in _rows(out / "results.csv")}
    rows = _rows(out / "results.csv")
    for r in rows:
        assert r["status"] == "completed" and r["time_step"] == "20", r["message"]
        assert float(r["centre_height_dx"]) > 0 and len(r["corner_heights_dx"].split(";")) == 4
        # one pair of columns per snapshot file (named by its minutes, as the file is)
        for c in ("centre_dx@0.01min", "corner_max_dx@0.01min", "label@0.01min", "label", "wall_seconds"):
            assert r[c] != "", c
        with np.load(out / "runs" / r["id"] / "snapshot_00000.01min.npz") as z:
            rest = fs.load_scene("fig2b")["sheet"]["wall_r0_dx"]    # the scene's rest height on the floor
            assert r["label@0.01min"] == shape.classify(z["positions"], z["nodes"], rest)["label"]
    assert list(rows[0])[-2:] == ["run_dir", "message"]
    assert (out / "phase.png").exists()

    # done rows are not run again
    calls.clear()
    S.sweep("fig2b", grid, SETS, out, **kw)
    assert calls == []

    # a point = a single run of the same settings
    cfg = fs.load_scene("fig2b", SETS + ["scene.threads=1", "scene.progress=false",
                                         "species.H2O2.C_init=40"])
    _, meta = real(cfg, tmp_path / "one", progress=False)
    assert float(rows[0]["centre_height_dx"]) == meta["sheet_final"]["centre_height_dx"]
    snap = S.snapshot_heights(tmp_path / "one", cfg["sheet"]["nodes"])
    assert sorted(snap) == [0.01]
    assert float(rows[0]["centre_dx@0.01min"]) == snap[0.01][0]


@pytest.mark.parametrize("labels, expect", [({330.0: "dome", 390.0: "dome"}, True),
                                            ({330.0: "bowl", 390.0: "dome"}, False),
                                            ({330.0: "lifted", 390.0: "lifted"}, False),
                                            ({390.0: "dome"}, None)])
def test_held_needs_the_same_label_an_hour_before_the_end(labels, expect):
    assert S.held(labels, 390.0) is expect

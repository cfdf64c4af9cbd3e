"""python -m lubrication sweep: grids, validation, resume, agreement with single runs, Dask."""
import csv
import math

import numpy as np
import pytest

from chemomorph import sweep as engine
from lubrication import solvers
from lubrication import sweeps as S
from lubrication.cli import main

SHORT = ["t_end=0.004", "outputs=[0.002,0.004]", "n_chamber=64"]


def test_grid_forms():
    g = engine.parse_grid("Ra=0.5, 1,2")
    assert g.key == "Ra" and g.texts == ("0.5", "1", "2") and g.values == (0.5, 1, 2)
    g = engine.parse_grid("B=log:1e-8:1e-6:9")
    assert len(g.values) == 9 and g.values[0] == 1e-8 and g.values[-1] == 1e-6
    assert np.allclose(np.log10(g.values), np.linspace(-8, -6, 9))
    g = engine.parse_grid("Ra=lin:0.5:2:4")
    assert g.values == (0.5, 1.0, 1.5, 2.0) and g.texts[1] == "1.0"    # floats stay floats
    g = engine.parse_grid("patches=[[0.3,0.7]],[[0.4,0.6],[0.65,0.7]]")
    assert g.values == ([[0.3, 0.7]], [[0.4, 0.6], [0.65, 0.7]])
    for bad in ("Ra", "Ra=log:0:1:3", "Ra=lin:0:1", "Ra=lin:0:1:x", "Ra=1,,2", "Ra=lin:0:1:0"):
        with pytest.raises(engine.SweepError):
            engine.parse_grid(bad)


def test_expand_and_ids():
    pts = engine.expand([engine.parse_grid("a=1,2"), engine.parse_grid("b=lin:0:1:3")])
    assert len(pts) == 6 and pts[0] == (("a", "1"), ("b", "0.0")) and pts[1][1] == ("b", "0.5")
    assert engine.point_id((("a", "1"), ("b", "0.5"))) == engine.point_id((("b", "0.50"), ("a", "1.0")))
    assert len({engine.point_id(p) for p in pts}) == 6
    with pytest.raises(engine.SweepError):
        engine.expand([engine.parse_grid("a=1"), engine.parse_grid("a=2")])


@pytest.mark.parametrize("grid, named", [("Ra=0.5,-1", "-1"), ("Rb=1,2", "Rb"),
                                         ("n_chamber=64,7", "7")])
def test_bad_point_refused_before_any_run(tmp_path, capsys, monkeypatch, grid, named):
    def no_solve(*a, **k):
        raise AssertionError("a run started")
    monkeypatch.setattr(solvers, "solve", no_solve)
    out = tmp_path / "sw"
    assert main(["sweep", "fig6", "--grid", "cini_over_C0=1,2", "--grid", grid, "--out", str(out),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    key = grid.split("=")[0]
    assert key in err and named in err
    assert not (out / "results.csv").exists() and not (out / "runs").exists()


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_sweep_resume_and_single_run_agreement(tmp_path, monkeypatch, capsys):
    calls = []
    real = solvers.solve

    def counting(model, n_chamber, *a, **k):
        if n_chamber == 64:                  # the points (the worker warm-up solves on 32 cells)
            calls.append(model.Ra)
        return real(model, n_chamber, *a, **k)

    monkeypatch.setattr(solvers, "solve", counting)
    out = tmp_path / "sw"
    grids = ["Ra=1,2", "cini_over_C0=lin:1:2:2"]
    res = S.sweep("fig6", grids, SHORT, out, workers=2, processes=False, progress=False)
    assert res.n_run == 4 and len(calls) == 4
    rows = _rows(out / "results.csv")
    assert [r["Ra"] for r in rows] == ["1", "1", "2", "2"]
    cols = list(rows[0])
    for c in ("id", "Ra", "cini_over_C0", "status", "t_reached", "event_x", "max_abs_h_minus_1",
              "n_peaks", "solve_seconds", "solution", "meta", "run_dir", "message"):
        assert c in cols
    assert all(r["status"] == "completed" and math.isclose(float(r["t_reached"]), 0.004) for r in rows)
    assert (out / "phase.png").exists()

    # drop two rows: the rerun runs exactly those two
    keep = rows[:1] + rows[3:]
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(keep)
    calls.clear()
    capsys.readouterr()
    res = S.sweep("fig6", grids, SHORT, out, workers=2, processes=False, progress=False)
    assert "2 done, 2 to run" in capsys.readouterr().out
    assert sorted(calls) == [1, 2] and res.n_run == 2
    rows2 = _rows(out / "results.csv")
    assert [r["id"] for r in rows2] == [r["id"] for r in rows]
    calls.clear()
    S.sweep("fig6", grids, SHORT, out, workers=2, processes=False, progress=False)
    assert calls == []

    # a point of the sweep = python -m lubrication run of that point
    one = tmp_path / "one"
    point = rows[2]
    assert main(["run", "fig6", *sum((["--set", s] for s in SHORT), []), "--set", "Ra=2",
                 "--set", "cini_over_C0=1.0", "--out", str(one), "--no-progress"]) == 0
    with np.load(one / "solution.npz") as a, np.load(out / point["solution"]) as b:
        assert np.array_equal(a["h"], b["h"]) and np.array_equal(a["t"], b["t"])
        assert float(point["max_abs_h_minus_1"]) == float(np.abs(b["h"][-1] - 1).max())
        assert int(point["n_peaks"]) == S.count_peaks(b["h"][-1])


def test_rows_a_killed_client_never_wrote_are_taken(tmp_path):
    out = tmp_path / "sw"
    grids = ["Ra=1,2"]
    S.sweep("fig6", grids, SHORT, out, workers=1, processes=False, progress=False, plots=False)
    rows = _rows(out / "results.csv")
    # as if the client died after the workers wrote row.json but before results.csv had them
    (out / "results.csv").write_text("id\n")
    for r in rows:
        p = out / r["run_dir"] / "row.json"
        p.write_text(p.read_text())      # newer than results.csv
    msgs = []
    res = S.sweep("fig6", grids, SHORT, out, workers=1, processes=False, progress=False,
                  plots=False, log=msgs.append)
    assert "2 done, 0 to run" in msgs and res.n_run == 0
    assert [r["id"] for r in _rows(out / "results.csv")] == [r["id"] for r in rows]


def test_peaks():
    x = np.linspace(0, 1, 201)
    h = 1 + 0.1 * np.cos(6 * np.pi * x)          # maxima at x = 1/3, 2/3 inside, ends excluded
    assert S.count_peaks(h) == 2
    assert S.count_peaks(h + 0.001 * np.sin(80 * np.pi * x)) == 2   # ripples below 5 % of the range
    assert S.count_peaks(np.ones(10)) == 0


def test_scheduler_address(tmp_path):
    """--scheduler ADDRESS: a cluster started apart (here a LocalCluster in this process)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        out = tmp_path / "sw"
        res = S.sweep("fig6", ["Ra=1,2"], SHORT, out, scheduler=cluster.scheduler_address,
                      progress=False, plots=False)
        assert res.slots == 2 and res.n_run == 2
        assert [r["status"] for r in _rows(out / "results.csv")] == ["completed", "completed"]

"""Height table of a run so far (fullsim.tools.watch) from series of known values."""
import json

import numpy as np
import pytest

from fullsim.tools.watch import height_rows, main, read_run


def _series(n=101, dt=0.5, every_steps=120):
    """Rows every `every_steps` steps; centre = t (min), corner k = 10 k + t, so rows say their own time."""
    steps = np.arange(n) * every_steps
    t = steps * dt / 60.0
    rows = np.zeros((n, 9))
    rows[:, 0] = steps
    rows[:, 1] = t
    for k in range(4):
        rows[:, 2 + k] = 10 * k + t
    return rows


def test_rows_fall_on_the_requested_minutes_and_the_end():
    s = _series()                               # a row every minute, 0 .. 100 min
    rows = height_rows(s, dt=0.5, every=30)
    assert [r[0] for r in rows] == pytest.approx([30, 60, 90, 100])
    for r in rows:                              # centre and corners belong to that row's time
        assert r[1] == pytest.approx(r[0]) and r[5] == pytest.approx(30 + r[0])


def test_between_samples_the_next_sample_is_taken():
    s = _series(n=11, dt=1.0, every_steps=420)  # a row every 7 min, 0 .. 70
    rows = height_rows(s, dt=1.0, every=10)
    assert [r[0] for r in rows] == pytest.approx([14, 21, 35, 42, 56, 63, 70])


def test_dt_scales_the_time_axis():
    s = _series()
    assert height_rows(s, dt=1.0, every=50)[-1][0] == pytest.approx(2 * height_rows(s, dt=0.5, every=50)[-1][0])


def test_bad_interval_and_empty_series():
    with pytest.raises(ValueError, match="every"):
        height_rows(_series(), dt=0.5, every=0)
    assert height_rows(np.zeros((0, 9)), dt=0.5, every=10) == []


def test_run_directory_with_and_without_meta(tmp_path, capsys):
    s = _series()
    pos = np.array([[1.0, 1.0, 1.3], [2.0, 1.0, 7.5]])
    np.savez(tmp_path / "checkpoint.npz", **{"coupler0.series": s, "coupler0.positions": pos})
    with pytest.raises(FileNotFoundError, match="--scene"):
        read_run(tmp_path)                      # still going: no meta.json, no scene given
    (tmp_path / "meta.json").write_text(json.dumps({"config": {"domain": {"dt": 0.5}}}))
    dt, series, p = read_run(tmp_path)
    assert dt == 0.5 and series.shape == s.shape and np.array_equal(p, pos)
    main([str(tmp_path), "--every", "50"])
    out = capsys.readouterr().out
    assert "z = 1.30 .. 7.50 dx" in out
    assert "| 50.0 | 50.00 | 50.00 | 60.00 | 70.00 | 80.00 |" in out


def test_checkpoint_without_sheet_is_refused(tmp_path):
    np.savez(tmp_path / "checkpoint.npz", f=np.zeros(3))
    (tmp_path / "meta.json").write_text(json.dumps({"config": {"domain": {"dt": 0.5}}}))
    with pytest.raises(ValueError, match="no sheet"):
        read_run(tmp_path)

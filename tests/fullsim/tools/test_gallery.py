"""The gallery's shape numbers on analytic surfaces (dome, bowl, cylinder roll) and its CLI."""
import json

import numpy as np
import pytest

from fullsim.sheet import diagnostics as dg
from fullsim.tools import gallery

N, B0 = 16, 1.5


def _surface(kind, R=20.0, z0=2.0):
    i, j = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    x = (i.ravel() - (N - 1) / 2) * B0
    y = (j.ravel() - (N - 1) / 2) * B0
    if kind == "dome":
        z = z0 + np.sqrt(R * R - x * x - y * y) - R + (x.max() ** 2 + y.max() ** 2) / (2 * R)
    elif kind == "bowl":
        z = z0 - np.sqrt(R * R - x * x - y * y) + R
    elif kind == "roll":          # bent about the i axis: curved along j only
        z = z0 - np.sqrt(R * R - y * y) + R
    else:
        z = np.full_like(x, z0)
    return np.stack([x + 21.0, y + 21.0, z], 1)


def _write_run(d, pos, scene, wall_s=120.0):
    d.mkdir()
    np.savez(d / "snapshot_final.npz", time_s=600.0, time_step=1000, positions=pos,
             gaussian_curvature=dg.gaussian_curvature(pos, N, N), mean_curvature=dg.mean_curvature(pos, N, N))
    domain = {"dt": 0.0167, "dx": 1e-4, "shape": [42, 42, 17]}
    meta = {"scene": scene, "config": {"sheet": {"nodes": [N, N]}, "domain": domain},
            "timing": {"run_s": 100.0, "wall_total_s": wall_s}}
    (d / "meta.json").write_text(json.dumps(meta))
    return d


def test_shape_numbers_tell_dome_bowl_and_roll_apart(tmp_path):
    rows = {k: gallery.shape_numbers(gallery.load_run(_write_run(tmp_path / k, _surface(k), k)))
            for k in ("dome", "bowl", "roll", "flat")}
    R = 20.0
    assert rows["dome"]["centre"] > rows["dome"]["corners"] + 1.0
    assert rows["bowl"]["corners"] > rows["bowl"]["centre"] + 1.0
    # sphere of radius R: K = 1/R^2 at the centre for both; H changes sign (upward normal)
    for k in ("dome", "bowl"):
        assert rows[k]["K_centre"] == pytest.approx(1 / R ** 2, rel=2e-2)
    assert rows["dome"]["H_centre"] == pytest.approx(1 / R, rel=2e-2)
    assert rows["bowl"]["H_centre"] == pytest.approx(-1 / R, rel=2e-2)
    # the roll is curved along j only: its j-edges rise, its i-edges do not, K = 0
    roll = rows["roll"]
    assert roll["y_edges"] > roll["centre"] + 1.0 and abs(roll["x_edges"] - roll["centre"]) < 1e-12
    assert abs(roll["K_centre"]) < 1e-12 and roll["H_centre"] == pytest.approx(-1 / (2 * R), rel=2e-2)
    assert rows["flat"]["z_range"] == 0.0 and rows["flat"]["span_x"] == pytest.approx((N - 1) * B0)
    assert rows["dome"]["wall_min"] == pytest.approx(2.0)


def test_cli_writes_pictures_and_table(tmp_path):
    dirs = [str(_write_run(tmp_path / k, _surface(k), k)) for k in ("dome", "bowl")]
    assert gallery.main(dirs + ["--out", str(tmp_path / "g")]) == 0
    assert (tmp_path / "g" / "gallery.png").stat().st_size > 1000
    assert (tmp_path / "g" / "profiles.png").stat().st_size > 1000
    table = (tmp_path / "g" / "shapes.md").read_text().splitlines()
    assert len(table) == 4 and table[2].startswith("| dome |")
    with pytest.raises(SystemExit):
        gallery.main([str(tmp_path / "missing"), "--out", str(tmp_path / "g")])
    with pytest.raises(SystemExit):
        gallery.main(dirs + ["--out", str(tmp_path / "g"), "--at", "-1"])


def test_at_picks_the_nearest_snapshot(tmp_path):
    d = _write_run(tmp_path / "r", _surface("flat"), "flat")
    for minutes, kind in ((30, "dome"), (60, "bowl")):
        pos = _surface(kind)
        np.savez(d / f"snapshot_{minutes:08.2f}min.npz", time_s=60.0 * minutes, time_step=minutes, positions=pos,
                 gaussian_curvature=dg.gaussian_curvature(pos, N, N), mean_curvature=dg.mean_curvature(pos, N, N))
    assert gallery.shape_numbers(gallery.load_run(d, 40))["time_min"] == 30
    row = gallery.shape_numbers(gallery.load_run(d, 50))
    assert row["time_min"] == 60 and row["corners"] > row["centre"]
    assert gallery.shape_numbers(gallery.load_run(d))["z_range"] == 0.0

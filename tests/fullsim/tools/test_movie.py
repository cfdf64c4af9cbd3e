"""The movie: one frame per snapshot, sorted by time, fixed axes; read back as H.264 and as GIF."""
import json

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from fullsim.sheet import diagnostics as dg
from fullsim.tools import movie

N, B0, DT = 8, 1.5, 0.0167


def _dome(a):
    i, j = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    x, y = (i.ravel() - (N - 1) / 2) * B0, (j.ravel() - (N - 1) / 2) * B0
    return np.stack([x + 12.0, y + 12.0, 1.3 + a * (1.0 - (x * x + y * y) / 60.0) + a], 1)


def _write_run(d, n=12):
    """n snapshots of a dome rising; written in shuffled order, the last repeated as snapshot_final."""
    d.mkdir()
    steps = [600 * (k + 1) for k in range(n)]
    for k in np.random.default_rng(1).permutation(n):
        pos = _dome(0.3 * k)
        snap = dict(time_s=steps[k] * DT, time_step=steps[k], positions=pos,
                    gaussian_curvature=dg.gaussian_curvature(pos, N, N), mean_curvature=dg.mean_curvature(pos, N, N))
        np.savez(d / f"snapshot_{steps[k] * DT / 60:08.2f}min.npz", **snap)
        if k == n - 1:
            np.savez(d / "snapshot_final.npz", **snap)
    meta = {"units": {"dx": 1e-4, "dt": DT, "rho0": 1000.0}, "config": {"sheet": {"nodes": [N, N]}},
            "sheet": {"nodes": [N, N], "patches": []}, "lattice": {"species": {}}}
    (d / "meta.json").write_text(json.dumps(meta))
    return d, steps


def test_snapshots_sorted_by_time_and_axes_fixed(tmp_path):
    d, steps = _write_run(tmp_path / "run")
    snaps = movie.load_snapshots(d)
    assert [s["time_step"] for s in snaps] == steps              # 12 frames, the final one not twice
    lim = movie.frame_limits(snaps)
    P = np.stack([s["positions"] for s in snaps])
    for q, ax in enumerate("xyz"):
        assert lim[ax][0] <= P[..., q].min() and P[..., q].max() <= lim[ax][1]
    assert lim["z"][0] == 0.0


def test_the_reactant_has_one_colour_range_over_the_frames():
    secs = [None, {"species": np.array(["PNP", "H2O2"]), "y_mid_conc": np.array([[[0.0]], [[93.0]]]),
                   "x_mid_conc": np.array([[[9.0]], [[91.5]]])},
            {"species": np.array(["H2O2"]), "y_mid_conc": np.array([[[94.0]]]), "x_mid_conc": np.array([[[92.0]]])}]
    assert movie._conc_range(secs) == (91.5, 94.0)
    assert movie._conc_range([None, None]) is None


def test_frames_in_the_box_draw_the_recorded_flow(tmp_path):
    d, steps = _write_run(tmp_path / "run", n=2)
    snaps = movie.load_snapshots(d)
    nx, ny, nz = 24, 24, 10
    rng = np.random.default_rng(0)
    secs = [{"shape": np.array([nx, ny, nz]), "y_mid_velocity": 1e-6 * rng.standard_normal((3, nx, nz)),
             "x_mid_velocity": 1e-6 * rng.standard_normal((3, ny, nz)), "species": np.array(["H2O2"]),
             "y_mid_conc": rng.uniform(90, 94, (1, nx, nz)), "x_mid_conc": rng.uniform(90, 94, (1, ny, nz))}
            for _ in snaps]
    plain = movie.render_frames(snaps, (N, N), 1e-4, (nx, ny, nz))
    flow = movie.render_frames(snaps, (N, N), 1e-4, (nx, ny, nz), secs)
    assert len(flow) == 2 and flow[0].shape == (480, 640, 3)
    assert all(np.abs(a.astype(int) - b).sum() > 0 for a, b in zip(plain, flow))


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_movie_has_one_frame_per_snapshot(tmp_path, suffix):
    d, steps = _write_run(tmp_path / "run")
    out = tmp_path / f"m{suffix}"
    assert movie.main([str(d), "--out", str(out), "--fps", "6"]) == 0
    if suffix == ".mp4":
        n, secs = imageio_ffmpeg.count_frames_and_secs(str(out))
        assert n == 12 and secs == pytest.approx(2.0)
        reader = imageio_ffmpeg.read_frames(str(out))
        info = next(reader)
        assert info["codec"] == "h264" and tuple(info["size"]) == (640, 480)
        frames = [np.frombuffer(f, np.uint8).reshape(480, 640, 3) for f in reader]
    else:
        frames = iio.imread(out, index=None)
        assert frames.shape == (12, 480, 640, 3)
    assert len(frames) == 12
    # the sheet rises: every frame differs from the one before (the title's time too)
    assert all(np.abs(frames[k].astype(int) - frames[k - 1]).sum() > 0 for k in range(1, 12))


def test_cli_refuses_other_formats(tmp_path):
    d, _ = _write_run(tmp_path / "run", n=2)
    with pytest.raises(SystemExit):
        movie.main([str(d), "--out", str(tmp_path / "m.avi")])

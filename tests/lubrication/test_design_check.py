"""The plate design's 3D check: the 3D sheet read as the plate's h~, the rms against the target and the
re-aimed target of output space mapping."""
import numpy as np
import pytest

from lubrication.design_check import check_3d, rms_rel
from lubrication.plate_shape import _sheet_nodes, node_positions, plate_h_from_nodes


class _Sol:
    def __init__(self, x, y, h):
        self.x, self.y, self.h = x, y, h[None]


def _cells(n=18):
    xs, ys, nx, *_ = _sheet_nodes("fig2b")
    x = np.linspace(xs[0], xs[-1], n + 2)[1:-1] / nx
    y = np.linspace(ys[0], ys[-1], n + 2)[1:-1] / nx
    return x, y


def test_nodes_to_plate_cells_recover_a_linear_field_and_a_smooth_one_to_second_order():
    """node_positions (plate -> nodes) then plate_h_from_nodes (nodes -> plate): bilinear both ways, so a
    linear h~ comes back to round-off, and a smooth dome's error falls as the node spacing squared."""
    x, y = _cells()
    X, Y = np.meshgrid(x, y, indexing="ij")
    lin = 1.0 + 0.7 * (X - x.mean()) - 0.4 * (Y - y.mean())
    pos, *_ = node_positions(_Sol(x, y, lin), "fig2b")
    np.testing.assert_allclose(plate_h_from_nodes(pos, "fig2b", x, y), lin, rtol=0, atol=1e-12)
    xs, ys, nx, h0_dx, nodes, _ = _sheet_nodes("fig2b")
    errs = []
    for k in (1, 2):       # the same dome sampled on the nodes directly, the node grid refined by 2
        xi = np.linspace(xs[0], xs[-1], (len(xs) - 1) * k + 1) / nx
        yi = np.linspace(ys[0], ys[-1], (len(ys) - 1) * k + 1) / nx
        Xi, Yi = np.meshgrid(xi, yi, indexing="ij")
        dome = 1.0 + 0.5 * np.cos(np.pi * (Xi - 0.5) / 0.7) * np.cos(np.pi * (Yi - 0.5) / 0.7)
        from scipy.interpolate import RegularGridInterpolator
        f = RegularGridInterpolator((xi, yi), dome)
        exact = 1.0 + 0.5 * np.cos(np.pi * (X - 0.5) / 0.7) * np.cos(np.pi * (Y - 0.5) / 0.7)
        errs.append(np.abs(f(np.stack([X.ravel(), Y.ravel()], 1)).reshape(X.shape) - exact).max())
        if k == 1:
            p = np.stack([Xi.ravel() * nx, Yi.ravel() * nx, dome.ravel() * h0_dx], axis=1)
            np.testing.assert_allclose(plate_h_from_nodes(p, "fig2b", x, y), f(np.stack([X.ravel(), Y.ravel()], 1))
                                       .reshape(X.shape), rtol=0, atol=1e-12)
    assert 3.0 < errs[0] / errs[1] < 5.0          # second order


def test_wrong_node_count_refused():
    x, y = _cells()
    with pytest.raises(ValueError, match="256 nodes"):
        plate_h_from_nodes(np.zeros((100, 3)), "fig2b", x, y)


def _design_dir(tmp_path, c, t, x, y):
    d = tmp_path / "design"
    d.mkdir()
    np.savez(d / "design.npz", x=x, y=y, h=c, target=t, layout="fig2b", t_end_minutes=390.0, ceiling=4.1667)
    return d


def test_check_3d_gives_the_rms_and_the_space_mapped_target(tmp_path):
    """A 3D sheet f = c + d (a known mismatch d on top of the plate's c): rms_3d is |f - t|'s, and the next
    target is t - d exactly (both fields linear, so the node round trip is exact)."""
    x, y = _cells()
    X, Y = np.meshgrid(x, y, indexing="ij")
    t = 1.0 + 0.3 * (X - x.min()) + 0.1 * (Y - y.min())
    c = 1.0 + 0.1 * (X - x.min())
    dmis = 0.05 + 0.2 * (Y - y.min())
    f = c + dmis
    pos, *_ = node_positions(_Sol(x, y, f), "fig2b")
    run = tmp_path / "run3d"
    run.mkdir()
    np.savez(run / "snapshot_00390.00min.npz", positions=pos)
    d = _design_dir(tmp_path, c, t, x, y)
    r = check_3d(d, run)
    assert r["rms_3d"] == pytest.approx(rms_rel(f, t), rel=1e-10)
    assert r["rms_plate"] == pytest.approx(rms_rel(c, t), rel=1e-12)
    nxt = np.load(d / "target-next.npz")["h"]
    np.testing.assert_allclose(nxt, t - dmis, rtol=0, atol=1e-12)
    assert (d / "check-3d.png").stat().st_size > 0
    # a later round: the user's target given, the design aimed elsewhere
    np.savez(tmp_path / "user.npz", h=t + 0.01)
    r2 = check_3d(d, run, tmp_path / "user.npz")
    np.testing.assert_allclose(np.load(d / "target-next.npz")["h"], t + 0.01 - dmis, rtol=0, atol=1e-12)
    assert r2["rms_plate_to_aim"] == pytest.approx(rms_rel(c, t), rel=1e-12)


def test_check_3d_refuses_a_run_without_the_designs_time_and_a_missing_design(tmp_path):
    x, y = _cells()
    X, _ = np.meshgrid(x, y, indexing="ij")
    d = _design_dir(tmp_path, 1.0 + 0 * X, 1.0 + 0.2 * X, x, y)
    run = tmp_path / "run3d"
    run.mkdir()
    np.savez(run / "snapshot_00330.00min.npz", positions=np.zeros((256, 3)))
    with pytest.raises(ValueError, match="no snapshot at the design's 390 min"):
        check_3d(d, run)
    with pytest.raises(ValueError, match="design.npz is missing"):
        check_3d(tmp_path / "elsewhere", run)

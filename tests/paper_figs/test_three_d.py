"""Figs 1-4 drawing: one curvature scale per figure, Fig 4's side views at a stated z exaggeration."""
import numpy as np
import pytest

from fullsim.sheet.diagnostics import gaussian_curvature
from paper_figs import three_d


def _snap(amplitude, nodes=(16, 16), spacing=1.5, rest=3.0):
    """A Gaussian dome of `amplitude` dx on the node grid (lattice units)."""
    n_i, n_j = nodes
    i, j = np.meshgrid(np.arange(n_i), np.arange(n_j), indexing="ij")
    x, y = 6.0 + spacing * i, 6.0 + spacing * j
    z = rest + amplitude * np.exp(-((x - x.mean()) ** 2 + (y - y.mean()) ** 2) / 50.0)
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    return {"positions": pos, "gaussian_curvature": gaussian_curvature(pos, n_i, n_j), "nodes": nodes,
            "time_s": 60.0}


def test_one_curvature_scale_keeps_the_flatter_panel_pale():
    low, high = _snap(0.3), _snap(3.0)
    scale = three_d.curvature_scale([low, high])
    k_low = np.abs(three_d._node_K(low, scale)).max()
    k_high = np.abs(three_d._node_K(high, scale)).max()
    assert k_high == pytest.approx(1.0)
    # K of a shallow Gaussian grows as amplitude^2: a tenth of the height is about a hundredth of K
    assert 0.003 < k_low < 0.03


def test_a_figure_of_flat_sheets_is_scaled_by_the_cap_of_the_sheets_size():
    # 16 nodes 1.5 dx apart: L = 22.5 dx; a cap of radius L / 2 has K = (2 / 22.5)^2
    low = _snap(0.3)
    assert three_d.sheet_length(low) == pytest.approx(22.5, rel=1e-3)   # along the 0.3 dx dome: longer
    scale = three_d.curvature_scale([low])
    assert scale == pytest.approx((2 / three_d.sheet_length(low)) ** 2)
    assert np.abs(three_d._node_K(low, scale)).max() < 0.2
    assert three_d.curvature_scale([_snap(0.0)]) == pytest.approx((2 / 22.5) ** 2)


@pytest.mark.parametrize("amp, expect", [(0.2, 5), (4.0, 2), (20.0, 1)])
def test_z_exaggeration_is_the_largest_nice_factor_that_fits(amp, expect):
    # a strip 100 dx long, 3 dx over the floor: 0.3 x 100 / (3 + amp) = 9.4, 4.3, 1.3
    n_i, n_j = 60, 6
    s = _snap(amp, nodes=(n_i, n_j), spacing=100.0 / (n_i - 1))
    f = three_d.z_exaggeration([s])
    assert f == expect
    top, span = s["positions"][:, 2].max(), np.ptp(s["positions"][:, 0])
    assert f in three_d.NICE_FACTORS and f * top <= 0.3 * span
    bigger = [g for g in three_d.NICE_FACTORS if g > f]
    assert not bigger or bigger[0] * top > 0.3 * span
    assert three_d.z_exaggeration([_snap(amp, nodes=(n_i, n_j), spacing=100.0 / (n_i - 1)), _snap(30.0)]) <= f


def test_side_view_draws_every_row_at_its_true_heights_with_the_aspect_stated():
    from matplotlib.figure import Figure

    s = _snap(2.0, nodes=(30, 5), spacing=3.0)
    ax = Figure().add_subplot()
    three_d._draw_side(ax, s, dx_mm=0.1, exaggeration=5, title="(b) test")
    assert ax.get_aspect() == 5.0
    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 30]
    assert len(lines) == 5 + 1                       # every row, and the middle row again
    z = s["positions"][:, 2].reshape(30, 5) * 0.1
    for j, ln in enumerate(lines[:5]):
        np.testing.assert_allclose(ln.get_ydata(), z[:, j])
    assert "5 x" in ax.get_title()

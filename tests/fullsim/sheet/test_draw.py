"""The sheet's panels: one curvature scale per figure, side views at a stated z exaggeration, the
flow and the reactant on the mid-planes."""
import numpy as np
import pytest

from fullsim.sheet import draw
from fullsim.sheet.diagnostics import gaussian_curvature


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
    scale = draw.curvature_scale([low, high])
    k_low = np.abs(draw.node_K(low, scale)).max()
    k_high = np.abs(draw.node_K(high, scale)).max()
    assert k_high == pytest.approx(1.0)
    # K of a shallow Gaussian grows as amplitude^2: a tenth of the height is about a hundredth of K
    assert 0.003 < k_low < 0.03


def test_a_figure_of_flat_sheets_is_scaled_by_the_cap_of_the_sheets_size():
    # 16 nodes 1.5 dx apart: L = 22.5 dx; a cap of radius L / 2 has K = (2 / 22.5)^2
    low = _snap(0.3)
    assert draw.sheet_length(low) == pytest.approx(22.5, rel=1e-3)   # along the 0.3 dx dome: longer
    scale = draw.curvature_scale([low])
    assert scale == pytest.approx((2 / draw.sheet_length(low)) ** 2)
    assert np.abs(draw.node_K(low, scale)).max() < 0.2
    assert draw.curvature_scale([_snap(0.0)]) == pytest.approx((2 / 22.5) ** 2)


@pytest.mark.parametrize("amp, expect", [(0.2, 5), (4.0, 2), (20.0, 1)])
def test_z_exaggeration_is_the_largest_nice_factor_that_fits(amp, expect):
    # a strip 100 dx long, 3 dx over the floor: 0.3 x 100 / (3 + amp) = 9.4, 4.3, 1.3
    n_i, n_j = 60, 6
    s = _snap(amp, nodes=(n_i, n_j), spacing=100.0 / (n_i - 1))
    f = draw.z_exaggeration([s])
    assert f == expect
    top, span = s["positions"][:, 2].max(), np.ptp(s["positions"][:, 0])
    assert f in draw.NICE_FACTORS and f * top <= 0.3 * span
    bigger = [g for g in draw.NICE_FACTORS if g > f]
    assert not bigger or bigger[0] * top > 0.3 * span
    assert draw.z_exaggeration([_snap(amp, nodes=(n_i, n_j), spacing=100.0 / (n_i - 1)), _snap(30.0)]) <= f


def test_side_view_draws_every_row_at_its_true_heights_with_the_aspect_stated():
    from matplotlib.figure import Figure

    s = _snap(2.0, nodes=(30, 5), spacing=3.0)
    ax = Figure().add_subplot()
    draw.draw_side(ax, s, dx_mm=0.1, exaggeration=5, title="(b) test")
    assert ax.get_aspect() == 5.0
    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 30]
    assert len(lines) == 5 + 1                       # every row, and the middle row again
    z = s["positions"][:, 2].reshape(30, 5) * 0.1
    for j, ln in enumerate(lines[:5]):
        np.testing.assert_allclose(ln.get_ydata(), z[:, j])
    assert "5 x" in ax.get_title()


def test_the_reactant_is_the_substrate_of_an_enzyme():
    assert draw.reactant(["T", "PNP", "PNPP"]) == 2
    assert draw.reactant(np.array(["H2O2"])) == 0
    assert draw.reactant(["NH4HCO3", "urea"]) == 1
    assert draw.reactant(["PNP", "NaH2PO4"]) is None


def _sections(nx=8, ny=6, nz=4):
    rng = np.random.default_rng(3)
    uy = 1e-7 * rng.standard_normal((3, nx, nz))
    ux = 1e-7 * rng.standard_normal((3, ny, nz))
    uy[1] = 1e-5                        # out of the y-plane: neither drawn nor counted in the speed
    ux[0] = 1e-5
    uy[0, 2, 2], uy[2, 2, 2] = 3e-6, 4e-6     # the largest in-plane speed, 5 um/s, on an arrow cell
    C = np.linspace(90.0, 94.0, nx * nz).reshape(nx, nz)
    return {"shape": np.array([nx, ny, nz]), "y_mid_velocity": uy.astype(np.float32),
            "x_mid_velocity": ux.astype(np.float32), "species": np.array(["PNP", "H2O2"]),
            "y_mid_conc": np.stack([0 * C, C]).astype(np.float32),
            "x_mid_conc": np.stack([np.zeros((ny, nz)), np.full((ny, nz), 92.0)]).astype(np.float32)}


def test_sections_draw_the_in_plane_flow_on_the_back_walls():
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    sec = _sections()
    ax = Figure().add_subplot(projection="3d")
    out = draw.draw_sections(ax, sec, dx_mm=0.1)
    assert out["speed_um_s"] == pytest.approx(5.0, rel=1e-6)
    assert out["species"] == "H2O2"
    assert out["mappable"].norm.vmin == pytest.approx(90.0) and out["mappable"].norm.vmax == pytest.approx(94.0)
    quivers = [c for c in ax.collections if isinstance(c, Line3DCollection)]
    assert len(quivers) == 2
    y_wall, x_wall = (np.array(q._segments3d) for q in quivers)   # (arrows x 3 segments, 2 ends, xyz)
    assert np.allclose(y_wall[..., 1], 0.6) and np.allclose(x_wall[..., 0], 0.0)  # on y = L_y and x = 0
    # the shaft of the arrow at cell (2, 2) of the y-plane: from its centre along (u_x, u_z), 3 cells long
    shafts = y_wall[: len(y_wall) // 3]
    tails = np.array([seg[np.argmin(np.hypot(seg[:, 0] - 0.25, seg[:, 2] - 0.25))] for seg in shafts])
    k = int(np.argmin(np.hypot(tails[:, 0] - 0.25, tails[:, 2] - 0.25)))
    d = shafts[k, 1] - shafts[k, 0]
    d = d if np.dot(d, [3, 0, 4]) > 0 else -d
    assert np.allclose(d / np.linalg.norm(d), [0.6, 0.0, 0.8], atol=1e-6)
    assert np.linalg.norm(d) == pytest.approx(3 * 0.1, rel=1e-5)


def test_a_panel_draws_the_sheet_in_its_chamber():
    from matplotlib.figure import Figure

    s = _snap(2.0)
    ax = Figure().add_subplot(projection="3d")
    m, flow, stretch = draw.draw_panel(ax, s, dx_mm=0.1, kscale=draw.curvature_scale([s]), box_cells=(40, 40, 15))
    assert flow is None and stretch == 1.0
    assert ax.get_xlim() == pytest.approx((0, 4.0)) and ax.get_zlim() == pytest.approx((0, 1.5))
    assert np.allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], [1, 1, 15 / 40])


def test_a_strips_box_is_stretched_in_y_and_z_and_says_by_how_much():
    from matplotlib.figure import Figure

    assert draw.box_stretch((40, 40, 15)) == 1.0 and draw.box_stretch((100, 15, 15)) == 3.0
    assert draw.box_stretch((45, 15, 15)) == 1.5
    s = _snap(1.0, nodes=(30, 5), spacing=3.0)
    ax = Figure().add_subplot(projection="3d")
    _, _, k = draw.draw_panel(ax, s, dx_mm=0.1, kscale=draw.curvature_scale([s]), box_cells=(100, 15, 15))
    a = ax.get_box_aspect()
    assert k == 3.0 and np.allclose(a / a[0], [1.0, 3 * 0.15, 3 * 0.15])

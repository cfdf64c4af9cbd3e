"""Extraction of the comparison quantities from synthetic 3D data with a known answer."""
import numpy as np
import pytest

from validation import extract
from validation.extract import depth_averaged_depletion, interpolate_in_y, sheet_midline_profile


def _field(nx=24, ny=10, nz=7, c_ini=55.6, C0=40.0):
    """c = c_ini - C0 [f(x) + g(x) (z/H - 1/2)] + a (y - y_mid): depth average over the cell
    centres removes the z term exactly, linear interpolation in y removes the y term exactly."""
    i, j, k = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5, np.arange(nz) + 0.5, indexing="ij")
    x = i / nx
    f = 1e-3 * np.exp(-((x - 0.4) / 0.1) ** 2)
    g = 5e-4 * np.sin(2 * np.pi * x)
    c = c_ini - C0 * (f + g * (k / nz - 0.5)) + 0.3 * (j - 0.5 * ny)
    return c, (np.arange(nx) + 0.5) / nx, 1e-3 * np.exp(-(((np.arange(nx) + 0.5) / nx - 0.4) / 0.1) ** 2)


@pytest.mark.parametrize("ny", [10, 11])
def test_depth_averaged_depletion_known_profile(ny):
    c, x_exp, f_exp = _field(ny=ny)
    x, ct = depth_averaged_depletion(c, 55.6, 40.0)
    np.testing.assert_allclose(x, x_exp, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ct, f_exp, rtol=0, atol=1e-12)


def test_depletion_uses_c_ini_and_C0():
    c = np.full((8, 4, 3), 50.0)
    _, ct = depth_averaged_depletion(c, 55.0, 10.0)
    np.testing.assert_allclose(ct, 0.5)


def test_depletion_off_midplane_is_not_the_midplane_value():
    c, _, f_exp = _field()
    _, ct = depth_averaged_depletion(c, 55.6, 40.0, y_mid=2.0)
    assert np.abs(ct - f_exp).max() > 1e-3   # the y gradient shows up: the y_mid argument matters


def test_interpolate_in_y_linear_exact_and_range():
    nx, ny, nz = 3, 6, 2
    j = np.arange(ny) + 0.5
    field = np.broadcast_to((2.0 * j + 1.0)[None, :, None], (nx, ny, nz)).copy()
    for y in (0.5, 1.7, 3.0, ny - 0.5):
        np.testing.assert_allclose(interpolate_in_y(field, y), 2.0 * y + 1.0, atol=1e-13)
    with pytest.raises(ValueError, match="y_mid"):
        interpolate_in_y(field, 0.2)


@pytest.mark.parametrize("bad, match", [
    (dict(conc=np.zeros((4, 4))), "conc"),
    (dict(C0=0.0), "C0"),
    (dict(C0=-1.0), "C0"),
    (dict(c_ini=np.nan), "c_ini"),
])
def test_depletion_refuses_bad_input(bad, match):
    args = dict(conc=np.ones((4, 4, 3)), c_ini=1.0, C0=1.0)
    args.update(bad)
    with pytest.raises(ValueError, match=match):
        depth_averaged_depletion(**args)


def _sheet(n_i=16, n_j=6, b0=1.5, h0=1.56, amp=0.05, tilt=0.01, x0=10.0, y0=12.0):
    """Nodes on z = h0 (1 + amp cos(2 pi s)) + tilt (y - y_mid), s the node index along x / (n_i - 1)."""
    i, j = np.meshgrid(np.arange(n_i), np.arange(n_j), indexing="ij")
    x = x0 + b0 * i
    y = y0 + b0 * j
    y_mid = y0 + 0.5 * b0 * (n_j - 1)
    s = i / (n_i - 1)
    z = h0 * (1.0 + amp * np.cos(2 * np.pi * s)) + tilt * (y - y_mid)
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    expect = 1.0 + amp * np.cos(2 * np.pi * np.arange(n_i) / (n_i - 1))
    return pos, y_mid, x[:, 0], expect


@pytest.mark.parametrize("n_j", [6, 7, 8])
def test_sheet_midline_profile_known_surface(n_j):
    pos, y_mid, x, expect = _sheet(n_j=n_j)
    L = 42.0
    xs, hs = sheet_midline_profile(pos, (16, n_j), 1.56, L, y_mid)
    np.testing.assert_allclose(xs, x / L, atol=1e-14)
    np.testing.assert_allclose(hs, expect, atol=1e-13)


@pytest.mark.parametrize("kw, match", [
    (dict(nodes=(15, 6)), "positions"),
    (dict(h0=0.0), "h0"),
    (dict(length=-1.0), "length"),
    (dict(y_mid=100.0), "y_mid"),
])
def test_sheet_profile_refuses_bad_input(kw, match):
    pos, y_mid, _, _ = _sheet()
    args = dict(positions=pos, nodes=(16, 6), h0=1.56, length=42.0, y_mid=y_mid)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        sheet_midline_profile(**args)


def test_flow_plane_interpolates_linear_fields_exactly_and_scales_to_si():
    nx, ny, nz = 6, 5, 4
    i, j, k = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5, np.arange(nz) + 0.5, indexing="ij")
    u = np.stack([i + 2 * j, 0 * i, k - j])            # lattice units, linear in y
    conc = 10.0 - 0.1 * j * k
    y = 2.3
    f = extract.flow_plane(u, conc, 10.0, y, velocity_scale=3.0)
    ii, kk = np.meshgrid(np.arange(nx) + 0.5, np.arange(nz) + 0.5, indexing="ij")
    assert np.allclose(f["ux"], 3.0 * (ii + 2 * y)) and np.allclose(f["uz"], 3.0 * (kk - y))
    assert np.allclose(f["depletion"], 0.1 * y * kk)
    assert np.allclose(f["x"], (np.arange(nx) + 0.5) / nx) and np.allclose(f["z"], (np.arange(nz) + 0.5) / nz)
    with pytest.raises(ValueError, match="u has shape"):
        extract.flow_plane(u[:2], conc, 10.0, y, 1.0)

import numpy as np
import pytest

from fullsim.sheet import diagnostics as dg


def _grid(n, h):
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = (i.ravel() - (n - 1) / 2) * h
    y = (j.ravel() - (n - 1) / 2) * h
    return x, y


def _cap(n, h, R):
    x, y = _grid(n, h)
    return np.stack([x, y, np.sqrt(R * R - x * x - y * y)], 1)


def test_flat_sheet_has_zero_curvature():
    x, y = _grid(7, 1.5)
    pos = np.stack([x, y, np.full_like(x, 2.0)], 1)
    assert np.max(np.abs(dg.gaussian_curvature(pos, 7, 7))) < 1e-13
    assert np.max(np.abs(dg.mean_curvature(pos, 7, 7))) < 1e-13
    assert abs(dg.mixed_areas(pos, dg.triangles(7, 7)).sum() - (6 * 1.5) ** 2) < 1e-12


def test_sphere_cap_converges():
    R = 1.0
    errK, errH = [], []
    for n in (9, 17, 33):
        h = 0.4 / (n - 1)           # same patch of the sphere, refined
        pos = _cap(n, h, R)
        c = (n // 2) * n + n // 2
        errK.append(abs(dg.gaussian_curvature(pos, n, n)[c] - 1 / R ** 2))
        errH.append(abs(dg.mean_curvature(pos, n, n)[c] - 1 / R))   # dome: H > 0
    oK = np.log2(errK[0] / errK[1]), np.log2(errK[1] / errK[2])
    oH = np.log2(errH[0] / errH[1]), np.log2(errH[1] / errH[2])
    assert errK[-1] < 1e-3 and errH[-1] < 1e-3, (errK, errH)
    assert min(oK) > 1.8 and min(oH) > 1.8, (oK, oH)


def test_bowl_has_negative_mean_positive_gaussian():
    pos = _cap(9, 0.05, 1.0)
    pos[:, 2] *= -1.0
    c = 4 * 9 + 4
    assert dg.mean_curvature(pos, 9, 9)[c] < -0.9
    assert dg.gaussian_curvature(pos, 9, 9)[c] > 0.9


def test_cylinder():
    errs = []
    R = 2.0
    for n in (9, 17, 33):
        h = 1.0 / (n - 1)
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        phi = (i.ravel() - n // 2) * h / R
        pos = np.stack([R * np.sin(phi), h * j.ravel(), R * np.cos(phi)], 1)
        K = dg.gaussian_curvature(pos, n, n)
        interior = ~dg.boundary_mask(n, n)
        assert np.max(np.abs(K[interior])) < 1e-10  # developable, flat quads
        H = dg.mean_curvature(pos, n, n)
        errs.append(np.max(np.abs(H[interior] - 1 / (2 * R))))
    # rectangular flat quads inscribed in the cylinder: the cotangent Laplacian
    # reproduces 1/(2R) to round-off at every resolution
    assert max(errs) < 1e-11, errs


def test_heights():
    x, y = _grid(4, 1.0)
    pos = np.stack([x, y, np.arange(16.0)], 1)
    centre, corners = dg.heights(pos, 4, 4)
    assert centre == np.mean([5, 6, 9, 10])
    assert list(corners) == [0, 12, 15, 3]


def test_bond_strain_of_a_uniformly_compressed_and_a_bent_sheet():
    n, b0 = 9, 1.5
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    flat = np.stack([i * b0, j * b0, np.zeros_like(i, float)], -1).reshape(-1, 3)
    lo, mean, hi = dg.bond_strain(0.98 * flat, n, n, b0)
    assert lo == pytest.approx(-0.02) and mean == pytest.approx(-0.02) and hi == pytest.approx(-0.02)
    # rows wrapped on a cylinder of radius R with chord b0: row bonds unstrained, columns straight
    R = 5.0
    th = i * 2 * np.arcsin(b0 / (2 * R))
    cyl = np.stack([R * np.sin(th), j * b0, R * (1 - np.cos(th))], -1).reshape(-1, 3)
    assert max(abs(v) for v in dg.bond_strain(cyl, n, n, b0)) < 1e-12
    # one row pulled out by 10 %: the largest strain is +0.1, the smallest 0
    st = flat.copy().reshape(n, n, 3)
    st[-1, :, 0] += 0.1 * b0
    lo, _, hi = dg.bond_strain(st.reshape(-1, 3), n, n, b0)
    assert hi == pytest.approx(0.1) and lo == pytest.approx(0.0, abs=1e-12)

"""Curvatures, energies and heights of the sheet (paper: Fig 1e,f; ESI, ref. 44).

The node surface is triangulated by splitting every square (i, j)-(i+1, j+1) along
its (i, j)-(i+1, j+1) diagonal.  At every node (Meyer, Desbrun, Schroeder & Barr
2003, the paper's ref. 44 "model of discretized surfaces"):

* Gaussian curvature by the angle deficit, K = (2 pi - sum of triangle angles) / A,
  with pi instead of 2 pi on the sheet's edge (pi/2 at its corners) (there the deficit also holds the
  geodesic curvature of the edge, so edge values are only indicative);
* mean curvature from the cotangent Laplacian of the position,
  Delta x = 1/(2A) sum_j (cot a_ij + cot b_ij)(x_j - x_i) = -2 H n, so H > 0 where the
  sheet bulges upward (a dome seen from above), n the upward normal; on the edge the
  formula does not apply and H is copied from the nearest interior node inwards;
* A is Meyer's mixed (Voronoi where no angle is obtuse) area.

Plain numpy: diagnostics run only at snapshot times.
"""
import numpy as np


def triangles(n_i, n_j):
    """(t, 3) vertex indices, counter-clockwise seen from +z in the flat state."""
    idx = np.arange(n_i * n_j).reshape(n_i, n_j)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _angles_and_cots(pos, tri):
    p = pos[tri]                               # (t, 3 vertices, 3)
    ang = np.empty(tri.shape)
    cot = np.empty(tri.shape)
    for v in range(3):
        e1 = p[:, (v + 1) % 3] - p[:, v]
        e2 = p[:, (v + 2) % 3] - p[:, v]
        cr = np.linalg.norm(np.cross(e1, e2), axis=1)
        dt = (e1 * e2).sum(1)
        ang[:, v] = np.arctan2(cr, dt)
        cot[:, v] = dt / cr
    return p, ang, cot


def mixed_areas(pos, tri):
    """Meyer's mixed area per node."""
    p, ang, cot = _angles_and_cots(pos, tri)
    area_t = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    A = np.zeros(len(pos))
    obtuse = ang > 0.5 * np.pi
    for v in range(3):
        vn, vp = (v + 1) % 3, (v + 2) % 3
        # Voronoi part: |e_vn|^2 cot(angle at vp) + |e_vp|^2 cot(angle at vn), over 8
        l_n = ((p[:, vn] - p[:, v]) ** 2).sum(1)
        l_p = ((p[:, vp] - p[:, v]) ** 2).sum(1)
        vor = (l_n * cot[:, vp] + l_p * cot[:, vn]) / 8.0
        any_obt = obtuse.any(1)
        a = np.where(~any_obt, vor, np.where(obtuse[:, v], area_t / 2.0, area_t / 4.0))
        np.add.at(A, tri[:, v], a)
    return A


def boundary_mask(n_i, n_j):
    m = np.zeros((n_i, n_j), bool)
    m[0, :] = m[-1, :] = m[:, 0] = m[:, -1] = True
    return m.ravel()


def gaussian_curvature(pos, n_i, n_j):
    """Angle-deficit Gaussian curvature per node."""
    tri = triangles(n_i, n_j)
    _, ang, _ = _angles_and_cots(pos, tri)
    total = np.zeros(len(pos))
    for v in range(3):
        np.add.at(total, tri[:, v], ang[:, v])
    full = np.where(boundary_mask(n_i, n_j), np.pi, 2.0 * np.pi).reshape(n_i, n_j)
    full[0, 0] = full[0, -1] = full[-1, 0] = full[-1, -1] = 0.5 * np.pi
    full = full.ravel()
    return (full - total) / mixed_areas(pos, tri)


def upward_normals(pos, tri):
    p = pos[tri]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])   # area-weighted face normals
    n = np.zeros_like(pos)
    for v in range(3):
        np.add.at(n, tri[:, v], fn)
    return n / np.linalg.norm(n, axis=1)[:, None]


def mean_curvature(pos, n_i, n_j):
    """Cotangent-Laplacian mean curvature per node (H > 0 for an upward bulge)."""
    tri = triangles(n_i, n_j)
    _, _, cot = _angles_and_cots(pos, tri)
    lap = np.zeros_like(pos)
    for v in range(3):
        vn, vp = (v + 1) % 3, (v + 2) % 3
        # edge (v, vn) is opposite vp; edge (v, vp) opposite vn
        np.add.at(lap, tri[:, v], cot[:, vp, None] * (pos[tri[:, vn]] - pos[tri[:, v]]))
        np.add.at(lap, tri[:, v], cot[:, vn, None] * (pos[tri[:, vp]] - pos[tri[:, v]]))
    lap /= 2.0 * mixed_areas(pos, tri)[:, None]
    H = -0.5 * (lap * upward_normals(pos, tri)).sum(1)
    H = H.reshape(n_i, n_j)
    # edge: copy inwards neighbours (corners from the diagonal neighbour)
    H[0, :], H[-1, :] = H[1, :], H[-2, :]
    H[:, 0], H[:, -1] = H[:, 1], H[:, -2]
    return H.ravel()


def heights(pos, n_i, n_j):
    """Centre height (mean z of the 1, 2 or 4 central nodes) and the four corner heights."""
    z = pos[:, 2].reshape(n_i, n_j)
    ci = [n_i // 2] if n_i % 2 else [n_i // 2 - 1, n_i // 2]
    cj = [n_j // 2] if n_j % 2 else [n_j // 2 - 1, n_j // 2]
    centre = float(z[np.ix_(ci, cj)].mean())
    corners = np.array([z[0, 0], z[-1, 0], z[-1, -1], z[0, -1]])
    return centre, corners


def bond_strain(pos, n_i, n_j, b0):
    """Strain L / b0 - 1 of the row and column bonds: (min, mean, max); negative: in-plane compression."""
    P = np.asarray(pos, float).reshape(n_i, n_j, 3)
    lengths = np.concatenate([np.linalg.norm(P[1:] - P[:-1], axis=-1).ravel(),
                              np.linalg.norm(P[:, 1:] - P[:, :-1], axis=-1).ravel()])
    e = lengths / b0 - 1.0
    return float(e.min()), float(e.mean()), float(e.max())

"""Peskin 4-point regularised delta: interpolation of fluid fields to sheet nodes
and spreading of node quantities (forces, reaction rates) back to the lattice.

Geometry convention (shared with the lattice-Boltzmann engine): lattice units, cell
(i, j, k) has its centre at (i + 0.5, j + 0.5, k + 0.5); the walls lie at 0 and nx
(ny, nz) (halfway bounce-back); z is vertical, gravity along -z.

The 1D weight of a cell whose centre is at distance r from the node is Peskin's
4-point function phi(r) (support |r| < 2).  On the unbounded lattice its weights sum
to 1 and have zero first moment, so constant and linear fields are interpolated
exactly.  Walls: a cell centre outside the box does not exist; its weight is dropped
and the remaining 1D weights are renormalised to sum to 1 (per direction, so the 3D
weight is still a tensor product).  Consequences, all tested:

* spreading conserves the total exactly (the weights of every node sum to 1), so the
  total force and the total reaction rate given to the fluid equal the node totals;
* interpolation and spreading use the same weights, so they are adjoint:
  sum_cells f . u = sum_nodes F . u(X);
* near a wall (node within 1.5 dx of it) linear fields are no longer interpolated
  exactly; constants still are.  The Morse repulsion keeps the sheet at its wall rest
  height (spec.wall_r0); at the paper's r0 = 1.3 dx the outermost kernel column is
  dropped and the node draws on the cell next to the no-slip wall, from
  WALL_CLEAR_DX = 2.5 dx on it draws on neither.
"""
import math

import numba
import numpy as np

SUPPORT = 4  # cells per direction
# a node at least this far from a wall draws on no cell next to it (cell centres 0.5 dx from the wall,
# the kernel's reach 2 dx): no weight is dropped and the no-slip layer is not sampled
WALL_CLEAR_DX = 2.5


def phi(r):
    """Peskin's 4-point kernel (numpy reference, vectorised)."""
    r = np.abs(np.asarray(r, dtype=float))
    out = np.zeros_like(r)
    inner = r < 1.0
    outer = (r >= 1.0) & (r < 2.0)
    ri = r[inner]
    out[inner] = (3.0 - 2.0 * ri + np.sqrt(1.0 + 4.0 * ri - 4.0 * ri * ri)) / 8.0
    ro = r[outer]
    out[outer] = (5.0 - 2.0 * ro - np.sqrt(np.maximum(-7.0 + 12.0 * ro - 4.0 * ro * ro, 0.0))) / 8.0
    return out


def weights_1d(x, n):
    """First cell index and the 4 renormalised weights of a node at coordinate x."""
    i0 = int(math.floor(x - 0.5)) - 1
    idx = i0 + np.arange(SUPPORT)
    w = phi(x - (idx + 0.5))
    w[(idx < 0) | (idx >= n)] = 0.0
    return i0, w / w.sum()


def support_1d(x, n, periodic=False):
    """The 4 cell indices and weights of a node at x: on a periodic axis the indices wrap and every
    weight is kept; else weights_1d (cells outside dropped, the rest renormalised)."""
    if not periodic:
        i0, w = weights_1d(x, n)
        return i0 + np.arange(SUPPORT), w
    idx = int(math.floor(x - 0.5)) - 1 + np.arange(SUPPORT)
    return idx % n, phi(x - (idx + 0.5))


def interpolate_reference(field, positions, periodic=(False, False, False)):
    """field[k, nx, ny, nz] at positions[n, 3] -> values[n, k] (numpy reference)."""
    ncomp, nx, ny, nz = field.shape
    out = np.zeros((len(positions), ncomp))
    for p, (x, y, z) in enumerate(positions):
        ix, wx = support_1d(x, nx, periodic[0])
        iy, wy = support_1d(y, ny, periodic[1])
        iz, wz = support_1d(z, nz, periodic[2])
        for a in range(SUPPORT):
            for b in range(SUPPORT):
                for c in range(SUPPORT):
                    w = wx[a] * wy[b] * wz[c]
                    if w != 0.0:
                        out[p] += w * field[:, ix[a], iy[b], iz[c]]
    return out


def spread_reference(values, positions, out, periodic=(False, False, False)):
    """Add values[n, k] at positions[n, 3] into out[k, nx, ny, nz] (numpy reference)."""
    ncomp, nx, ny, nz = out.shape
    for p, (x, y, z) in enumerate(positions):
        ix, wx = support_1d(x, nx, periodic[0])
        iy, wy = support_1d(y, ny, periodic[1])
        iz, wz = support_1d(z, nz, periodic[2])
        for a in range(SUPPORT):
            for b in range(SUPPORT):
                for c in range(SUPPORT):
                    w = wx[a] * wy[b] * wz[c]
                    if w != 0.0:
                        out[:, ix[a], iy[b], iz[c]] += w * values[p]
    return out


@numba.njit(cache=True, inline="always")
def _weights(x, n, periodic, W, cells, p, d):
    """The 4 weights W[p, d, :] and cell indices cells[p, d, :] of node p along axis d at coordinate x
    (written in place: a slice per node and axis would cost a reference count each): with
    t = x - 0.5 - floor(x - 0.5) in [0, 1) the cells lie at distances 1 + t, t, 1 - t, 2 - t, and phi
    of all four shares one root, sqrt(1 + 4 t - 4 t^2) (one sqrt instead of four; the weights then
    sum to 1 up to round-off).  On a periodic axis the indices wrap.  Else cells outside (0, n) are
    dropped and the rest renormalised; a dropped cell's index is clamped into the box (its weight 0
    adds +0.0)."""
    f = math.floor(x - 0.5)
    i0 = int(f) - 1
    t = (x - 0.5) - f
    q = math.sqrt(max(1.0 + 4.0 * t - 4.0 * t * t, 0.0))
    W[p, d, 0] = (3.0 - 2.0 * t - q) / 8.0
    W[p, d, 1] = (3.0 - 2.0 * t + q) / 8.0
    W[p, d, 2] = (1.0 + 2.0 * t + q) / 8.0
    W[p, d, 3] = (1.0 + 2.0 * t - q) / 8.0
    if periodic:
        for a in range(SUPPORT):
            cells[p, d, a] = (i0 + a) % n
        return
    if i0 >= 0 and i0 + SUPPORT <= n:
        for a in range(SUPPORT):
            cells[p, d, a] = i0 + a
        return
    s = 0.0
    for a in range(SUPPORT):
        j = i0 + a
        if not (0 <= j < n):
            W[p, d, a] = 0.0
        cells[p, d, a] = min(max(j, 0), n - 1)
        s += W[p, d, a]
    for a in range(SUPPORT):
        W[p, d, a] /= s


@numba.njit(cache=True, parallel=True)
def node_weights(positions, nx, ny, nz, periodic, cells, W):
    """Kernel weights of every node, computed once and reused (interpolation, spreading, reactions):
    cells[p, d, :] = the SUPPORT cell indices along axis d (wrapped on a periodic axis, clamped into the
    box at a wall), W[p, d, :] = their 1D weights.  periodic: (3,) booleans, the domain's axes."""
    for p in numba.prange(positions.shape[0]):
        _weights(positions[p, 0], nx, periodic[0], W, cells, p, 0)
        _weights(positions[p, 1], ny, periodic[1], W, cells, p, 1)
        _weights(positions[p, 2], nz, periodic[2], W, cells, p, 2)


@numba.njit(cache=True)
def interpolate_weighted(field, cells, W, out):
    """out[n, k] = field[k, nx, ny, nz] at the nodes whose cells and weights are cells, W (see node_weights).
    Branch-free: a support cell outside the box has weight 0 and its index is clamped into the box,
    so its term adds +0.0, which leaves every sum bit for bit as if the term were skipped (a sum that
    starts at +0.0 never becomes -0.0).  The terms of each out[p, q] come in the cell order of
    interpolate_reference (the 3-component path, _interpolate3, sums them in another order)."""
    ncomp, nx, ny, nz = field.shape
    if ncomp == 3:
        return _interpolate3(field, cells, W, out)
    for p in range(cells.shape[0]):
        z0, z1, z2, z3 = cells[p, 2, 0], cells[p, 2, 1], cells[p, 2, 2], cells[p, 2, 3]
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        for q in range(ncomp):
            acc = 0.0
            for a in range(SUPPORT):
                x = cells[p, 0, a]
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    y = cells[p, 1, b]
                    wab = wa * W[p, 1, b]
                    acc += (wab * w0) * field[q, x, y, z0]
                    acc += (wab * w1) * field[q, x, y, z1]
                    acc += (wab * w2) * field[q, x, y, z2]
                    acc += (wab * w3) * field[q, x, y, z3]
            out[p, q] = acc
    return out


@numba.njit(cache=True, parallel=True)
def _interpolate3(field, cells, W, out):
    """interpolate_weighted of a 3-component field (the velocity), the three sums side by side.  Each
    sum adds the four z terms of a support row first, then the 16 row sums: four times shorter chains
    of dependent additions than one running sum (the loop is bound by the addition's latency), the
    same terms in another order (a round-off apart from interpolate_reference)."""
    _, nx, ny, nz = field.shape
    fl = field.reshape((3, nx * ny * nz))
    f0, f1, f2 = fl[0], fl[1], fl[2]
    for p in numba.prange(cells.shape[0]):   # each node's sums alone: the threads change no bit
        z0, z1, z2, z3 = cells[p, 2, 0], cells[p, 2, 1], cells[p, 2, 2], cells[p, 2, 3]
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for a in range(SUPPORT):
            xb = cells[p, 0, a] * ny
            wa = W[p, 0, a]
            for b in range(SUPPORT):
                k = (xb + cells[p, 1, b]) * nz
                wab = wa * W[p, 1, b]
                c0, c1, c2, c3 = wab * w0, wab * w1, wab * w2, wab * w3
                a0 += (c0 * f0[k + z0] + c1 * f0[k + z1]) + (c2 * f0[k + z2] + c3 * f0[k + z3])
                a1 += (c0 * f1[k + z0] + c1 * f1[k + z1]) + (c2 * f1[k + z2] + c3 * f1[k + z3])
                a2 += (c0 * f2[k + z0] + c1 * f2[k + z1]) + (c2 * f2[k + z2] + c3 * f2[k + z3])
        out[p, 0] = a0
        out[p, 1] = a1
        out[p, 2] = a2
    return out


@numba.njit(cache=True)
def spread_weighted(values, cells, W, out):
    """Add values[n, k] of the nodes whose cells and weights are cells, W into out[k, nx, ny, nz] (node by node, so
    every cell receives the nodes' contributions in node order).  Branch-free as interpolate_weighted:
    a support cell outside the box has weight 0 and receives its +0.0 at the clamped index."""
    ncomp, nx, ny, nz = out.shape
    if ncomp == 3:
        return _spread3(values, cells, W, out)
    for p in range(cells.shape[0]):
        z0, z1, z2, z3 = cells[p, 2, 0], cells[p, 2, 1], cells[p, 2, 2], cells[p, 2, 3]
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        for q in range(ncomp):
            v = values[p, q]
            for a in range(SUPPORT):
                x = cells[p, 0, a]
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    y = cells[p, 1, b]
                    wab = wa * W[p, 1, b]
                    out[q, x, y, z0] += (wab * w0) * v
                    out[q, x, y, z1] += (wab * w1) * v
                    out[q, x, y, z2] += (wab * w2) * v
                    out[q, x, y, z3] += (wab * w3) * v
    return out


SPREAD_SLABS = 8   # x-slabs of the parallel spreading: a few per thread (not read from numba, which
                   # would keep the driver out of the cache)


@numba.njit(cache=True, parallel=True)
def _spread3(values, cells, W, out):
    """spread_weighted of 3 components (the force), the components inside the cell loop: every cell
    still receives the nodes' contributions in node order (bit-identical), with the indices and
    weights computed once for the three.  In parallel by slabs of x: each thread walks all nodes in
    order and adds only into its own slab's cells, so no two threads write one cell and each cell's
    sum keeps its order."""
    _, nx, ny, nz = out.shape
    nslab = min(nx, SPREAD_SLABS)
    for s in numba.prange(nslab):
        xlo = s * nx // nslab
        xhi = (s + 1) * nx // nslab
        _spread3_slab(values, cells, W, out, xlo, xhi)
    return out


@numba.njit(cache=True)
def _spread3_slab(values, cells, W, out, xlo, xhi):
    """_spread3 into the cells xlo <= x < xhi only."""
    _, nx, ny, nz = out.shape
    for p in range(cells.shape[0]):
        hit = False
        for a in range(SUPPORT):
            hit = hit or xlo <= cells[p, 0, a] < xhi
        if not hit:                      # the support misses the slab
            continue
        z0, z1, z2, z3 = cells[p, 2, 0], cells[p, 2, 1], cells[p, 2, 2], cells[p, 2, 3]
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        v0, v1, v2 = values[p, 0], values[p, 1], values[p, 2]
        for a in range(SUPPORT):
            x = cells[p, 0, a]
            if x < xlo or x >= xhi:
                continue
            wa = W[p, 0, a]
            for b in range(SUPPORT):
                y = cells[p, 1, b]
                wab = wa * W[p, 1, b]
                c0, c1, c2, c3 = wab * w0, wab * w1, wab * w2, wab * w3
                out[0, x, y, z0] += c0 * v0
                out[0, x, y, z1] += c1 * v0
                out[0, x, y, z2] += c2 * v0
                out[0, x, y, z3] += c3 * v0
                out[1, x, y, z0] += c0 * v1
                out[1, x, y, z1] += c1 * v1
                out[1, x, y, z2] += c2 * v1
                out[1, x, y, z3] += c3 * v1
                out[2, x, y, z0] += c0 * v2
                out[2, x, y, z1] += c1 * v2
                out[2, x, y, z2] += c2 * v2
                out[2, x, y, z3] += c3 * v2


def weights_arrays(n):
    """Empty (cells, W) for n nodes: the cell indices and weights node_weights fills."""
    return np.zeros((n, 3, SUPPORT), np.int64), np.zeros((n, 3, SUPPORT))


NOT_PERIODIC = np.zeros(3, np.bool_)


def interpolate(field, positions, periodic=NOT_PERIODIC):
    """field[k, nx, ny, nz] at positions[n, 3] -> values[n, k]; periodic: the (3,) axes that wrap."""
    ncomp, nx, ny, nz = field.shape
    cells, W = weights_arrays(positions.shape[0])
    node_weights(positions, nx, ny, nz, np.asarray(periodic, np.bool_), cells, W)
    return interpolate_weighted(field, cells, W, np.empty((positions.shape[0], ncomp)))


def spread(values, positions, out, periodic=NOT_PERIODIC):
    """Add values[n, k] at positions[n, 3] into out[k, nx, ny, nz]; returns out."""
    ncomp, nx, ny, nz = out.shape
    cells, W = weights_arrays(positions.shape[0])
    node_weights(positions, nx, ny, nz, np.asarray(periodic, np.bool_), cells, W)
    return spread_weighted(values, cells, W, out)


def check_inside(positions, shape, periodic=(False, False, False)):
    """Raise ValueError if a node lies outside the box (0, n) along a non-periodic axis (on a periodic
    one the kernel wraps, so a node may drift across), or is not finite."""
    positions = np.asarray(positions)
    for d, (name, n) in enumerate(zip("xyz", shape)):
        bad = ~np.isfinite(positions[:, d])
        if not periodic[d]:
            bad |= (positions[:, d] <= 0.0) | (positions[:, d] >= n)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(
                f"sheet node {k} has {name} = {positions[k, d]:.4g} (lattice units), outside the box: "
                f"allowed 0 < {name} < {n}")

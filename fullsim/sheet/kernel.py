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
    dropped and the rest renormalised, and the support is shifted into the box: cells[p, d, :] are
    always 4 consecutive cells inside it (a dropped cell's place taken by the next cell inside, at
    weight 0), so the interpolation and spreading read and write 4 adjacent entries along z."""
    f = math.floor(x - 0.5)
    i0 = int(f) - 1
    t = (x - 0.5) - f
    q = math.sqrt(max(1.0 + 4.0 * t - 4.0 * t * t, 0.0))
    w0 = (3.0 - 2.0 * t - q) / 8.0
    w1 = (3.0 - 2.0 * t + q) / 8.0
    w2 = (1.0 + 2.0 * t + q) / 8.0
    w3 = (1.0 + 2.0 * t - q) / 8.0
    if periodic:
        for a in range(SUPPORT):
            cells[p, d, a] = (i0 + a) % n
    elif i0 < 0 or i0 + SUPPORT > n:
        # drop the cells outside (0, n) and renormalise (the sum in the order w0 + w1 + w2 + w3)
        w0 = w0 if 0 <= i0 < n else 0.0
        w1 = w1 if 0 <= i0 + 1 < n else 0.0
        w2 = w2 if 0 <= i0 + 2 < n else 0.0
        w3 = w3 if 0 <= i0 + 3 < n else 0.0
        s = w0 + w1 + w2 + w3
        w0, w1, w2, w3 = w0 / s, w1 / s, w2 / s, w3 / s
        if n < SUPPORT:            # an axis shorter than the support: indices clamped into it
            for a in range(SUPPORT):
                cells[p, d, a] = min(max(i0 + a, 0), n - 1)
        else:
            start = min(max(i0, 0), n - SUPPORT)
            for _ in range(start - i0):     # the support starts at cell 0
                w0, w1, w2, w3 = w1, w2, w3, 0.0
            for _ in range(i0 - start):     # the support ends at cell n - 1
                w0, w1, w2, w3 = 0.0, w0, w1, w2
            for a in range(SUPPORT):
                cells[p, d, a] = start + a
    else:
        for a in range(SUPPORT):
            cells[p, d, a] = i0 + a
    W[p, d, 0] = w0
    W[p, d, 1] = w1
    W[p, d, 2] = w2
    W[p, d, 3] = w3


@numba.njit(cache=True, parallel=True)
def node_weights(positions, nx, ny, nz, periodic, cells, W):
    """Kernel weights of every node, computed once and reused (interpolation, spreading, reactions):
    cells[p, d, :] = the SUPPORT cell indices along axis d (wrapped on a periodic axis, shifted into the
    box at a wall), W[p, d, :] = their 1D weights.  periodic: (3,) booleans, the domain's axes."""
    for p in numba.prange(positions.shape[0]):
        _weights(positions[p, 0], nx, periodic[0], W, cells, p, 0)
        _weights(positions[p, 1], ny, periodic[1], W, cells, p, 1)
        _weights(positions[p, 2], nz, periodic[2], W, cells, p, 2)


@numba.njit(cache=True)
def interpolate_weighted(field, cells, W, out):
    """out[n, k] = field[k, nx, ny, nz] at the nodes whose cells and weights are cells, W (see node_weights).
    Branch-free: a support cell outside the box has weight 0 and its place is taken by a cell inside,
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


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def row_sums(f, k, d1, d2, d3, wab, s0, s1, s2, s3):
    """One support row of a node added into its four z partial sums: s_c += wab f[k + d_c] (d0 = 0)."""
    return s0 + wab * f[k], s1 + wab * f[k + d1], s2 + wab * f[k + d2], s3 + wab * f[k + d3]


@numba.njit(cache=True, inline="always")
def add_row(o, k, d1, d2, d3, r, w0, w1, w2, w3, T):
    """r wz_c added to the support row's four entries of o, each rounded to o's precision T first."""
    o[k] += T(r * w0)
    o[k + d1] += T(r * w1)
    o[k + d2] += T(r * w2)
    o[k + d3] += T(r * w3)


@numba.njit(cache=True, parallel=True, fastmath={"contract"})   # fused multiply-adds
def _interpolate3(field, cells, W, out):
    """interpolate_weighted of a 3-component field (the velocity), the three sums side by side.  Each
    sum is taken along x and y first, into one partial sum per z cell of the support (wab f, 12
    independent chains), and the four partial sums are weighted along z at the end: a multiplication
    fewer per term than weighting each term by wab wz, and no chain of dependent additions longer than
    16 (the loop is bound by the addition's latency).  The same terms as interpolate_reference in
    another order (a round-off apart)."""
    _, nx, ny, nz = field.shape
    fl = field.reshape((3, nx * ny * nz))
    f0, f1, f2 = fl[0], fl[1], fl[2]
    for p in numba.prange(cells.shape[0]):   # each node's sums alone: the threads change no bit
        z0 = cells[p, 2, 0]
        # the z support as offsets from z0: 0, 1, 2, 3 unless it wraps across a periodic seam (then the
        # loads below are no longer 4 adjacent entries, which the compiler turns into one vector load)
        d1, d2, d3 = cells[p, 2, 1] - z0, cells[p, 2, 2] - z0, cells[p, 2, 3] - z0
        s00 = s01 = s02 = s03 = 0.0
        s10 = s11 = s12 = s13 = 0.0
        s20 = s21 = s22 = s23 = 0.0
        if d1 == 1 and d2 == 2 and d3 == 3:
            # constant offsets (row_sums inlined): 4 adjacent loads, about 20 % faster single-threaded
            for a in range(SUPPORT):
                xb = cells[p, 0, a] * ny
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    k = (xb + cells[p, 1, b]) * nz + z0
                    wab = wa * W[p, 1, b]
                    s00, s01, s02, s03 = row_sums(f0, k, 1, 2, 3, wab, s00, s01, s02, s03)
                    s10, s11, s12, s13 = row_sums(f1, k, 1, 2, 3, wab, s10, s11, s12, s13)
                    s20, s21, s22, s23 = row_sums(f2, k, 1, 2, 3, wab, s20, s21, s22, s23)
        else:
            for a in range(SUPPORT):
                xb = cells[p, 0, a] * ny
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    k = (xb + cells[p, 1, b]) * nz + z0
                    wab = wa * W[p, 1, b]
                    s00, s01, s02, s03 = row_sums(f0, k, d1, d2, d3, wab, s00, s01, s02, s03)
                    s10, s11, s12, s13 = row_sums(f1, k, d1, d2, d3, wab, s10, s11, s12, s13)
                    s20, s21, s22, s23 = row_sums(f2, k, d1, d2, d3, wab, s20, s21, s22, s23)
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        out[p, 0] = (w0 * s00 + w1 * s01) + (w2 * s02 + w3 * s03)
        out[p, 1] = (w0 * s10 + w1 * s11) + (w2 * s12 + w3 * s13)
        out[p, 2] = (w0 * s20 + w1 * s21) + (w2 * s22 + w3 * s23)
    return out


@numba.njit(cache=True)
def spread_weighted(values, cells, W, out, nslab=2):
    """Add values[n, k] of the nodes whose cells and weights are cells, W into out[k, nx, ny, nz] (node by node, so
    every cell receives the nodes' contributions in node order).  Branch-free as interpolate_weighted:
    a support cell outside the box has weight 0 and its +0.0 goes to the cell that takes its place.
    nslab: the parallel slabs of a 3-component spreading (the thread count; the result does not
    depend on it)."""
    ncomp, nx, ny, nz = out.shape
    if ncomp == 3:
        return _spread3(values, cells, W, out, nslab)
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


@numba.njit(cache=True, parallel=True)
def _spread3(values, cells, W, out, nslab):
    """spread_weighted of 3 components (the force), the components inside the cell loop: every cell
    receives the nodes' contributions in node order, with the indices and weights computed once for
    the three.  In parallel by nslab slabs of x over the nodes' supports: each thread walks all nodes
    in order and adds only into its own slab's cells, so no two threads write one cell and each cell's
    sum keeps its order (the same bits for any nslab)."""
    nx = out.shape[1]
    lo, hi = nx, 0
    for p in range(cells.shape[0]):
        for a in range(SUPPORT):
            lo = min(lo, cells[p, 0, a])
            hi = max(hi, cells[p, 0, a] + 1)
    nslab = max(1, min(nslab, hi - lo))
    for s in numba.prange(nslab):
        _spread3_slab(values, cells, W, out, lo + s * (hi - lo) // nslab, lo + (s + 1) * (hi - lo) // nslab)
    return out


@numba.njit(cache=True)
def _spread3_slab(values, cells, W, out, xlo, xhi):
    """_spread3 into the cells xlo <= x < xhi only.  Each term is wab v_q (a node's row) times wz, rounded
    to the field's precision and added in it (one rounding fewer per entry in single precision)."""
    _, nx, ny, nz = out.shape
    o = out.reshape((3, nx * ny * nz))
    o0, o1, o2 = o[0], o[1], o[2]
    T = o.dtype.type
    for p in range(cells.shape[0]):
        hit = False
        for a in range(SUPPORT):
            hit = hit or xlo <= cells[p, 0, a] < xhi
        if not hit:                      # the support misses the slab
            continue
        z0 = cells[p, 2, 0]
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        v0, v1, v2 = values[p, 0], values[p, 1], values[p, 2]
        d1, d2, d3 = cells[p, 2, 1] - z0, cells[p, 2, 2] - z0, cells[p, 2, 3] - z0
        if d1 == 1 and d2 == 2 and d3 == 3:   # 4 adjacent entries (no periodic seam): constant offsets
            for a in range(SUPPORT):
                x = cells[p, 0, a]
                if x < xlo or x >= xhi:
                    continue
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    _spread_row(o0, o1, o2, (x * ny + cells[p, 1, b]) * nz + z0, 1, 2, 3, wa * W[p, 1, b],
                                v0, v1, v2, w0, w1, w2, w3, T)
        else:
            for a in range(SUPPORT):
                x = cells[p, 0, a]
                if x < xlo or x >= xhi:
                    continue
                wa = W[p, 0, a]
                for b in range(SUPPORT):
                    _spread_row(o0, o1, o2, (x * ny + cells[p, 1, b]) * nz + z0, d1, d2, d3, wa * W[p, 1, b],
                                v0, v1, v2, w0, w1, w2, w3, T)


@numba.njit(cache=True, inline="always")
def _spread_row(o0, o1, o2, k, d1, d2, d3, wab, v0, v1, v2, w0, w1, w2, w3, T):
    """One support row of a node (cells k, k + d1, k + d2, k + d3 of each component)."""
    add_row(o0, k, d1, d2, d3, wab * v0, w0, w1, w2, w3, T)
    add_row(o1, k, d1, d2, d3, wab * v1, w0, w1, w2, w3, T)
    add_row(o2, k, d1, d2, d3, wab * v2, w0, w1, w2, w3, T)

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

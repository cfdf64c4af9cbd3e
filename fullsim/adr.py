"""Advection-diffusion-reaction of the species by FTCS (as in the paper), in flux form.

Each species is updated with face fluxes  F = u_f C_f - D (C_r - C_l)  so the
discrete balance holds to round-off: what leaves a cell enters its neighbour,
walls pass only their own flux. C_f is the central average (paper's scheme) or
the upwind value, or a minmod-limited linear upwind value (both bounded, for high
cell Peclet numbers; `adr_update_minmod`). u_f is the average of
the two cell velocities; it is zero on the walls (no slip).

Walls (per face, per species): zero flux, or fixed concentration C_w at the
face (diffusive flux 2 D (C_w - C) over the half cell). Enzyme-coated walls add
their eqn (7) flux as a source in the wall-adjacent cells (`wall_reaction`).
Faces are numbered 0..5 = x_lo, x_hi, y_lo, y_hi, z_lo, z_hi.
"""
import numpy as np
from numba import njit, prange, uint64

FACES = ("x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi")
ZERO_FLUX, FIXED, PERIODIC = 0, 1, 2


@njit(inline="always")
def face_flux(cl, cr, ul, ur, D, upwind):
    """Flux from the left cell to the right cell through their shared face."""
    return _ff(cl, cr, 0.5 * (ul + ur), D, upwind)


@njit(inline="always")
def wall_flux_out(c, kind, cw, D):
    """Outward flux through a wall face (advection vanishes: u = 0 on the wall)."""
    if kind == FIXED:
        return -2.0 * D * (cw - c)
    return 0.0


@njit(inline="always")
def _adr_out(C, u, x, y, z, nx, ny, nz, D, upwind, kinds, cw):
    """Net outflow div(flux) of cell (x, y, z) for one species C (central or upwind face values)."""
    c = C[x, y, z]
    out = 0.0
    # x faces
    if x + 1 < nx:
        out += face_flux(c, C[x + 1, y, z], u[0, x, y, z], u[0, x + 1, y, z], D, upwind)
    elif kinds[1] == PERIODIC:
        out += face_flux(c, C[0, y, z], u[0, x, y, z], u[0, 0, y, z], D, upwind)
    else:
        out += wall_flux_out(c, kinds[1], cw[1], D)
    if x > 0:
        out -= face_flux(C[x - 1, y, z], c, u[0, x - 1, y, z], u[0, x, y, z], D, upwind)
    elif kinds[0] == PERIODIC:
        out -= face_flux(C[nx - 1, y, z], c, u[0, nx - 1, y, z], u[0, x, y, z], D, upwind)
    else:
        out += wall_flux_out(c, kinds[0], cw[0], D)
    # y faces
    if y + 1 < ny:
        out += face_flux(c, C[x, y + 1, z], u[1, x, y, z], u[1, x, y + 1, z], D, upwind)
    elif kinds[3] == PERIODIC:
        out += face_flux(c, C[x, 0, z], u[1, x, y, z], u[1, x, 0, z], D, upwind)
    else:
        out += wall_flux_out(c, kinds[3], cw[3], D)
    if y > 0:
        out -= face_flux(C[x, y - 1, z], c, u[1, x, y - 1, z], u[1, x, y, z], D, upwind)
    elif kinds[2] == PERIODIC:
        out -= face_flux(C[x, ny - 1, z], c, u[1, x, ny - 1, z], u[1, x, y, z], D, upwind)
    else:
        out += wall_flux_out(c, kinds[2], cw[2], D)
    # z faces
    if z + 1 < nz:
        out += face_flux(c, C[x, y, z + 1], u[2, x, y, z], u[2, x, y, z + 1], D, upwind)
    elif kinds[5] == PERIODIC:
        out += face_flux(c, C[x, y, 0], u[2, x, y, z], u[2, x, y, 0], D, upwind)
    else:
        out += wall_flux_out(c, kinds[5], cw[5], D)
    if z > 0:
        out -= face_flux(C[x, y, z - 1], c, u[2, x, y, z - 1], u[2, x, y, z], D, upwind)
    elif kinds[4] == PERIODIC:
        out -= face_flux(C[x, y, nz - 1], c, u[2, x, y, nz - 1], u[2, x, y, z], D, upwind)
    else:
        out += wall_flux_out(c, kinds[4], cw[4], D)
    return out


@njit(parallel=True, cache=True)
def adr_update(C, Cn, u, src, D, upwind, kinds, cw):
    """Cn = C - div(flux) + src for one species. kinds, cw: (6,) face kinds and fixed values."""
    nx, ny, nz = C.shape
    for x in prange(nx):
        for y in range(ny):
            for z in range(nz):
                Cn[x, y, z] = C[x, y, z] - _adr_out(C, u, x, y, z, nx, ny, nz, D, upwind, kinds, cw) + src[x, y, z]


@njit(inline="always")
def div_h(u, x, y, z, nx, ny, nz, px, py, pz):
    """Discrete divergence of the ADR face velocities (u_l + u_r)/2 at cell (x, y, z), walls 0."""
    d = 0.0
    if x + 1 < nx:
        d += 0.5 * (u[0, x, y, z] + u[0, x + 1, y, z])
    elif px:
        d += 0.5 * (u[0, x, y, z] + u[0, 0, y, z])
    if x > 0:
        d -= 0.5 * (u[0, x - 1, y, z] + u[0, x, y, z])
    elif px:
        d -= 0.5 * (u[0, nx - 1, y, z] + u[0, x, y, z])
    if y + 1 < ny:
        d += 0.5 * (u[1, x, y, z] + u[1, x, y + 1, z])
    elif py:
        d += 0.5 * (u[1, x, y, z] + u[1, x, 0, z])
    if y > 0:
        d -= 0.5 * (u[1, x, y - 1, z] + u[1, x, y, z])
    elif py:
        d -= 0.5 * (u[1, x, ny - 1, z] + u[1, x, y, z])
    if z + 1 < nz:
        d += 0.5 * (u[2, x, y, z] + u[2, x, y, z + 1])
    elif pz:
        d += 0.5 * (u[2, x, y, z] + u[2, x, y, 0])
    if z > 0:
        d -= 0.5 * (u[2, x, y, z - 1] + u[2, x, y, z])
    elif pz:
        d -= 0.5 * (u[2, x, y, nz - 1] + u[2, x, y, z])
    return d


def reference_adr_update(C, u, src, D, upwind, kinds, cw):
    """Numpy version of `adr_update` (same fluxes, written with array slices)."""
    out = np.zeros_like(C)
    for a in range(3):
        Cm = np.moveaxis(C, a, 0)
        um = np.moveaxis(u[a], a, 0)
        o = np.moveaxis(out, a, 0)  # view: writes go to out
        uf = 0.5 * (um[:-1] + um[1:])
        cf = np.where(uf > 0, Cm[:-1], Cm[1:]) if upwind else 0.5 * (Cm[:-1] + Cm[1:])
        fl = uf * cf - D * (Cm[1:] - Cm[:-1])
        o[:-1] += fl
        o[1:] -= fl
        for side, (cell, k) in enumerate(((0, 2 * a), (-1, 2 * a + 1))):
            if kinds[k] == FIXED:
                o[cell] += -2.0 * D * (cw[k] - Cm[cell])
            elif kinds[k] == PERIODIC and side == 1:
                ufp = 0.5 * (um[-1] + um[0])
                cfp = np.where(ufp > 0, Cm[-1], Cm[0]) if upwind else 0.5 * (Cm[-1] + Cm[0])
                flp = ufp * cfp - D * (Cm[0] - Cm[-1])
                o[-1] += flp
                o[0] -= flp
    return C - out + src


@njit(cache=True)
def wall_reaction(C, src, face, substrate, products, yields, r_max, K_M, first_order):
    """Eqn (7) on one enzyme-coated face: the adjacent cells lose substrate at
    r_max C/(K_M + C) (or r_max C) per step and gain yields[k] times that of products[k].
    r_max in concentration per step (areal rate dt/dx), K_M in concentration units."""
    ns, nx, ny, nz = C.shape
    axis = face // 2
    idx = 0 if face % 2 == 0 else (nx, ny, nz)[axis] - 1
    n1 = (ny, nx, nx)[axis]
    n2 = (nz, nz, ny)[axis]
    for a in range(n1):
        for b in range(n2):
            if axis == 0:
                x, y, z = idx, a, b
            elif axis == 1:
                x, y, z = a, idx, b
            else:
                x, y, z = a, b, idx
            c = C[substrate, x, y, z]
            rate = r_max * c if first_order else r_max * c / (K_M + c)
            src[substrate, x, y, z] -= rate
            for k in range(products.size):
                src[products[k], x, y, z] += yields[k] * rate


# ---------------------------------------------------------------- limited (TVD) advection
@njit(inline="always")
def minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(inline="always")
def _index(i, d, n, periodic):
    """Neighbour index along an axis: wrapped if periodic, else clamped (a missing upstream
    neighbour repeats the cell, so the limited slope is zero there: first-order upwind at walls)."""
    j = i + d
    if periodic:
        return j % n
    return min(max(j, 0), n - 1)


@njit(inline="always")
def _get(A, x, y, z, a, j):
    if a == 0:
        return A[j, y, z]
    if a == 1:
        return A[x, j, z]
    return A[x, y, j]


@njit(inline="always")
def _plus_face_flux(C, u, x, y, z, a, i, n, per, D):
    """Flux through the face between cell i and i+1 along axis a, minmod-limited linear upwind."""
    ll, r, rr = _index(i, -1, n, per), _index(i, 1, n, per), _index(i, 2, n, per)
    cl = _get(C, x, y, z, a, i)
    cr = _get(C, x, y, z, a, r)
    uf = 0.5 * (_get(u[a], x, y, z, a, i) + _get(u[a], x, y, z, a, r))
    if uf > 0.0:
        cf = cl + 0.5 * minmod(cr - cl, cl - _get(C, x, y, z, a, ll))
    else:
        cf = cr - 0.5 * minmod(cr - cl, _get(C, x, y, z, a, rr) - cr)
    return uf * cf - D * (cr - cl)


@njit(inline="always")
def _minmod_out(C, u, x, y, z, nx, ny, nz, D, kinds, cw):
    c = C[x, y, z]
    out = 0.0
    for a in range(3):
        n = nx if a == 0 else (ny if a == 1 else nz)
        i = np.int64(x) if a == 0 else (np.int64(y) if a == 1 else np.int64(z))
        per = kinds[2 * a] == PERIODIC
        if i + 1 < n or per:
            out += _plus_face_flux(C, u, x, y, z, a, i, n, per, D)
        else:
            out += wall_flux_out(c, kinds[2 * a + 1], cw[2 * a + 1], D)
        if i > 0 or per:
            out -= _plus_face_flux(C, u, x, y, z, a, _index(i, -1, n, per), n, per, D)
        else:
            out += wall_flux_out(c, kinds[2 * a], cw[2 * a], D)
    return out


@njit(parallel=True, cache=True)
def adr_update_minmod(C, Cn, u, src, D, kinds, cw):
    """As adr_update, with the face value from a minmod-limited linear reconstruction on the upwind
    side (second order where smooth, no new extrema at high cell Peclet numbers)."""
    nx, ny, nz = C.shape
    for x in prange(nx):
        for y in range(ny):
            for z in range(nz):
                Cn[x, y, z] = C[x, y, z] - _minmod_out(C, u, x, y, z, nx, ny, nz, D, kinds, cw) + src[x, y, z]


def reference_adr_update_minmod(C, u, src, D, kinds, cw):
    """Numpy version of `adr_update_minmod`."""
    out = np.zeros_like(C)
    for a in range(3):
        Cm = np.moveaxis(C, a, 0)
        um = np.moveaxis(u[a], a, 0)
        o = np.moveaxis(out, a, 0)
        n = Cm.shape[0]
        per = kinds[2 * a] == PERIODIC
        faces = np.arange(n) if per else np.arange(n - 1)  # face i sits between cell i and i+1
        r = (faces + 1) % n
        if per:
            ll, rr = (faces - 1) % n, (faces + 2) % n
        else:
            ll, rr = np.maximum(faces - 1, 0), np.minimum(faces + 2, n - 1)
        cl, cr, cll, crr = Cm[faces], Cm[r], Cm[ll], Cm[rr]
        uf = 0.5 * (um[faces] + um[r])

        def mm(p, q):
            return np.where(p * q <= 0, 0.0, np.where(np.abs(p) < np.abs(q), p, q))

        cf = np.where(uf > 0, cl + 0.5 * mm(cr - cl, cl - cll), cr - 0.5 * mm(cr - cl, crr - cr))
        fl = uf * cf - D * (cr - cl)
        np.add.at(o, faces, fl)
        np.subtract.at(o, r, fl)
        if not per:
            for cell, k in ((0, 2 * a), (-1, 2 * a + 1)):
                if kinds[k] == FIXED:
                    o[cell] += -2.0 * D * (cw[k] - Cm[cell])
    return C - out + src


# ---------------------------------------------------------------- all species in one pass
SCHEMES = ("central", "upwind", "minmod")
BUOYANCY_NONE, BUOYANCY_FIXED, BUOYANCY_PLANE_MEAN = 0, 1, 2


@njit(cache=True)
def plane_row_sums(conc, beta, P):
    """P[x, z] = sum_y d(x, y, z), d = sum_i beta_i C_i (in this order: the plane means of the
    buoyancy are sum_x P[x, z] / (nx ny), see plane_means)."""
    ns, nx, ny, nz = conc.shape
    for x in range(nx):
        for z in range(nz):
            P[x, z] = 0.0
        for y in range(ny):
            for z in range(nz):
                d = 0.0
                for k in range(ns):
                    d += beta[k] * conc[k, x, y, z]
                P[x, z] += d


@njit(cache=True)
def plane_means(P, ny, mean):
    nx, nz = P.shape
    for z in range(nz):
        m = 0.0
        for x in range(nx):
            m += P[x, z]
        mean[z] = m / (nx * ny)


@njit(inline="always")
def _ff(cl, cr, uf, D, upwind):
    """face_flux with the face velocity given (the same arithmetic)."""
    if upwind:
        cf = cl if uf > 0.0 else cr
    else:
        cf = 0.5 * (cl + cr)
    return uf * cf - D * (cr - cl)


@njit(inline="always")
def _wall_term(c, kind, cw, D):
    """wall_flux_out with the kind tested once per row (a select in the vectorised loop)."""
    return -2.0 * D * (cw - c) if kind == FIXED else 0.0


@njit(inline="always")
def _species_cell(C, u, src, Cn, k, x, j, xp, xm, jyp, jym, jzp, jzm, mxp, mxm, myp, mym, mzp, mzm,
                  D, upwind, kk, ww, incompressible):
    """One cell (plane x, index j = y nz + z in the plane) of one species: the arithmetic of _adr_out,
    div_h and the source of _one_step.  The arrays are (., nx, ny nz) views.  Wall faces are chosen by
    the masks m = 1.0 (neighbour) / 0.0 (wall) instead of branches: a masked term adds 0 * (finite)
    = +-0, so the sums are bit-identical to the branching versions.  kk, ww: the 6 face kinds and
    fixed values of the species."""
    k0, k1, k2, k3, k4, k5 = kk
    w0, w1, w2, w3, w4, w5 = ww
    c = C[k, x, j]
    u0c = u[0, x, j]
    u1c = u[1, x, j]
    u2c = u[2, x, j]
    ufxp = 0.5 * (u0c + u[0, xp, j])
    ufxm = 0.5 * (u[0, xm, j] + u0c)
    ufyp = 0.5 * (u1c + u[1, x, jyp])
    ufym = 0.5 * (u[1, x, jym] + u1c)
    ufzp = 0.5 * (u2c + u[2, x, jzp])
    ufzm = 0.5 * (u[2, x, jzm] + u2c)
    out = 0.0
    out = out + mxp * _ff(c, C[k, xp, j], ufxp, D, upwind) + (1.0 - mxp) * _wall_term(c, k1, w1, D)
    out = out - mxm * _ff(C[k, xm, j], c, ufxm, D, upwind) + (1.0 - mxm) * _wall_term(c, k0, w0, D)
    out = out + myp * _ff(c, C[k, x, jyp], ufyp, D, upwind) + (1.0 - myp) * _wall_term(c, k3, w3, D)
    out = out - mym * _ff(C[k, x, jym], c, ufym, D, upwind) + (1.0 - mym) * _wall_term(c, k2, w2, D)
    out = out + mzp * _ff(c, C[k, x, jzp], ufzp, D, upwind) + (1.0 - mzp) * _wall_term(c, k5, w5, D)
    out = out - mzm * _ff(C[k, x, jzm], c, ufzm, D, upwind) + (1.0 - mzm) * _wall_term(c, k4, w4, D)
    s = src[k, x, j]
    if incompressible:
        d = 0.0
        d = d + mxp * ufxp
        d = d - mxm * ufxm
        d = d + myp * ufyp
        d = d - mym * ufym
        d = d + mzp * ufzp
        d = d - mzm * ufzm
        s += c * d
    src[k, x, j] = 0.0
    cn = c - out + s
    Cn[k, x, j] = cn
    return c, cn


@njit(inline="always")
def _buoy_sums(R, j, bk, cref, c, cn):
    """The buoyancy sums without a branch (which stopped the vectorisation): R[0] += beta (C - C_ref)
    with cref = C_ref (fixed) or 0.0 (plane mean: c - 0.0 == c exactly), R[1] += beta Cn."""
    R[0, j] += bk * (c - cref)
    R[1, j] += bk * cn


@njit(cache=True)
def _species_plane(x, C, Cn, u, src, D, scheme, kinds, cw, incompressible, px, py, pz,
                   buoyancy, beta, C_ref, g, mean, F, ext, has_ext, P, nb):
    """species_pass on the plane x (a plain function, so LLVM vectorises its loops).  The rows
    1 .. ny-2 of a plane without periodic z are one loop over j = y nz + z (z neighbours j +- 1, masked
    at the z walls by MZ); the rows y = 0, ny - 1 (all rows with periodic z) go row by row."""
    ns, nx, ny, nz = C.shape
    XI, XM, YI, YM, ZI, ZM, MZ = nb
    nyz = ny * nz
    C3 = C.reshape((ns, nx, nyz))
    Cn3 = Cn.reshape((ns, nx, nyz))
    s3 = src.reshape((ns, nx, nyz))
    u3 = u.reshape((3, nx, nyz))
    F3 = F.reshape((3, nx, nyz))
    xp, xm, mxp, mxm = XI[0, x], XI[1, x], XM[0, x], XM[1, x]
    R = np.zeros((2, nyz))   # the buoyancy sums over the species of this plane (stays in cache)
    flat = (not pz) and ny > 2
    for k in range(ns):
        Dk = D[k]
        bk = beta[k]
        cref = C_ref[k] if buoyancy == BUOYANCY_FIXED else 0.0
        if scheme[k] == 2:
            Ck = C[k]
            kk_, cw_ = kinds[k], cw[k]
            for y in range(ny):
                for z in range(nz):
                    j = y * nz + z
                    c = C[k, x, y, z]
                    out = _minmod_out(Ck, u, x, y, z, nx, ny, nz, Dk, kk_, cw_)
                    s = src[k, x, y, z]
                    if incompressible:
                        s += c * div_h(u, x, y, z, nx, ny, nz, px, py, pz)
                    src[k, x, y, z] = 0.0
                    cn = c - out + s
                    Cn[k, x, y, z] = cn
                    _buoy_sums(R, j, bk, cref, c, cn)
            continue
        up = scheme[k] == 1
        kk = (kinds[k, 0], kinds[k, 1], kinds[k, 2], kinds[k, 3], kinds[k, 4], kinds[k, 5])
        ww = (cw[k, 0], cw[k, 1], cw[k, 2], cw[k, 3], cw[k, 4], cw[k, 5])
        for y in range(ny):
            if flat and 0 < y < ny - 1:
                continue
            yp, ym, myp, mym = YI[0, y], YI[1, y], YM[0, y], YM[1, y]
            for z in range(nz):
                j = y * nz + z
                c, cn = _species_cell(C3, u3, s3, Cn3, k, x, j, xp, xm, yp * nz + z, ym * nz + z,
                                      y * nz + ZI[0, z], y * nz + ZI[1, z], mxp, mxm, myp, mym, ZM[0, z], ZM[1, z],
                                      Dk, up, kk, ww, incompressible)
                _buoy_sums(R, j, bk, cref, c, cn)
        if flat:
            for ji in range(nz, nyz - nz):
                j = uint64(ji)
                c, cn = _species_cell(C3, u3, s3, Cn3, k, x, j, xp, xm, j + uint64(nz), j - uint64(nz),
                                      j + uint64(1), j - uint64(1), mxp, mxm, 1.0, 1.0, MZ[0, j], MZ[1, j],
                                      Dk, up, kk, ww, incompressible)
                _buoy_sums(R, j, bk, cref, c, cn)
    if buoyancy == BUOYANCY_PLANE_MEAN:
        for z in range(nz):
            P[x, z] = 0.0
        for y in range(ny):
            for z in range(nz):
                P[x, z] += R[1, y * nz + z]
    for ji in range(nyz):
        j = uint64(ji)
        F3[0, x, j] = 0.0
        F3[1, x, j] = 0.0
        F3[2, x, j] = 0.0
        if buoyancy == BUOYANCY_FIXED:
            F3[2, x, j] -= g * R[0, j]
        elif buoyancy == BUOYANCY_PLANE_MEAN:
            F3[2, x, j] -= g * (R[0, j] - mean[j])
        if has_ext:
            F3[0, x, j] += ext[0]
            F3[1, x, j] += ext[1]
            F3[2, x, j] += ext[2]


@njit(cache=True)
def neighbour_table(n, periodic):
    """idx[0, i], idx[1, i]: the neighbours i + 1, i - 1 of cell i (wrapped if periodic, the cell itself
    at a wall); mask[., i] = 1.0 where there is a neighbour, 0.0 at a wall face.  (Computed before the
    parallel loop: conditionally reassigned indices inside a prange body were mistyped by Numba 0.68.)"""
    idx = np.empty((2, n), np.int64)
    mask = np.empty((2, n))
    for i in range(n):
        for s in range(2):
            j = i + 1 if s == 0 else i - 1
            if 0 <= j < n:
                idx[s, i], mask[s, i] = j, 1.0
            elif periodic:
                idx[s, i], mask[s, i] = j % n, 1.0
            else:
                idx[s, i], mask[s, i] = i, 0.0
    return idx, mask


@njit(parallel=True, cache=True)
def species_pass(C, Cn, u, src, D, scheme, kinds, cw, incompressible, px, py, pz,
                 buoyancy, beta, C_ref, g, mean, F, ext, has_ext, P):
    """One pass over the cells doing what the engine's step does to the species and the force
    before its couplers add theirs, with the same arithmetic in the same order (bit-identical):

    * the force F = 0 + buoyancy(C) (+ ext if has_ext), overwritten (the couplers' force is added
      afterwards, as in _one_step); buoyancy 0: none, 1: F_z -= g sum beta_i (C_i - C_ref_i),
      2: F_z -= g (d - mean[z]), d = sum beta_i C_i;
    * the incompressible correction source += C div_h(u) (sheet.incompressible), if asked;
    * the ADR update Cn = C - div(flux) + source of every species (scheme[k]: 0 central, 1 upwind,
      2 minmod); the source is consumed (src is zero afterwards);
    * P[x, z] = the plane row sums of the new concentrations (plane_row_sums(Cn)), for the next
      step's plane means (buoyancy 2 only).

    Plane by plane (_species_plane), with branch-free inner loops."""
    ns, nx, ny, nz = C.shape
    XI, XM = neighbour_table(nx, px)
    YI, YM = neighbour_table(ny, py)
    ZI, ZM = neighbour_table(nz, pz)
    MZ = np.empty((2, ny * nz))
    meanj = np.empty(ny * nz)
    for y in range(ny):
        for z in range(nz):
            MZ[0, y * nz + z] = ZM[0, z]
            MZ[1, y * nz + z] = ZM[1, z]
            meanj[y * nz + z] = mean[z]
    nb = (XI, XM, YI, YM, ZI, ZM, MZ)
    for x in prange(nx):
        _species_plane(x, C, Cn, u, src, D, scheme, kinds, cw, incompressible, px, py, pz,
                       buoyancy, beta, C_ref, g, meanj, F, ext, has_ext, P, nb)


def reference_species_pass(C, u, src, D, scheme, kinds, cw, incompressible, periodic, buoyancy, beta, C_ref, g,
                           ext):
    """Numpy reference of species_pass: returns (Cn, F) from the references of its parts."""
    from .sheet.incompressible import divergence_reference

    src = src.copy()
    if incompressible:
        src += C * divergence_reference(u, periodic)[None]
    Cn = np.empty_like(C)
    for k in range(C.shape[0]):
        if scheme[k] == 2:
            Cn[k] = reference_adr_update_minmod(C[k], u, src[k], D[k], kinds[k], cw[k])
        else:
            Cn[k] = reference_adr_update(C[k], u, src[k], D[k], scheme[k] == 1, kinds[k], cw[k])
    F = np.zeros((3,) + C.shape[1:])
    if buoyancy == BUOYANCY_FIXED:
        F[2] -= g * np.tensordot(beta, C - np.asarray(C_ref)[:, None, None, None], axes=(0, 0))
    elif buoyancy == BUOYANCY_PLANE_MEAN:
        d = np.tensordot(beta, C, axes=(0, 0))
        F[2] -= g * (d - d.mean(axis=(0, 1), keepdims=True))
    return Cn, F + np.asarray(ext, float).reshape(3, 1, 1, 1)

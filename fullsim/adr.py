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
from numba import njit, prange

FACES = ("x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi")
ZERO_FLUX, FIXED, PERIODIC = 0, 1, 2


@njit(inline="always")
def face_flux(cl, cr, ul, ur, D, upwind):
    """Flux from the left cell to the right cell through their shared face."""
    uf = 0.5 * (ul + ur)
    if upwind:
        cf = cl if uf > 0.0 else cr
    else:
        cf = 0.5 * (cl + cr)
    return uf * cf - D * (cr - cl)


@njit(inline="always")
def wall_flux_out(c, kind, cw, D):
    """Outward flux through a wall face (advection vanishes: u = 0 on the wall)."""
    if kind == FIXED:
        return -2.0 * D * (cw - c)
    return 0.0


@njit(parallel=True, cache=True)
def adr_update(C, Cn, u, src, D, upwind, kinds, cw):
    """Cn = C - div(flux) + src for one species. kinds, cw: (6,) face kinds and fixed values."""
    nx, ny, nz = C.shape
    for x in prange(nx):
        for y in range(ny):
            for z in range(nz):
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
                Cn[x, y, z] = c - out + src[x, y, z]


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


@njit(parallel=True, cache=True)
def adr_update_minmod(C, Cn, u, src, D, kinds, cw):
    """As adr_update, with the face value from a minmod-limited linear reconstruction on the upwind
    side (second order where smooth, no new extrema at high cell Peclet numbers)."""
    nx, ny, nz = C.shape
    for x in prange(nx):
        for y in range(ny):
            for z in range(nz):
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
                Cn[x, y, z] = c - out + src[x, y, z]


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

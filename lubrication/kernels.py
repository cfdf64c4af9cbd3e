"""Numba kernels for the discretised eqns (23)-(24): right-hand side, Jacobian, DAE residual.

Each kernel takes the stencil arrays of a :class:`~lubrication.discretisation.Discretisation`
(``disc.arrays()``) as arguments, so one compiled kernel serves every grid and scene
(``cache=True`` keeps the compiled code between processes).  The readable numpy version of
the same equations is :mod:`lubrication.reference`; ``tests/lubrication`` checks they agree.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["rhs_ode", "jac_ode", "residual_dae", "jac_to_csc", "jac_to_dense"]

_RA, _B, _D, _Q, _E, _CI, _KMCI, _G, _DX, _EPS, _R0, _OM, _CS = range(13)


@nb.njit(cache=True, inline="always")
def inv_mobility_face(a, b, G):
    """Exact mean of 1/M = h^-3 + (G - h)^-3 over [a, b] (finite as a -> b)."""
    ga = G - a
    gb = G - b
    return (a + b) / (2.0 * a * a * b * b) + (ga + gb) / (2.0 * ga * ga * gb * gb)


@nb.njit(cache=True, inline="always")
def dinv_mobility_da(a, b, G):
    ga = G - a
    gb = G - b
    return (-1.0 / (2.0 * a * a * b * b) - 1.0 / (a * a * a * b)
            + 1.0 / (2.0 * ga * ga * gb * gb) + 1.0 / (ga * ga * ga * gb))


@nb.njit(cache=True, inline="always")
def contact_pressure(h, eps, r0, om):
    """Optional wall repulsion Pi(h) = -dU/dh of the Morse form of eqn (1),
    U = eps (1 - exp(-om (h - r0)))^2 for h < r0 (0 beyond): a disjoining pressure."""
    if eps == 0.0 or h >= r0:
        return 0.0
    s = np.exp(-om * (h - r0))
    return 2.0 * eps * om * s * (s - 1.0)


@nb.njit(cache=True, inline="always")
def dcontact_pressure(h, eps, r0, om):
    if eps == 0.0 or h >= r0:
        return 0.0
    s = np.exp(-om * (h - r0))
    return -2.0 * eps * om * om * s * (2.0 * s - 1.0)


@nb.njit(cache=True, inline="always")
def reaction(c, ci, km_ci):
    """Michaelis-Menten depletion rate factor of eqn (24), with the '+Q' sign (see model)."""
    return (ci - c) / (km_ci - c)


@nb.njit(cache=True)
def _face_values(h, win, coef, f):
    h5 = 0.0
    hx = 0.0
    hf = 0.0
    hl = 0.0
    hr = 0.0
    for k in range(win.shape[1]):
        v = h[win[f, k]]
        h5 += coef[0, f, k] * v
        hx += coef[1, f, k] * v
        hf += coef[2, f, k] * v
        hl += coef[3, f, k] * v
        hr += coef[4, f, k] * v
    return h5, hx, hf, hl, hr


@nb.njit(cache=True, inline="always")
def _face_drive(h, c, win, coef, cl, cr, par, f):
    """Everything in the face flux but the bending term:
    (h5, hx, hf, hl, hr, cf, cx, -Ra (2e (cs - c) h_x + c_x (1 - e h)) - d/dx Pi(h)), cs the sheet's buoyancy."""
    Ra, e, cs, dx = par[_RA], par[_E], par[_CS], par[_DX]
    eps, r0, om = par[_EPS], par[_R0], par[_OM]
    h5, hx, hf, hl, hr = _face_values(h, win, coef, f)
    cf = 0.5 * (c[cl[f]] + c[cr[f]])
    cx = (c[cr[f]] - c[cl[f]]) / dx
    drive = -Ra * (2.0 * e * (cs - cf) * hx + cx * (1.0 - e * hf))
    drive -= (contact_pressure(hr, eps, r0, om) - contact_pressure(hl, eps, r0, om)) / dx
    return h5, hx, hf, hl, hr, cf, cx, drive


@nb.njit(cache=True)
def _chamber_rhs(c, out, c_idx, par, frac, periodic):
    n_c = c.size
    D, Q, ci, km_ci, dx = par[_D], par[_Q], par[_CI], par[_KMCI], par[_DX]
    inv_dx2 = 1.0 / (dx * dx)
    for j in range(n_c):
        if periodic:
            cm = c[(j - 1) % n_c]
            cp = c[(j + 1) % n_c]
        else:
            cm = c[j - 1] if j > 0 else c[j]          # zero flux at the chamber walls
            cp = c[j + 1] if j < n_c - 1 else c[j]
        r = D * (cp - 2.0 * c[j] + cm) * inv_dx2
        if frac[j] > 0.0:
            r += Q * frac[j] * reaction(c[j], ci, km_ci)
        out[c_idx[j]] = r


@nb.njit(cache=True)
def rhs_ode(y, ydot, par, c_idx, h_idx, win, coef, cl, cr, frac, periodic):
    """ydot = f(y) for the ODE form (unknowns c, h)."""
    n_s = h_idx.size
    nf = win.shape[0]
    B, G, dx = par[_B], par[_G], par[_DX]
    h = y[h_idx]
    c = y[c_idx]
    _chamber_rhs(c, ydot, c_idx, par, frac, periodic)
    q = np.empty(nf)
    for f in range(nf):
        h5, hx, hf, hl, hr, cf, cx, drive = _face_drive(h, c, win, coef, cl, cr, par, f)
        q[f] = (B * h5 + drive) / inv_mobility_face(hl, hr, G)
    for i in range(n_s):
        ydot[h_idx[i]] = (q[(i + 1) % nf] - q[i]) / dx


@nb.njit(cache=True, inline="always")
def _add(J, cols, r, col, v):
    for s in range(cols.shape[1]):
        if cols[r, s] == col:
            J[r, s] += v
            return
    raise IndexError("Jacobian entry outside the sparsity pattern")


@nb.njit(cache=True)
def jac_ode(y, J, cols, par, c_idx, h_idx, win, coef, cl, cr, frac, periodic):
    """Analytic Jacobian d ydot / d y of :func:`rhs_ode`, in row-slot form J[row, slot]."""
    n_s = h_idx.size
    n_c = c_idx.size
    nf = win.shape[0]
    Ra, B, D, Q, e = par[_RA], par[_B], par[_D], par[_Q], par[_E]
    ci, km_ci, G, dx, cs = par[_CI], par[_KMCI], par[_G], par[_DX], par[_CS]
    eps, r0, om = par[_EPS], par[_R0], par[_OM]
    J[:, :] = 0.0
    h = y[h_idx]
    c = y[c_idx]
    inv_dx2 = 1.0 / (dx * dx)
    for j in range(n_c):
        r = c_idx[j]
        if periodic:
            jm = (j - 1) % n_c
            jp = (j + 1) % n_c
        else:
            jm = j - 1 if j > 0 else j
            jp = j + 1 if j < n_c - 1 else j
        _add(J, cols, r, c_idx[jm], D * inv_dx2)
        _add(J, cols, r, c_idx[jp], D * inv_dx2)
        d = -2.0 * D * inv_dx2
        if frac[j] > 0.0:
            den = km_ci - c[j]
            d += Q * frac[j] * (ci - km_ci) / (den * den)
        _add(J, cols, r, r, d)
    dq = np.empty(win.shape[1])
    for f in range(nf):
        h5, hx, hf, hl, hr, cf, cx, drive = _face_drive(h, c, win, coef, cl, cr, par, f)
        phi = B * h5 + drive
        dpl = dcontact_pressure(hl, eps, r0, om) / dx
        dpr = dcontact_pressure(hr, eps, r0, om) / dx
        W = inv_mobility_face(hl, hr, G)
        M = 1.0 / W
        dWa = dinv_mobility_da(hl, hr, G)
        dWb = dinv_mobility_da(hr, hl, G)
        for k in range(win.shape[1]):
            dphi = (B * coef[0, f, k]
                    - Ra * (2.0 * e * (cs - cf) * coef[1, f, k] - e * cx * coef[2, f, k])
                    - dpr * coef[4, f, k] + dpl * coef[3, f, k])
            dq[k] = -M * M * (dWa * coef[3, f, k] + dWb * coef[4, f, k]) * phi + M * dphi
        dq_cf = M * 2.0 * Ra * e * hx            # d q / d c_face
        dq_cx = -M * Ra * (1.0 - e * hf)         # d q / d c_x
        # face f is the right face of cell f-1 and the left face of cell f
        for side in range(2):
            i = f - 1 if side == 0 else f
            if periodic:
                i = i % n_s
            elif i < 0 or i >= n_s:
                continue
            sgn = (1.0 if side == 0 else -1.0) / dx
            r = h_idx[i]
            for k in range(win.shape[1]):
                if dq[k] != 0.0:
                    _add(J, cols, r, h_idx[win[f, k]], sgn * dq[k])
            _add(J, cols, r, c_idx[cl[f]], sgn * (0.5 * dq_cf - dq_cx / dx))
            _add(J, cols, r, c_idx[cr[f]], sgn * (0.5 * dq_cf + dq_cx / dx))


@nb.njit(cache=True)
def residual_dae(y, yp, res, par, c_idx, h_idx, p_idx, win, coef, cl, cr, frac, periodic,
                 p_win, p_coef, pl, pr, psign):
    """IDA residual F(y, y') = 0 for the DAE form: p = B h_xxxx is an algebraic unknown."""
    n_s = h_idx.size
    nf = win.shape[0]
    G, dx = par[_G], par[_DX]
    h = y[h_idx]
    c = y[c_idx]
    p = y[p_idx]
    _chamber_rhs(c, res, c_idx, par, frac, periodic)
    for j in range(c_idx.size):
        res[c_idx[j]] = yp[c_idx[j]] - res[c_idx[j]]
    q = np.empty(nf)
    for f in range(nf):
        h5, hx, hf, hl, hr, cf, cx, drive = _face_drive(h, c, win, coef, cl, cr, par, f)
        bend = (psign[1, f] * p[pr[f]] - psign[0, f] * p[pl[f]]) / dx   # B h_xxxxx
        q[f] = (bend + drive) / inv_mobility_face(hl, hr, G)
    for i in range(n_s):
        res[h_idx[i]] = yp[h_idx[i]] - (q[(i + 1) % nf] - q[i]) / dx
        s = 0.0
        for k in range(p_win.shape[1]):
            s += p_coef[i, k] * h[p_win[i, k]]
        res[p_idx[i]] = p[i] - s


@nb.njit(cache=True)
def jac_to_csc(J, pos, data):
    for r in range(J.shape[0]):
        for s in range(J.shape[1]):
            if pos[r, s] >= 0:
                data[pos[r, s]] = J[r, s]


@nb.njit(cache=True)
def jac_to_dense(J, cols, out):
    for r in range(J.shape[0]):
        for s in range(J.shape[1]):
            if cols[r, s] >= 0:
                out[r, cols[r, s]] = J[r, s]


@nb.njit(cache=True)
def sheet_extremes(y, h_idx):
    """(min h, argmin, max h, argmax) over the sheet cells."""
    lo = np.inf
    hi = -np.inf
    ilo = 0
    ihi = 0
    for i in range(h_idx.size):
        v = y[h_idx[i]]
        if v < lo:
            lo = v
            ilo = i
        if v > hi:
            hi = v
            ihi = i
    return lo, ilo, hi, ihi

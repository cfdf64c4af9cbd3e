"""Plain numpy reference of the discretised eqns (23)-(24), written for reading, not speed.

It builds the ghost cells explicitly from the end conditions (21) instead of using the
pre-eliminated stencils of :class:`~lubrication.discretisation.Discretisation`, so the
agreement test with :func:`lubrication.kernels.rhs_ode` checks both.
"""

from __future__ import annotations

import numpy as np

from .discretisation import Discretisation

__all__ = ["rhs_reference", "sheet_flux_reference", "ghost_extend"]


def ghost_extend(h: np.ndarray, periodic: bool) -> np.ndarray:
    """h with three ghost cells on each side (free ends: h_xx = h_xxx = h_xxxx = 0)."""
    if periodic:
        return np.concatenate([h[-3:], h, h[:3]])
    h0, h1, h2 = h[0], h[1], h[2]
    n0, n1, n2 = h[-1], h[-2], h[-3]
    left = [3 * h0 - h1 - h2, 3 * h0 - 2 * h1, 2 * h0 - h1]
    right = [2 * n0 - n1, 3 * n0 - 2 * n1, 3 * n0 - n1 - n2]
    return np.concatenate([left, h, right])


def sheet_flux_reference(disc: Discretisation, h: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Face fluxes q = M_face (B h_xxxxx - Ra (2e (ci - c) h_x + c_x (1 - e h)))."""
    m, dx = disc.model, disc.dx
    e, G = m.h0_over_H, m.ceiling
    he = ghost_extend(h, disc.periodic)
    nf = disc.n_faces
    # face f sits between extended cells f+2 and f+3
    hl, hr = he[2:2 + nf], he[3:3 + nf]
    h5 = sum(w * he[k:k + nf] for k, w in enumerate([-1, 5, -10, 10, -5, 1])) / dx**5
    hx = (hr - hl) / dx
    hf = 0.5 * (hl + hr)
    cl, cr = c[disc.face_cl], c[disc.face_cr]
    cf = 0.5 * (cl + cr)
    cx = (cr - cl) / dx
    phi = m.B * h5 - m.Ra * (2 * e * (m.buoyancy_over_C0 - cf) * hx + cx * (1 - e * hf))
    phi -= (_contact_pressure(m, hr) - _contact_pressure(m, hl)) / dx
    gl, gr = G - hl, G - hr
    inv_M = (hl + hr) / (2 * hl**2 * hr**2) + (gl + gr) / (2 * gl**2 * gr**2)
    return phi / inv_M


def _contact_pressure(m, h):
    """Pi(h) = -dU/dh for the Morse wall repulsion U = eps (1 - exp(-w (h - r0)))^2, h < r0."""
    if m.contact_strength == 0:
        return np.zeros_like(h)
    s = np.exp(-m.contact_width * (np.minimum(h, m.contact_range) - m.contact_range))
    return np.where(h < m.contact_range,
                    2 * m.contact_strength * m.contact_width * s * (s - 1), 0.0)


def rhs_reference(disc: Discretisation, y: np.ndarray) -> np.ndarray:
    """dy/dt of the ODE form, in the discretisation's state layout."""
    m, dx = disc.model, disc.dx
    h, c = disc.unpack(y)
    q = sheet_flux_reference(disc, h, c)
    dh = (np.roll(q, -1)[:disc.n_sheet] - q[:disc.n_sheet]) / dx if disc.periodic \
        else np.diff(q) / dx
    if disc.periodic:
        cm, cp = np.roll(c, 1), np.roll(c, -1)
    else:
        cm = np.concatenate([c[:1], c[:-1]])
        cp = np.concatenate([c[1:], c[-1:]])
    ci, km_ci = m.cini_over_C0, m.KM_over_C0 + m.cini_over_C0
    dc = m.D * (cp - 2 * c + cm) / dx**2 + m.Q * disc.patch_fraction * (ci - c) / (km_ci - c)
    out = np.empty(disc.size)
    out[disc.h_index] = dh
    out[disc.c_index] = dc
    return out

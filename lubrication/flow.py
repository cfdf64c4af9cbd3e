"""Flow above and below the sheet from h~ and c~ at one instant, eqns (15)-(18).

Lubrication flow is invariant under separate stretches of x and z, so we evaluate the
dimensional formulas with mu = 1, L = 1, h0 = 1, tau = 1: then H = 1/e, F = 12 B and
g rho beta C0 = 24 Ra e (from eqn 25), c = c_ini/C0 - c~ in units of C0, x in units of L,
z in units of h0, u in units of L/tau and w in units of h0/tau.  (Check: eqn (19) with these
values is eqn (23).)

Returned on the sheet cells only: the flow beside the sheet ends is outside the model.
The stream function psi (u = psi_z, w = -psi_x) is zero on the bottom wall and on the
ceiling, which is exactly the zero-net-flux condition that fixes p0_x in eqn (18).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .discretisation import Discretisation
from .reference import ghost_extend, sheet_flux_reference

__all__ = ["Flow", "reconstruct_flow"]


@dataclass(frozen=True)
class Flow:
    x: np.ndarray           # [n_x] sheet cell centres, x/L
    h: np.ndarray           # [n_x] sheet height h~
    z_below: np.ndarray     # [n_x, n_z] z/h0 from 0 to h~
    z_above: np.ndarray     # [n_x, n_z] z/h0 from h~ to H/h0
    u_below: np.ndarray
    w_below: np.ndarray
    psi_below: np.ndarray
    u_above: np.ndarray
    w_above: np.ndarray
    psi_above: np.ndarray
    sheet_flux: np.ndarray  # psi at the sheet: volume flux under it, [n_x]

    def arrays(self, prefix: str = "flow_") -> dict:
        return {prefix + k: getattr(self, k) for k in self.__dataclass_fields__}


def _centre_derivatives(disc: Discretisation, h, c):
    dx = disc.dx
    he = ghost_extend(h, disc.periodic)
    n = disc.n_sheet
    nf = disc.n_faces
    h5_face = sum(w * he[k:k + nf] for k, w in enumerate([-1, 5, -10, 10, -5, 1])) / dx**5
    if disc.periodic:
        h5 = 0.5 * (h5_face + np.roll(h5_face, -1))
    else:
        h5 = 0.5 * (h5_face[:-1] + h5_face[1:])
    hx = (he[4:4 + n] - he[2:2 + n]) / (2 * dx)
    j = disc.j0 + np.arange(n)
    n_c = disc.n_chamber
    if disc.periodic:
        jm, jp = (j - 1) % n_c, (j + 1) % n_c
    else:
        jm, jp = np.clip(j - 1, 0, n_c - 1), np.clip(j + 1, 0, n_c - 1)
    cx = (c[jp] - c[jm]) / ((jp - jm) * dx)
    return h5, hx, c[j], cx


def reconstruct_flow(disc: Discretisation, h: np.ndarray, c_depletion: np.ndarray,
                     n_z: int = 41) -> Flow:
    m = disc.model
    e = m.h0_over_H
    H = 1.0 / e
    F = 12.0 * m.B
    G1 = 24.0 * m.Ra * e
    h5, hx, cd, cdx = _centre_derivatives(disc, h, c_depletion)
    c = m.cini_over_C0 - cd           # reactant concentration in units of C0
    cx = -cdx
    # eqn (18)
    p0x = (h**3 * F * h5 + 0.5 * G1 * (-2 * c * h**3 * hx
                                       + cx * (h - H) * (-2 * h**3 + (h - H) ** 3))) \
        / ((h - H) ** 3 - h**3)
    s = np.linspace(0.0, 1.0, n_z)[None, :]
    hh = h[:, None]
    zb = s * hh
    za = hh + s * (H - hh)
    # below, eqn (16b), and its stream function (integral from the bottom wall)
    A = (F * h5 + p0x + G1 * (cx * (H - h) - c * hx))[:, None]
    ub = -(hh - zb) * zb * A / 2.0
    psib = -A / 2.0 * (hh * zb**2 / 2 - zb**3 / 3)
    # above, eqn (16a): u+ = (h - z)(z - H)(a z + b) / 6 with
    a = (G1 * cx)[:, None]
    b = (G1 * cx * (h - 2 * H) - 3 * p0x)[:, None]

    def antider(z):  # integral of (h - z)(z - H)(a z + b) dz
        return (-a * z**4 / 4 + (a * (hh + H) - b) * z**3 / 3
                + (b * (hh + H) - a * hh * H) * z**2 / 2 - b * hh * H * z)

    ua = (hh - za) * (za - H) * (a * za + b) / 6.0
    psia = -(antider(H) - antider(za)) / 6.0
    # w = -d psi / dx at fixed z, eqn (17): evaluate psi on the neighbours' z-levels
    wb = _w_from_psi(disc, h, zb, lambda i, z: -(A[i] / 2.0) * (hh[i] * z**2 / 2 - z**3 / 3))

    def psi_above_at(i, z):
        zz = z
        aa, bb, h_i = a[i], b[i], hh[i]

        def F_(z_):
            return (-aa * z_**4 / 4 + (aa * (h_i + H) - bb) * z_**3 / 3
                    + (bb * (h_i + H) - aa * h_i * H) * z_**2 / 2 - bb * h_i * H * z_)
        return -(F_(H) - F_(zz)) / 6.0

    wa = _w_from_psi(disc, h, za, psi_above_at)
    return Flow(x=disc.x.copy(), h=h.copy(), z_below=zb, z_above=za, u_below=ub, w_below=wb,
                psi_below=psib, u_above=ua, w_above=wa, psi_above=psia,
                sheet_flux=psib[:, -1].copy())


def _w_from_psi(disc, h, z, psi_at):
    """w = -d psi/dx at fixed z, by central differences of the neighbours' psi(z)."""
    n = h.size
    dx = disc.dx
    w = np.zeros_like(z)
    for i in range(n):
        il, ir = max(i - 1, 0), min(i + 1, n - 1)
        w[i] = -(psi_at(ir, z[i]) - psi_at(il, z[i])) / ((ir - il) * dx)
    return w


def sheet_flux_at_centres(disc: Discretisation, h, c_depletion) -> np.ndarray:
    """The solver's face flux q, averaged to cell centres (for cross-checks)."""
    q = sheet_flux_reference(disc, h, c_depletion)
    return 0.5 * (q[:-1] + q[1:])

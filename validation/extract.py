"""Quantities of the paper's Fig 6 / Fig 8 comparison, extracted from a 3D (fullsim) state.

Geometry of the 3D engine (docs/fullsim-api.md): lattice units, cell (i, j, k) centred at
(i + 1/2, j + 1/2, k + 1/2), walls at x = 0 and x = nx (same for y, z), z vertical.  So the
chamber length is L = nx (x/L from the left wall = x / nx) and the chamber height is nz.

* ``depth_averaged_depletion``: the reactant concentration averaged over the whole chamber
  height (the lubrication model's c is depth averaged, its eqn (24)), in the plane y = y_mid
  (linear interpolation between the two cell centres around it), converted to the lubrication
  variable c~ = (c_ini - c) / C0 with the lubrication model's concentration scale C0 and the
  3D run's initial concentration c_ini.
* ``sheet_midline_profile``: the sheet's node heights above the bottom wall along the row of
  the sheet at y = y_mid (linear interpolation in y between the two node rows around it),
  divided by the initial height h0 of the 3D sheet, on x / L.
"""
from __future__ import annotations

import numpy as np

__all__ = ["depth_averaged_depletion", "sheet_midline_profile", "interpolate_in_y"]


def _positive(name, v):
    if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {v!r}; must be a finite number > 0")


def interpolate_in_y(field, y):
    """field[nx, ny, nz] (cell-centred) -> field[nx, nz] at y (lattice units, walls at 0 and ny).

    Linear between the two cell centres that bracket y; y must lie between the first and the
    last cell centre (0.5 <= y <= ny - 0.5)."""
    ny = field.shape[1]
    if not (np.isfinite(y) and 0.5 <= y <= ny - 0.5):
        raise ValueError(f"y_mid = {y!r}; must lie between the first and last cell centre "
                         f"(0.5 .. {ny - 0.5}) for ny = {ny}")
    s = y - 0.5
    j0 = min(int(np.floor(s)), ny - 2) if ny > 1 else 0
    w = s - j0
    if ny == 1:
        return field[:, 0, :].copy()
    return (1.0 - w) * field[:, j0, :] + w * field[:, j0 + 1, :]


def depth_averaged_depletion(conc, c_ini, C0, y_mid=None):
    """c~(x) = (c_ini - <c>_z(x, y_mid)) / C0 from one species' field conc[nx, ny, nz] (mol/m^3).

    Returns (x_over_L, c_tilde): x_over_L the cell centres (i + 1/2) / nx.  y_mid defaults to the
    mid-plane ny / 2.  The depth average is the mean over all nz cells (midpoint rule over the
    chamber height 0 .. nz)."""
    conc = np.asarray(conc, dtype=float)
    if conc.ndim != 3:
        raise ValueError(f"conc has shape {conc.shape}; need one species' field [nx, ny, nz]")
    if not np.isfinite(conc).all():
        raise ValueError("conc contains non-finite values")
    _positive("C0", C0)
    if not (np.isfinite(c_ini) and c_ini >= 0):
        raise ValueError(f"c_ini = {c_ini!r}; must be a finite concentration >= 0 (mol/m^3)")
    nx, ny, _ = conc.shape
    y = 0.5 * ny if y_mid is None else float(y_mid)
    plane = interpolate_in_y(conc, y)          # [nx, nz]
    c_avg = plane.mean(axis=1)
    x = (np.arange(nx) + 0.5) / nx
    return x, (c_ini - c_avg) / C0


def flow_plane(u, conc, c_ini, y_mid, velocity_scale):
    """The flow in the vertical plane y = y_mid at the cell centres: x/L, z/H (1-D), u_x and u_z
    (m/s, u in lattice units times velocity_scale = dx/dt) and the depletion c_ini - c (mol/m^3),
    each [nx, nz], linearly interpolated in y (interpolate_in_y)."""
    u = np.asarray(u, dtype=float)
    if u.ndim != 4 or u.shape[0] != 3:
        raise ValueError(f"u has shape {u.shape}; need [3, nx, ny, nz]")
    nx, _, nz = u.shape[1:]
    return dict(x=(np.arange(nx) + 0.5) / nx, z=(np.arange(nz) + 0.5) / nz,
                ux=interpolate_in_y(u[0], y_mid) * velocity_scale, uz=interpolate_in_y(u[2], y_mid) * velocity_scale,
                depletion=c_ini - interpolate_in_y(np.asarray(conc, dtype=float), y_mid))


def sheet_midline_profile(positions, nodes, h0, length, y_mid):
    """Sheet profile along its mid-line: (x_over_L, h_tilde) per node column i.

    positions[n_i * n_j, 3] in lattice units (node (i, j) at index i * n_j + j, as
    fullsim.sheet.network.flat_positions), nodes = (n_i, n_j), h0 the initial node height
    above the bottom wall z = 0, length the chamber length L (= nx), y_mid the mid-line (lattice
    units).  For each column the node heights z and x positions are interpolated linearly in y
    to y_mid; h~ = z / h0."""
    pos = np.asarray(positions, dtype=float)
    try:
        n_i, n_j = (int(n) for n in nodes)
    except (TypeError, ValueError):
        raise ValueError(f"nodes = {nodes!r}; need (n_i, n_j)") from None
    if n_i < 2 or n_j < 1:
        raise ValueError(f"nodes = {nodes!r}; need n_i >= 2 and n_j >= 1")
    if pos.shape != (n_i * n_j, 3):
        raise ValueError(f"positions has shape {pos.shape}; nodes = {nodes} needs ({n_i * n_j}, 3)")
    if not np.isfinite(pos).all():
        raise ValueError("positions contain non-finite values")
    _positive("h0", h0)
    _positive("length", length)
    p = pos.reshape(n_i, n_j, 3)
    x = np.empty(n_i)
    z = np.empty(n_i)
    for i in range(n_i):
        y = p[i, :, 1]
        order = np.argsort(y)
        ys = y[order]
        if n_j > 1 and not (ys[0] <= y_mid <= ys[-1]):
            raise ValueError(f"y_mid = {y_mid!r} is outside node column {i} (y = {ys[0]:.4g} .. {ys[-1]:.4g})")
        x[i] = np.interp(y_mid, ys, p[i, order, 0])
        z[i] = np.interp(y_mid, ys, p[i, order, 2])
    return x / length, z / h0

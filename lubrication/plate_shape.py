"""The plate's sheet in the 3D model's words: h~ sampled on the 3D sheet's node grid and named by
``fullsim.sheet.shape.classify`` (dome, bowl, roll, wing, saddle, ...), so that a 2D twin and its 3D scene are
compared word for word.

The nodes are the 3D scene's (its [sheet] nodes, spacing and centre); h~ is interpolated bilinearly from
the plate's cell centres (extrapolated linearly to the sheet's edge nodes). A node's height is h~ h0 in dx,
h0 the 3D sheet's start height (initial_height_r0 x the wall's r0, as lubrication.params.from_3d_scene takes
it), and the rest height given to the classifier is h0 itself: the plate's sheet rests at h~ = 1.
"""
from __future__ import annotations

import numpy as np

__all__ = ["node_positions", "plate_h_from_nodes", "shape_of"]


def _sheet_nodes(layout: str):
    from fullsim.scene import load_scene
    from fullsim.sheet.section import OUTPUT_KEYS
    from fullsim.sheet.spec import parse_sheet, wall_r0

    cfg = load_scene(layout)
    nx, ny, _ = (int(n) for n in cfg["domain"]["shape"])
    dx = float(cfg["domain"]["dx"])
    spec = parse_sheet({k: v for k, v in cfg["sheet"].items() if k not in OUTPUT_KEYS})
    n_i, n_j = (int(n) for n in spec.nodes)
    b0 = float(spec.spacing_dx)
    cx, cy = spec.centre_xy if spec.centre_xy is not None else (0.5 * nx * dx, 0.5 * ny * dx)
    xs = cx / dx + (np.arange(n_i) - 0.5 * (n_i - 1)) * b0       # in dx
    ys = cy / dx + (np.arange(n_j) - 0.5 * (n_j - 1)) * b0
    h0_dx = spec.initial_height_r0 * wall_r0(spec)
    return xs, ys, nx, h0_dx, (n_i, n_j), b0


def node_positions(sol, layout: str, k: int = -1):
    """(positions (n_i n_j, 3) in dx, nodes, rest height in dx, spacing in dx) of the plate solution's sheet at
    output k, on the node grid of the 3D scene ``layout``."""
    from scipy.interpolate import RegularGridInterpolator

    xs, ys, nx, h0_dx, nodes, b0 = _sheet_nodes(layout)
    f = RegularGridInterpolator((sol.x, sol.y), sol.h[k], method="linear", bounds_error=False, fill_value=None)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    h = f(np.stack([X.ravel() / nx, Y.ravel() / nx], axis=1))     # x/L with L = nx dx
    return np.stack([X.ravel(), Y.ravel(), h * h0_dx], axis=1), nodes, h0_dx, b0


def plate_h_from_nodes(positions, layout: str, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The 3D sheet's heights as the plate's h~ on its cells (x, y in L): node_positions' inverse.  Each node
    (i, j) is taken at its place in the flat sheet (its material point), its height z / h0 (z in dx above the
    floor), interpolated bilinearly onto the cell centres (linearly extrapolated beyond the edge nodes).  The
    node's drift in the plane is left out: the plate's h~ is a height over a fixed point of the floor."""
    from scipy.interpolate import RegularGridInterpolator

    xs, ys, nx, h0_dx, (n_i, n_j), _ = _sheet_nodes(layout)
    pos = np.asarray(positions, float)
    if pos.shape != (n_i * n_j, 3):
        raise ValueError(f"positions of shape {pos.shape}: {layout}'s sheet has {n_i} x {n_j} = {n_i * n_j} nodes "
                         f"(expected ({n_i * n_j}, 3))")
    f = RegularGridInterpolator((xs / nx, ys / nx), pos[:, 2].reshape(n_i, n_j) / h0_dx, method="linear",
                                bounds_error=False, fill_value=None)
    X, Y = np.meshgrid(np.asarray(x, float), np.asarray(y, float), indexing="ij")
    return f(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(X.shape)


def shape_of(sol, layout: str, k: int = -1) -> dict:
    """fullsim.sheet.shape.classify of the plate's sheet at output k, on the 3D scene's node grid."""
    from fullsim.sheet.shape import classify

    pos, nodes, r0, b0 = node_positions(sol, layout, k)
    return classify(pos, nodes, r0=r0, b0=b0)

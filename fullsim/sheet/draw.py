"""The sheet drawn as the paper's 3D panels draw it: one module for `python -m paper_figs`, the
gallery (fullsim.tools.gallery) and the movies (fullsim.tools.movie).

A panel (draw_panel) is the sheet in its chamber's box, in true proportions, coloured by the
Gaussian curvature K over a scale fixed for the whole figure (curvature_scale); where the run
recorded the mid-planes (``[sheet] snapshot_fields = "sections"``: sections_*.npz beside each
snapshot), the flow on the planes y = L_y/2 and x = L_x/2 is drawn as black arrows projected on
the back walls y = L_y and x = 0, over the reactant's concentration in colour (draw_sections).
Strips get a side view (draw_side) at one stated z exaggeration (z_exaggeration).

A snapshot here is a dict with ``positions`` (n, 3, lattice units), ``gaussian_curvature`` (n,),
``nodes`` (n_i, n_j) and ``time_s``; lengths are drawn in mm (dx_mm = dx in mm).
"""
from __future__ import annotations

import numpy as np

from .plots import face_curvature, node_curvature

__all__ = ["NICE_FACTORS", "node_K", "sheet_length", "curvature_scale", "z_exaggeration", "draw_sheet",
           "draw_side", "draw_box", "load_sections", "reactant", "draw_sections", "draw_panel", "box_stretch"]

NICE_FACTORS = (1, 2, 5, 10, 20, 50, 100, 200, 500)
ARROW_CELLS = 3.0        # the largest arrow of a panel is this many cells long
ARROW_STRIDE = 2         # an arrow at every second cell of a plane


def node_K(snap, scale):
    """K / scale per node (fullsim.sheet.plots.node_curvature: edge rows show the next row in)."""
    return node_curvature(snap["gaussian_curvature"], snap["nodes"]) / scale


def sheet_length(snap) -> float:
    """The sheet's longer side along its own surface (lattice units): node rows times the median
    spacing of neighbouring nodes (the sheet barely stretches, so this holds when it is folded)."""
    n_i, n_j = snap["nodes"]
    P = snap["positions"].reshape(n_i, n_j, 3)
    b = np.median(np.concatenate([np.linalg.norm(np.diff(P, axis=a), axis=-1).ravel() for a in (0, 1)]))
    return float(b) * (max(n_i, n_j) - 1)


def curvature_scale(snaps) -> float:
    """One K scale for a figure's panels (lattice units): the largest interior |K| among them, but
    no less than (2 / L)^2, the K of a sphere of radius L / 2 for the longest sheet side L (a sheet
    bent into a cap of its own size), so that a nearly flat sheet stays pale beside a folded one
    and in a figure of flat sheets alone."""
    k = max(float(np.abs(node_curvature(s["gaussian_curvature"], s["nodes"])).max()) for s in snaps)
    return max(k, (2.0 / max(sheet_length(s) for s in snaps)) ** 2)


def z_exaggeration(snaps, fraction=0.3) -> int:
    """The largest of NICE_FACTORS with which the highest node of any panel is drawn no taller than
    `fraction` of the longest sheet's x span: one factor for all of a figure's side views."""
    span = max(float(np.ptp(s["positions"][:, 0])) for s in snaps)
    top = max(float(s["positions"][:, 2].max()) for s in snaps)
    fits = [f for f in NICE_FACTORS if f * top <= fraction * span]
    return fits[-1] if fits else 1


def draw_side(ax, snap, dx_mm, exaggeration, title):
    """The sheet seen from the side (x-z): every node row along x, the floor at z = 0; the z axis
    drawn `exaggeration` times its true scale."""
    n_i, n_j = snap["nodes"]
    p = snap["positions"] * dx_mm
    X, Z = p[:, 0].reshape(n_i, n_j), p[:, 2].reshape(n_i, n_j)
    for j in range(n_j):
        ax.plot(X[:, j], Z[:, j], color="0.25", lw=0.6, alpha=0.6)
    mid = n_j // 2
    ax.plot(X[:, mid], Z[:, mid], color="C3", lw=1.2, label=f"middle row (j = {mid})")
    ax.axhline(0.0, color="k", lw=1.0)
    ax.set_aspect(exaggeration)
    ax.set_ylim(0.0, max(Z.max() * 1.15, 1e-9))
    ax.set_xlabel("x (mm)", fontsize=7)
    ax.set_ylabel(f"z (mm), x{exaggeration}", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.legend(fontsize=6, loc="upper right", frameon=False)
    ax.set_title(f"{title}: side view, z drawn {exaggeration} x", fontsize=8)


def draw_box(ax, box_mm):
    """The chamber's twelve edges, (0, 0, 0) to box_mm, in thin grey."""
    Lx, Ly, Lz = box_mm
    for a in (0.0, Lx):
        for b in (0.0, Ly):
            ax.plot([a, a], [b, b], [0.0, Lz], color="0.6", lw=0.5)
    for a in (0.0, Ly):
        for b in (0.0, Lz):
            ax.plot([0.0, Lx], [a, a], [b, b], color="0.6", lw=0.5)
    for a in (0.0, Lx):
        for b in (0.0, Lz):
            ax.plot([a, a], [0.0, Ly], [b, b], color="0.6", lw=0.5)


def draw_sheet(ax, snap, dx_mm, scale, title=None, box_mm=None, zoom=1.0, limits=None, stretch=1.0):
    """The sheet's surface in true proportions, coloured by K / `scale` (`scale` in lattice units).

    box_mm (Lx, Ly, Lz): the axes are the chamber's box and its edges are drawn; else the axes hold
    the sheet (`limits`, {"x", "y", "z"} in mm, fixes them, as a movie's frames need).  stretch: y
    and z drawn that many times their true scale against x (a long strip's box; the caller states
    it).  Returns the colour map's ScalarMappable (K / scale in [-1, 1])."""
    from matplotlib import cm, colors

    n_i, n_j = snap["nodes"]
    p = snap["positions"] * dx_mm
    X, Y, Z = (p[:, q].reshape(n_i, n_j) for q in range(3))
    Kf, _ = face_curvature(snap["gaussian_curvature"], snap["nodes"], scale=scale)
    norm = colors.Normalize(-1.0, 1.0)
    ax.plot_surface(X, Y, Z, facecolors=cm.coolwarm(norm(np.clip(Kf, -1, 1))), rstride=1, cstride=1,
                    linewidth=0.2, edgecolor="k", shade=False)
    if box_mm is not None:
        draw_box(ax, box_mm)
        lim = {"x": (0.0, box_mm[0]), "y": (0.0, box_mm[1]), "z": (0.0, box_mm[2])}
    elif limits is not None:
        lim = limits
    else:     # equal scales on the three axes (the sheet's true proportions), floor at the wall z = 0
        lim = {"x": (X.min(), X.max()), "y": (Y.min(), Y.max()),
               "z": (0.0, max(Z.max(), 0.25 * max(np.ptp(X), np.ptp(Y))))}
    ax.set_xlim(*lim["x"])
    ax.set_ylim(*lim["y"])
    ax.set_zlim(*lim["z"])
    ax.set_box_aspect(tuple(float(np.ptp(lim[k])) * (1.0 if k == "x" else stretch) for k in "xyz"), zoom=zoom)
    ax.set_xlabel("x (mm)", fontsize=7)
    ax.set_ylabel("y (mm)", fontsize=7)
    ax.set_zlabel("z (mm)", fontsize=7)
    ax.tick_params(labelsize=6)
    if np.ptp(lim["y"]) < 0.3 * np.ptp(lim["x"]):       # a strip (Fig 4): only its two edges on the short axis
        ax.set_yticks(list(lim["y"]), [f"{v:.1f}" for v in lim["y"]])
    if title is not None:
        own = float(np.abs(node_K(snap, 1.0)).max())
        ax.set_title(f"{title}\nt = {snap['time_s'] / 60:.1f} min, max|K| = {own / dx_mm**2:.3g} mm$^{{-2}}$",
                     fontsize=8)
    return cm.ScalarMappable(norm=norm, cmap=cm.coolwarm)


def load_sections(snapshot_path):
    """The mid-planes written beside a sheet snapshot (fullsim.export.write_sections), or None."""
    from ..export import sections_path

    p = sections_path(snapshot_path)
    if not p.exists():
        return None
    with np.load(p) as z:
        return {k: z[k] for k in z.files}


def reactant(species) -> int | None:
    """Index of the reactant among `species`: the first that an enzyme of Table 2 consumes
    (H2O2, PNPP, urea), else None."""
    from ..chemistry import ENZYMES, chemical

    substrates = {chemical(e.substrate).name for e in ENZYMES.values()}
    for k, name in enumerate(species):
        try:
            if chemical(str(name)).name in substrates:
                return k
        except (KeyError, ValueError):
            continue
    return None


def _wall_quads(a, b, c_const, axis):
    """Grid corners of the cells of a plane (edges a, b) set on the wall c = c_const: X, Y, Z."""
    A, B = np.meshgrid(a, b, indexing="ij")
    C = np.full_like(A, c_const)
    return (A, C, B) if axis == "y" else (C, A, B)


def draw_sections(ax, sec, dx_mm, cmap="viridis", vlim=None):
    """The flow on the two vertical mid-planes as black arrows projected on the back walls (the
    plane y = L_y/2 on the wall y = L_y, the plane x = L_x/2 on the wall x = 0), over the
    reactant's concentration on the same planes in colour.

    The arrows are the in-plane components (u_x, u_z) and (u_y, u_z) at every ARROW_STRIDE-th cell
    centre, the largest of both planes ARROW_CELLS cells long.  vlim: the colour range (mol/m^3),
    else the planes' own.  Returns {"speed_um_s": the largest in-plane speed of both planes,
    "species": the reactant's name or None, "mappable": its ScalarMappable or None}."""
    from matplotlib import cm, colormaps, colors

    nx, ny, nz = (int(n) for n in sec["shape"])
    Ly = ny * dx_mm
    edges = [np.arange(n + 1) * dx_mm for n in (nx, ny, nz)]
    centres = [(np.arange(n) + 0.5) * dx_mm for n in (nx, ny, nz)]
    out = {"species": None, "mappable": None}
    k = reactant(sec["species"]) if "species" in sec else None
    if k is not None:
        cy, cx = sec["y_mid_conc"][k], sec["x_mid_conc"][k]
        lo, hi = vlim if vlim is not None else (min(cy.min(), cx.min()), max(cy.max(), cx.max()))
        norm = colors.Normalize(float(lo), float(hi) if hi > lo else float(lo) + 1e-12)
        cmap = colormaps[cmap] if isinstance(cmap, str) else cmap
        for conc, (a, b), c_const, axis in ((cy, (edges[0], edges[2]), Ly, "y"), (cx, (edges[1], edges[2]), 0.0, "x")):
            X, Y, Z = _wall_quads(a, b, c_const, axis)
            face = np.zeros(X.shape + (4,))
            face[:-1, :-1] = cmap(norm(conc))
            ax.plot_surface(X, Y, Z, facecolors=face, rstride=1, cstride=1, linewidth=0, shade=False,
                            alpha=0.85, zorder=0)
        out["species"] = str(sec["species"][k])
        out["mappable"] = cm.ScalarMappable(norm=norm, cmap=cmap)
    uy, ux = sec["y_mid_velocity"].astype(float), sec["x_mid_velocity"].astype(float)
    speed = max(float(np.hypot(uy[0], uy[2]).max()), float(np.hypot(ux[1], ux[2]).max()))
    out["speed_um_s"] = speed * 1e6
    if speed > 0:
        s = ARROW_CELLS * dx_mm / speed           # mm per (m/s)
        st = ARROW_STRIDE
        A, B = np.meshgrid(centres[0][::st], centres[2][::st], indexing="ij")
        ax.quiver(A, np.full_like(A, Ly), B, s * uy[0][::st, ::st], 0.0 * A, s * uy[2][::st, ::st],
                  color="k", linewidth=0.7, arrow_length_ratio=0.3)
        A, B = np.meshgrid(centres[1][::st], centres[2][::st], indexing="ij")
        ax.quiver(np.zeros_like(A), A, B, 0.0 * A, s * ux[1][::st, ::st], s * ux[2][::st, ::st],
                  color="k", linewidth=0.7, arrow_length_ratio=0.3)
    return out


def box_stretch(box_cells, most=3.0) -> float:
    """How many times a box's y and z are drawn against its x: 1 for a box no longer than twice its
    width, else up to `most` (Fig 4's 100 x 15 x 15 strip chamber: 3), so a strip is not a line."""
    nx, ny = box_cells[0], box_cells[1]
    return 1.0 if nx <= 2 * ny else float(min(most, nx / (2.0 * ny)))


def draw_panel(ax, snap, dx_mm, kscale, box_cells, title=None, sections=None, zoom=1.0, vlim=None):
    """One 3D panel: the sheet in the chamber's box (box_cells: nx, ny, nz), coloured by K / kscale,
    and the flow and reactant of `sections` (load_sections) where given; a long box's y and z are
    drawn box_stretch times their scale.  Returns (K mappable, draw_sections' dict or None, the
    stretch)."""
    box_mm = tuple(n * dx_mm for n in box_cells)
    flow = draw_sections(ax, sections, dx_mm, vlim=vlim) if sections is not None else None
    stretch = box_stretch(box_cells)
    m = draw_sheet(ax, snap, dx_mm, kscale, title=title, box_mm=box_mm, zoom=zoom, stretch=stretch)
    return m, flow, stretch

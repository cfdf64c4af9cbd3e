"""Plots in the style of the paper's panels (Figs 6-8): c~(x), h~(x) and the flow.

The flow panels are streamlines of the velocity (matplotlib ``streamplot``) on a uniform
(x, z) grid, not contours of the stream function psi.  psi is odd about the middle of a
symmetric scene, so its zero level is the whole line x/L = 0.5, and above the sinking centre
of the sheet it also outlines the weak cell that follows the sheet down (|psi| < 0.5 % of the
vortices' maximum, under a stagnation point near z = 0.4 H on the axis).  Contours of psi at
equally spaced levels drew that one level alone, as a vertical line at x/L = 0.5 with a bump
over the patch; streamlines whose width follows the speed show the same flow without singling
out psi = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .flow import Flow
from .solution import Solution

__all__ = ["FlowGrid", "flow_on_grid", "draw_streamlines", "draw_velocities", "draw_gap_profiles",
           "flow_figure", "wrap_title", "plot_profiles", "plot_flow", "plot_sweep", "TIME_COLOURS"]

TIME_COLOURS = ("tab:red", "tab:blue", "tab:green")   # the paper's three times (Fig 6 caption)

# exact degree in z of each reconstructed column (eqns 16-17): u+ cubic, psi+ and so
# w+ = -psi+_x quartic, u- quadratic, psi- and w- cubic
_DEGREE = {"u_above": 3, "w_above": 4, "u_below": 2, "w_below": 3}


def _figure(*args, **kw):
    from matplotlib.figure import Figure  # no pyplot: no global state, no backend guessing
    return Figure(*args, **kw)


@dataclass(frozen=True)
class FlowGrid:
    """The flow on a uniform grid: x/L (the sheet cell centres) by z/H; arrays are [n_z, n_x]
    (streamplot's order), masked outside the fluid on that side of the sheet.  u in L/tau,
    w in h0/tau (as lubrication.flow); h is h~ at x."""

    x: np.ndarray
    h: np.ndarray
    e: float
    z_above: np.ndarray
    u_above: np.ma.MaskedArray
    w_above: np.ma.MaskedArray
    z_below: np.ndarray
    u_below: np.ma.MaskedArray
    w_below: np.ma.MaskedArray


def _resample(flow: Flow, key: str, lo: np.ndarray, hi: np.ndarray, z_new: np.ndarray) -> np.ndarray:
    """flow.<key> at the heights z_new, [n_z_new, n_x]; each column spans lo..hi.

    Every column is sampled at the same fractions s of its gap, so one fit of the exact degree
    in s per column reproduces the polynomial to round-off: no interpolation error, and the
    same arithmetic on mirror-image columns."""
    vals = getattr(flow, key)                                            # [n_x, n_s]
    s = np.linspace(0.0, 1.0, vals.shape[1])
    coef = np.polynomial.polynomial.polyfit(s, vals.T, _DEGREE[key])    # [deg + 1, n_x]
    s_new = (z_new[:, None] - lo[None, :]) / (hi - lo)[None, :]
    return sum(coef[k][None, :] * s_new**k for k in range(coef.shape[0]))


def flow_on_grid(flow: Flow, e: float, n_z: int = 96) -> FlowGrid:
    """The reconstruction on uniform z/H levels: above, from the lowest point of the sheet to
    the ceiling; below, from the wall to the highest point of the sheet."""
    h = flow.h
    za = np.linspace(e * h.min(), 1.0, n_z)
    zb = np.linspace(0.0, e * h.max(), n_z)
    top = np.ones_like(h)
    ma = np.broadcast_to(za[:, None] < e * h[None, :], (n_z, h.size))
    mb = np.broadcast_to(zb[:, None] > e * h[None, :], (n_z, h.size))

    def above(key):
        return np.ma.masked_array(_resample(flow, key, e * h, top, za), mask=ma)

    def below(key):
        return np.ma.masked_array(_resample(flow, key, 0.0 * h, e * h, zb), mask=mb)

    return FlowGrid(x=flow.x.copy(), h=h.copy(), e=float(e),
                    z_above=za, u_above=above("u_above"), w_above=above("w_above"),
                    z_below=zb, u_below=below("u_below"), w_below=below("w_below"))


def _background(ax, xc, c, z0, z1):
    """c~(x) behind the streamlines: the lubrication c~ is a depth average, uniform in z."""
    edges = np.concatenate([[0.0], 0.5 * (xc[1:] + xc[:-1]), [1.0]])
    return ax.pcolormesh(edges, [z0, z1], np.asarray(c)[None, :], cmap="viridis", shading="flat",
                         vmin=0.0, vmax=max(float(np.max(c)), 1e-300), rasterized=True)


def draw_streamlines(ax, grid: FlowGrid, where: str, xc=None, c=None, density=1.2):
    """Streamlines with arrows above or below the sheet, in plot units x/L, z/H, over c~(x)
    (when given).  The line width follows the speed on the axes' own scale."""
    if where not in ("above", "below"):
        raise ValueError(f"where = {where!r}; allowed 'above', 'below'")
    z = grid.z_above if where == "above" else grid.z_below
    u = getattr(grid, f"u_{where}")
    w = getattr(grid, f"w_{where}") * grid.e          # h0/tau -> H/tau: the plot's z is z/H
    x = grid.x
    y0, y1 = (0.0, 1.0) if where == "above" else (0.0, 1.05 * z[-1])
    speed = np.ma.hypot(u / np.ptp(x), w / (y1 - y0))
    smax = float(speed.max()) or 1.0
    mesh = None
    if xc is not None and c is not None:
        mesh = _background(ax, xc, c, y0, y1)
    ax.streamplot(x, z, u.filled(np.nan), w.filled(np.nan), density=density, color="k",
                  linewidth=(0.3 + 1.4 * speed / smax).filled(0.3), arrowsize=0.8)
    ax.plot(x, grid.e * grid.h, "b-", lw=1.5)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y0, y1)
    ax.set_ylabel(f"z / H ({where} the sheet)")
    return mesh


def draw_velocities(ax, flow: Flow):
    """u-(x, 0.5 h) (black) and w-(x, h) (red), the paper's Fig 7d (its caption's colours)."""
    n_s = flow.u_below.shape[1]
    if n_s % 2 != 1:
        raise ValueError(f"the gap has {n_s} levels; u-(x, 0.5 h) needs an odd number")
    ax.plot(flow.x, flow.u_below[:, n_s // 2], "k-", label="u-(x, 0.5 h)  [L/tau]")
    ax.plot(flow.x, flow.w_below[:, -1], "r-", label="w-(x, h)  [h0/tau]")
    ax.axhline(0, color="0.7", lw=0.5)
    ax.legend(fontsize=7)
    ax.set_ylabel("velocity below the sheet")


def draw_gap_profiles(ax, flow: Flow, at=(0.25, 0.3, 0.35, 0.45, 0.55, 0.65, 0.7, 0.75)):
    """u-(z) across the gap at a few x/L (Fig 7f): inward flow, positive left of the centre."""
    for k, x0 in enumerate(at):
        i = int(np.argmin(np.abs(flow.x - x0)))
        zb = flow.z_below[i]
        ls = "-" if flow.x[i] < 0.5 * (flow.x[0] + flow.x[-1]) else "--"
        # mirror-image positions share a colour: solid left of the middle, dashed right
        ax.plot(flow.u_below[i], zb / zb[-1], color=f"C{min(k, len(at) - 1 - k)}", ls=ls,
                label=f"x/L = {flow.x[i]:.3f}")
    ax.axvline(0, color="0.7", lw=0.5)
    ax.set_xlabel("u-  [L/tau]")
    ax.set_ylabel("z / h")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5))


def _mark_stagnation(ax, grid: FlowGrid) -> None:
    """Mark where w+ changes sign on the middle of the sheet: below it the fluid follows a sinking
    sheet centre down, above it the vortices' up-flow takes over (the weak cell in between)."""
    mid = grid.x.size // 2
    if grid.x.size % 2 == 0:
        w = 0.5 * (grid.w_above[:, mid - 1] + grid.w_above[:, mid])
        x0 = 0.5 * (grid.x[mid - 1] + grid.x[mid])
    else:
        w, x0 = grid.w_above[:, mid], grid.x[mid]
    w = w.filled(np.nan)
    k = np.flatnonzero((w[:-1] < 0) & (w[1:] > 0))
    if k.size:
        z0 = grid.z_above[k[0]] - w[k[0]] * (grid.z_above[k[0] + 1] - grid.z_above[k[0]]) / (w[k[0] + 1] - w[k[0]])
        ax.plot([x0], [z0], "o", ms=4, mfc="w", mec="k")
        ax.annotate("w = 0", (x0, z0), xytext=(4, -8), textcoords="offset points", fontsize=6)


def flow_figure(flow: Flow, e: float, sol: Solution | None = None, title: str = ""):
    """The Fig 7 panels: with ``sol`` all six, (a) c~, (b) h~ - 1, (c) flow above, (d) the
    velocities below, (e) flow below (the gap, its height stretched), (f) u- across the gap;
    without ``sol`` only (c)-(f) and no c~ behind the streamlines.  Returns the Figure."""
    grid = flow_on_grid(flow, e)
    rows = 3 if sol is not None else 2
    fig = _figure(figsize=(10.0, 3.0 * rows + 0.6), layout="constrained")
    axs = fig.subplots(rows, 2)
    xc = c = None
    if sol is not None:
        xc, c = sol.xc, sol.c[-1]
        ax_a, ax_b = axs[0]
        ax_a.plot(xc, c, "k-")
        ax_a.set_xlim(0, 1)
        ax_a.set_xlabel("x / L")
        ax_a.set_ylabel("depletion c~")
        ax_a.set_title(f"(a) c~ at t~ = {sol.t[-1]:.4g}", loc="left", fontsize=9)
        ax_b.plot(sol.x, sol.h[-1] - 1.0, "b-")
        ax_b.axhline(0, color="0.7", lw=0.5)
        ax_b.set_xlim(flow.x[0], flow.x[-1])
        ax_b.set_xlabel("x / L")
        ax_b.set_ylabel("h~ - 1")
        ax_b.set_title("(b) sheet shape", loc="left", fontsize=9)
    (ax_c, ax_d), (ax_e, ax_f) = axs[-2], axs[-1]
    mesh = draw_streamlines(ax_c, grid, "above", xc, c)
    _mark_stagnation(ax_c, grid)
    ax_c.set_title("(c) flow above the sheet", loc="left", fontsize=9)
    draw_velocities(ax_d, flow)
    ax_d.set_xlim(flow.x[0], flow.x[-1])
    ax_d.set_title("(d) velocity below the sheet", loc="left", fontsize=9)
    draw_streamlines(ax_e, grid, "below", xc, c)
    ax_e.set_title("(e) flow below the sheet (z stretched)", loc="left", fontsize=9)
    draw_gap_profiles(ax_f, flow)
    ax_f.set_title("(f) u- across the gap", loc="left", fontsize=9)
    for ax in (ax_c, ax_d, ax_e):
        ax.set_xlabel("x / L")
    if mesh is not None:
        fig.colorbar(mesh, ax=ax_e, location="bottom", label="c~ behind (c) and (e)", shrink=0.7, aspect=40)
    if title:
        fig.suptitle(wrap_title(title, fig), fontsize=7.5)
    return fig


def wrap_title(text: str, fig) -> str:
    """Lines of a suptitle wrapped to the figure's width (about 19 characters an inch at 7.5 pt)."""
    import textwrap

    width = max(40, int(19 * fig.get_figwidth()))
    return "\n".join(textwrap.fill(line, width) for line in text.split("\n"))


def plot_profiles(sol: Solution, path: Path, title: str = "") -> None:
    """profiles_figure saved to path."""
    profiles_figure(sol, title).savefig(path, dpi=120)


def profiles_figure(sol: Solution, title: str = ""):
    """Top: depletion c~(x) on the chamber; bottom: sheet profile h~(x); one line per output."""
    fig = _figure(figsize=(6.0, 5.5), layout="constrained")
    ax_c, ax_h = fig.subplots(2, 1, sharex=True)
    for k in range(1, sol.t.size):
        label = f"t~ = {sol.t[k]:.4g}"
        ax_c.plot(sol.xc, sol.c[k], label=label)
        ax_h.plot(sol.x, sol.h[k], label=label)
    ax_c.set_ylabel("depletion c~")
    ax_h.set_ylabel("sheet height h~")
    ax_h.set_xlabel("x / L")
    ax_c.legend(fontsize=8)
    ax_c.set_xlim(0, 1)
    ax_c.set_title(title or sol.method)
    if sol.status != "completed":
        ax_h.set_title(f"stopped: {sol.message}", fontsize=8)
    return fig


def plot_flow(flow: Flow, e: float, path: Path, title: str = "", sol: Solution | None = None) -> None:
    """The Fig 7 flow panels (see flow_figure), written to ``path``."""
    flow_figure(flow, e, sol=sol, title=title).savefig(path, dpi=120)


def plot_sweep(results: list[tuple[str, Solution]], path: Path, title: str = "") -> None:
    """Sheet profiles at the last output of each run of a sweep (Fig S5)."""
    fig = _figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.subplots()
    for label, sol in results:
        ax.plot(sol.x, sol.h[-1], label=f"{label} (t~ = {sol.t[-1]:.4g})")
    ax.set_xlabel("x / L")
    ax.set_ylabel("sheet height h~")
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.savefig(path, dpi=120)


def plot_plate(sol, path, title: str = "", max_rows: int = 4):
    """plate_figure saved to path."""
    plate_figure(sol, title, max_rows).savefig(path, dpi=90)


def plate_figure(sol, title: str = "", max_rows: int = 4):
    """The plate's h~ - 1 (on the sheet) and c~ (on the chamber, the sheet outlined) at up to
    `max_rows` output times, one row each, every map with its own colour bar."""
    idx = np.unique(np.linspace(1 if sol.t.size > 1 else 0, sol.t.size - 1, min(max_rows, sol.t.size)).astype(int))
    fig = _figure(figsize=(8.0, 3.3 * len(idx)))
    axes = fig.subplots(len(idx), 2, squeeze=False)
    dx = sol.xc[1] - sol.xc[0]
    sheet = (sol.x[0] - dx / 2, sol.x[-1] + dx / 2, sol.y[0] - dx / 2, sol.y[-1] + dx / 2)
    chamber = (0.0, sol.xc[-1] + dx / 2, 0.0, sol.yc[-1] + dx / 2)
    for row, k in enumerate(idx):
        dh = sol.h[k] - 1.0
        lim = float(np.abs(dh).max()) or 1.0
        a = axes[row, 0]
        im = a.imshow(dh.T, origin="lower", extent=sheet, cmap="RdBu_r", vmin=-lim, vmax=lim)
        fig.colorbar(im, ax=a, shrink=0.85, label="h~ - 1")
        a.set_title(f"t~ = {sol.t[k]:.4g}: sheet height", fontsize=9)
        a = axes[row, 1]
        im = a.imshow(sol.c[k].T, origin="lower", extent=chamber, cmap="viridis")
        fig.colorbar(im, ax=a, shrink=0.85, label="c~")
        a.plot([sheet[0], sheet[1], sheet[1], sheet[0], sheet[0]], [sheet[2], sheet[2], sheet[3], sheet[3], sheet[2]],
               "w-", lw=0.8)
        a.set_title(f"t~ = {sol.t[k]:.4g}: depletion", fontsize=9)
        for a in axes[row]:
            a.set_xlabel("x/L")
            a.set_ylabel("y/L")
            a.set_aspect("equal")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig

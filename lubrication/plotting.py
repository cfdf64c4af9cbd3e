"""Plots in the style of the paper's panels (Figs 6-8): c~(x), h~(x) and the flow."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .flow import Flow
from .solution import Solution

__all__ = ["plot_profiles", "plot_flow", "plot_sweep"]


def _figure(*args, **kw):
    from matplotlib.figure import Figure  # no pyplot: no global state, no backend guessing
    return Figure(*args, **kw)


def plot_profiles(sol: Solution, path: Path, title: str = "") -> None:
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
    fig.savefig(path, dpi=120)


def plot_flow(flow: Flow, e: float, path: Path, title: str = "") -> None:
    """Streamlines (contours of psi) above and below the sheet, z in units of H, and the
    profiles u-(x, 0.5 h) and w-(x, h) (paper Fig 7c-e)."""
    fig = _figure(figsize=(7.0, 8.0), layout="constrained")
    ax_a, ax_d, ax_b = fig.subplots(3, 1, sharex=True)
    X = np.broadcast_to(flow.x[:, None], flow.z_above.shape)
    ax_a.contour(X, flow.z_above * e, flow.psi_above, levels=24, colors="k", linewidths=0.6)
    ax_a.plot(flow.x, flow.h * e, "b-", lw=1.5)
    ax_a.set_ylabel("z / H (above)")
    ax_a.set_ylim(0, 1)
    ax_a.set_title(title or "flow above the sheet")
    mid = flow.u_below.shape[1] // 2
    ax_d.plot(flow.x, flow.u_below[:, mid], "k-", label="u-(x, 0.5 h)")
    ax_d.plot(flow.x, flow.w_below[:, -1], "r-", label="w-(x, h)")
    ax_d.axhline(0, color="0.7", lw=0.5)
    ax_d.legend(fontsize=8)
    ax_d.set_ylabel("velocity below")
    ax_b.contour(X, flow.z_below * e, flow.psi_below, levels=24, colors="k", linewidths=0.6)
    ax_b.plot(flow.x, flow.h * e, "b-", lw=1.5)
    ax_b.set_ylabel("z / H (below)")
    ax_b.set_xlabel("x / L")
    fig.savefig(path, dpi=120)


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

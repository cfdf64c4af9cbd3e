"""Figs 6, 7, 8, S5 and Table 4, laid out as the paper does: lubrication on the left, the 3D
comparison data (paper_figs.three_d) on the right where it exists."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lubrication.plotting import TIME_COLOURS, draw_streamlines, flow_figure, flow_on_grid, wrap_title

__all__ = ["flow_of", "model_line", "fig6_or_8", "fig7", "figS5", "table4_markdown", "PAPER_TABLE4"]

# Table 4 as printed (its tau_B row repeats D~ in the Q column: Q = D~ there by Table 3)
PAPER_TABLE4 = {"B": (9.7e9, 1.0, 4.7e6, 8.7e5, 8.7e5), "Ra": (2.1e3, 2.1e-7, 1.0, 0.19, 0.19),
                "D": (1.1e4, 1.1e-6, 5.4, 1.0, 1.0), "Q": (1.1e4, 1.1e-6, 5.4, 1.0, 1.0)}


def _figure(**kw):
    from matplotlib.figure import Figure  # no pyplot: no global state
    return Figure(**kw)


def model_line(scene, model) -> str:
    """The lubrication run's numbers and geometry, for a figure's title."""
    pats = ", ".join(f"{p.start:.3g}-{p.end:.3g}" for p in model.patches)
    s = scene.solver
    return (f"lubrication model (eqns 23-24), scene {scene.name}: Ra = {model.Ra:.3g}, B = {model.B:.3g}, "
            f"D~ = {model.D:.3g}, Q = {model.Q:.3g}, h0/H = {model.h0_over_H:.3g}, "
            f"c_ini/C0 = {model.cini_over_C0:.3g}, K_M/C0 = {model.KM_over_C0:.3g}; "
            f"sheet {model.sheet_start:.4g}-{model.sheet_end:.4g}, active {pats} (x/L); "
            f"{scene.n_chamber} cells, {s.method} rtol {s.rtol:g}")


def flow_of(scene, model, sol):
    """The flow at the run's last output (eqns 15-18)."""
    from lubrication.discretisation import Discretisation
    from lubrication.flow import reconstruct_flow

    return reconstruct_flow(Discretisation(model, scene.n_chamber), sol.h[-1], sol.c[-1])


def draw_3d_flow(ax, fig, tri, h0_over_H):
    """(c), 3D: streamlines of (u_x, u_z) in the plane y = L/2 at the last time over c~ there."""
    if "flow_ux" not in tri:
        ax.set_title("(c) 3D: flow above the sheet", loc="left", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.text(0.5, 0.5, "not in this profiles file\n(python -m paper_figs --rerun-3d validation)",
                ha="center", va="center", fontsize=9, transform=ax.transAxes)
        return
    x, z = tri["flow_x"], tri["flow_z"]
    ux, uz = tri["flow_ux"], tri["flow_uz"]
    c = tri["flow_depletion"] / float(tri["C0"]) if "C0" in tri else tri["flow_depletion"]
    mesh = ax.pcolormesh(x, z, c.T, shading="auto", cmap="viridis")
    speed = np.hypot(ux, uz).T
    ax.streamplot(x, z, ux.T, uz.T, color="k", linewidth=0.6, density=1.0, arrowsize=0.8)
    ax.axhline(float(tri.get("h0_over_H", h0_over_H)), color="b", lw=1.5)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("x / L")
    ax.set_ylabel("z / H")
    ax.set_title(f"(c) 3D: flow in y = L/2, t~ = {tri['t_tilde'][-1]:.4g} (max |u| {speed.max():.2g} m/s)",
                 loc="left", fontsize=9)
    fig.colorbar(mesh, ax=ax, label="c~" if "C0" in tri else "c_ini - c (mol/m^3)", shrink=0.8)


def fig6_or_8(name, scene, model, sol, tau_s, tri=None, tri_source="", missing="", density=1.0):
    """Fig 6 or 8: (a) c~, (b) h~ - 1 at each output, (c) flow above the sheet at the last one;
    left lubrication, right the 3D profiles ``tri`` (three_d.load_profiles) when given."""
    ncol = 2 if tri is not None else 1
    fig = _figure(figsize=(6.0 * ncol, 9.5), layout="constrained")
    axs = np.atleast_2d(fig.subplots(3, ncol, squeeze=False))
    e = model.h0_over_H
    times = sol.t[1:]
    for k, t in enumerate(times, start=1):
        col = TIME_COLOURS[(k - 1) % len(TIME_COLOURS)]
        lab = f"t~ = {t:.4g} ({t * tau_s:.3g} s)"
        axs[0, 0].plot(sol.xc, sol.c[k], color=col, label=lab)
        axs[1, 0].plot(sol.x, sol.h[k] - 1.0, color=col, label=lab)
    axs[0, 0].set_title("(a) lubrication: depletion c~", loc="left", fontsize=9)
    axs[1, 0].set_title("(b) lubrication: sheet h~ - 1", loc="left", fontsize=9)
    flow = flow_of(scene, model, sol)
    mesh = draw_streamlines(axs[2, 0], flow_on_grid(flow, e), "above", sol.xc, sol.c[-1], density=density)
    axs[2, 0].set_title(f"(c) lubrication: flow above the sheet, t~ = {sol.t[-1]:.4g}", loc="left", fontsize=9)
    fig.colorbar(mesh, ax=axs[2, 0], label="c~", shrink=0.8)
    if tri is not None:
        raw = None
        for k, t in enumerate(tri["t_tilde"]):
            col = TIME_COLOURS[k % len(TIME_COLOURS)]
            lab = f"t~ = {t:.4g} ({tri['time_s'][k]:.3g} s)"
            axs[0, 1].plot(tri["x_chamber"], tri["c_tilde"][k], color=col, label=lab)
            if "h_chem" in tri:
                # the chemically driven part is what the lubrication h~ - 1 models; the raw profile
                # adds the passive sheet's settling, larger, on its own axis
                axs[1, 1].plot(tri["x_sheet"][k], tri["h_chem"][k], color=col, label=lab + ", reacting - passive")
                if raw is None:
                    raw = axs[1, 1].twinx()
                    raw.set_ylabel("raw h~ - 1 (dotted)", fontsize=8)
                raw.plot(tri["x_sheet"][k], tri["h_minus_1"][k], color=col, ls=":", lw=1)
            else:
                axs[1, 1].plot(tri["x_sheet"][k], tri["h_minus_1"][k], color=col, label=lab)
        axs[0, 1].set_title("(a) 3D: depth-averaged depletion c~ at y = L/2", loc="left", fontsize=9)
        axs[1, 1].set_title("(b) 3D: sheet mid-line h~ - 1" + (", reacting - passive (solid)" if raw else ""),
                            loc="left", fontsize=9)
        draw_3d_flow(axs[2, 1], fig, tri, e)
        axs[0, 1].sharey(axs[0, 0])
    for r in range(2):
        for c in range(ncol):
            ax = axs[r, c]
            ax.axhline(0, color="0.7", lw=0.5)
            ax.set_xlabel("x / L")
            ax.legend(fontsize=6)
    axs[0, 0].set_xlim(0, 1)
    axs[1, 0].set_xlim(sol.x[0], sol.x[-1])
    axs[0, 0].set_ylabel("c~")
    axs[1, 0].set_ylabel("h~ - 1")
    axs[2, 0].set_xlabel("x / L")
    title = [f"Fig {name[3:]}: " + model_line(scene, model)]
    if tri is not None:
        title.append(f"3D: {tri_source}")
    elif missing:
        title.append(f"3D column left out: {missing} is missing")
    fig.suptitle(wrap_title("\n".join(title), fig), fontsize=7.5)
    return fig


def fig7(scene, model, sol):
    """Fig 7 (a)-(f) at the scene's last output (t~ = 0.012)."""
    fig = flow_figure(flow_of(scene, model, sol), model.h0_over_H, sol=sol)
    fig.suptitle(wrap_title(f"Fig 7 at t~ = {sol.t[-1]:.4g}: " + model_line(scene, model), fig), fontsize=7.5)
    return fig


def figS5(scene, results, tau_by_label):
    """Fig S5: h~ - 1 at each output for each h0 of the sweep, and all h0 at the last output."""
    n = len(results)
    ncol = 3
    nrow = -(-(n + 1) // ncol)
    fig = _figure(figsize=(4.2 * ncol, 3.2 * nrow + 0.8), layout="constrained")
    axs = fig.subplots(nrow, ncol, squeeze=False).ravel()
    ax_all = axs[n]
    for i, ((label, sol), (_, model)) in enumerate(zip(results, scene.runs)):
        ax = axs[i]
        h0_mm = float(label.split("=")[1]) * 1e3
        tau = tau_by_label[label]
        for k in range(1, sol.t.size):
            ax.plot(sol.x, sol.h[k] - 1.0, color=TIME_COLOURS[(k - 1) % 3],
                    label=f"t~ = {sol.t[k]:.4g} ({sol.t[k] * tau:.3g} s)")
        ax.set_title(f"h0 = {h0_mm:g} mm: B = {model.B:.2g}, D~ = {model.D:.2g}, Q = {model.Q:.2g}, "
                     f"h0/H = {model.h0_over_H:.3g}", fontsize=7.5)
        ax.legend(fontsize=6)
        ax_all.plot(sol.x, sol.h[-1] - 1.0, label=f"h0 = {h0_mm:g} mm")
        if sol.status != "completed":
            ax.text(0.02, 0.02, f"stopped: {sol.message}", transform=ax.transAxes, fontsize=6)
    ax_all.set_title(f"all h0 at t~ = {results[0][1].t[-1]:.4g}", fontsize=8)
    ax_all.legend(fontsize=6)
    for ax in axs[:n + 1]:
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_xlabel("x / L")
        ax.set_ylabel("h~ - 1")
    for ax in axs[n + 1:]:
        ax.axis("off")
    m0 = scene.runs[0][1]
    pats = ", ".join(f"{p.start:.3g}-{p.end:.3g}" for p in m0.patches)
    fig.suptitle(wrap_title(f"Fig S5: lubrication model, scene {scene.name}: h0 swept, every number from the Methods' "
                 f"physical parameters on tau_Ra (Ra = 1); sheet {m0.sheet_start:.4g}-{m0.sheet_end:.4g}, "
                 f"active {pats}; {scene.n_chamber} cells, {scene.solver.method} rtol {scene.solver.rtol:g}", fig),
                 fontsize=7.5)
    return fig


def table4_markdown(phys) -> str:
    """Table 4 (dimensionless numbers per time scale) from the Methods' parameters, beside the
    paper's printed values."""
    from lubrication.params import TIME_SCALES

    lines = ["# Table 4: dimensionless numbers for each time scale", "",
             f"From the Methods' parameters (`lubrication.params.PhysicalParameters()`): "
             f"h0 = {phys.h0 * 1e3:g} mm, H = {phys.H * 1e3:g} mm, L = {phys.L * 1e3:g} mm, "
             f"F = {phys.F:g} N m, mu = {phys.mu:g} Pa s, rho = {phys.rho:g} kg/m^3, "
             f"beta = {phys.beta:g} m^3/mol, D = {phys.D:g} m^2/s, r = {phys.r:g} mol/(m^3 s), "
             f"K_M = {phys.K_M:g} mol/m^3; C0 = r L^2 / D = {phys.concentration_scale:.4g} mol/m^3 "
             "(the paper prints 55.6).  Each cell: ours (paper).", "",
             "| time scale | tau (s) | B | Ra | D~ | Q |", "|---|---|---|---|---|---|"]
    for w in TIME_SCALES:
        n = phys.numbers(w)
        ours = (n["tau"], n["B"], n["Ra"], n["D"], n["Q"])
        cells = [f"{a:.3g} ({b:.2g})" for a, b in zip(ours, PAPER_TABLE4[w])]
        lines.append(f"| tau_{w} | " + " | ".join(cells) + " |")
    lines += ["", "The paper's tau_B row labels its Q entry 'D~ = 8.7e5'; with C0 = r L^2 / D, Table 3 "
              "gives Q = D~ on every time scale, so the value is Q's."]
    return "\n".join(lines) + "\n"


def save(fig, path: Path, dpi=110) -> Path:
    fig.savefig(path, dpi=dpi)
    return path

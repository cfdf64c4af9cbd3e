"""The lubrication limit, measured: the Figs 6 and 8 pairs at fixed chamber height H and growing length L.

The lubrication model is the H/L -> 0 limit of the 3D one.  This study runs a pair's layout at
H = 15 cells and several chamber lengths L, and compares the two models at the same physical
times.  Layouts (LAYOUTS):

* ``fig6``: a free sheet over the middle 56 % of the chamber, catalase on the middle 75 % of its
  nodes; L = 40, 80, 160 cells (L/H = 2.67, 5.33, 10.7).
* ``fig8``: the strip over 88.5 % of the chamber, its nodes in nine stripes, catalase on stripes 2,
  4, 6 and 8; L = 50, 100 (the paper's 10 mm box), 200 cells.

Both models:

* **3D**: a strip periodic in y (12 cells, 8 node rows of 1.5 dx: the sheet spans the period, its
  two long edges 1.5 dx apart across the seam), so the flow and the reactant are uniform in y
  as the model allows and the mid-plane is the whole chamber.  Walls at x and z only.  The paper's
  dt (1.67e-3 s), and the numerics of validation.compare.VALIDATION_SETS otherwise.  Each L is
  run reacting and passive (rate 0): the chemically driven part is their difference.
* **Lubrication**: the same physical inputs through lubrication.params.from_3d_scene (box,
  rates, kappa_b, h0, C0 = r L^2 / D, c_ini), the sheet from its first to its last node, and the
  catalase where the 3D nodes carry it (the 3D sheet shares its area equally among its n nodes:
  each carries (n - 1) x 1.5 / n dx of its length, in node order), n_chamber from 256 per 40 cells
  up, the first that puts the sheet's ends on cell faces.
* Both on the time scale tau_Ra, which does not depend on L (C0 grows as L^2), at
  t~ = 0.004, 0.008, 0.012 (7.6, 15.1, 22.7 s for tau_Ra = 1891 s).

Reported per L and t~: the c~ amplitude ratio (3D / lubrication), the chemically driven sheet
shape's amplitude ratio, L2 and r, and the maxima of both; and the slope of log |1 - ratio|
against log H/L.  The scene files are written beside the results, so a single L can be rerun with
``python -m fullsim run DIR/strip_<layout>_L<nx>.toml``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import write_text_atomic

from . import metrics
from .compare import PAPER_DT
from .runs import run_3d, run_lubrication_config

__all__ = ["compare_rows", "recompare", "run_attribution", "SHEET_BUOYANCY",
           "LAYOUTS", "Layout", "LENGTHS", "strip_geometry", "strip_scene_text", "lubrication_config", "aspect_pair",
           "run_aspect_study", "fit_slope", "write_aspect_report", "stripe_layout", "stripe_wavenumber",
           "run_stripe_study", "STRIPE_COUNTS"]

H_CELLS = 15
NY = 12                     # the periodic width: 8 node rows x 1.5 dx
NODES_Y = 8
SPACING = 1.5               # dx between nodes (the scenes' b0)
T_TILDE = (0.004, 0.008, 0.012)
KAPPA_S = 20.0e-12          # N


@dataclass(frozen=True)
class Layout:
    """A sheet layout of the paper's pairs: the sheet's share of the chamber length and where the
    catalase is, as node ranges (stripes: the sheet's nodes split into `stripes` near-equal groups
    at ceil(k n / stripes), as the fig4b scene, catalase on the 1-based groups `active`; else one centred patch of
    `patch_fraction` of the nodes)."""
    name: str
    sheet_fraction: float
    rate_cat: float                 # mol m^-2 s^-1, the 3D scene's caption rate
    kappa_b: float                  # N m^2
    lengths: tuple                  # chamber lengths (cells) of the study
    patch_fraction: float = 0.0
    stripes: int = 0
    active: tuple = ()

    def patches(self, n: int) -> list[tuple[int, int]]:
        if self.stripes:
            edges = [-(-k * n // self.stripes) for k in range(self.stripes + 1)]     # ceil(k n / stripes)
            return [(edges[k - 1], edges[k] - 1) for k in self.active]
        k = n - 2 * int(round(0.5 * (1.0 - self.patch_fraction) * n))   # the nearest count of n's parity
        return [((n - k) // 2, (n - k) // 2 + k - 1)]


LAYOUTS = {
    # Fig 6 / fig2b: the 16-node sheet over 22.5 of 40 cells, catalase on its middle 12 x 12
    "fig6": Layout("fig6", 0.5625, 3.6e-6, 0.22e-18, (40, 80, 160), patch_fraction=0.75),
    # Fig 8 / fig4b: the 60-node strip over 88.5 of 100 cells, catalase on stripes 2, 4, 6, 8 of 9
    "fig8": Layout("fig8", 0.885, 3.7e-6, 0.25e-18, (50, 100, 200), stripes=9, active=(2, 4, 6, 8)),
}
LENGTHS = LAYOUTS["fig6"].lengths
STRIPE_COUNTS = (3, 5, 7, 9, 13)


def stripe_layout(stripes: int) -> Layout:
    """The fig8 layout with `stripes` stripes instead of nine, catalase on the even ones (2, 4, ...):
    the same sheet, rate and modulus, one stripe wavelength (2 stripes) per catalase stripe."""
    if not (isinstance(stripes, (int, np.integer)) and stripes >= 3 and stripes % 2 == 1):
        raise ValueError(f"stripes = {stripes!r}: give an odd count >= 3 (catalase on the even stripes)")
    base = LAYOUTS["fig8"]
    return Layout(f"fig8s{stripes}", base.sheet_fraction, base.rate_cat, base.kappa_b, (100,), stripes=int(stripes),
                  active=tuple(range(2, stripes, 2)))


def stripe_wavenumber(nx: int, layout) -> float:
    """k H of the stripe pattern: k = 2 pi / lambda, lambda = two stripes of the sheet's length."""
    g = strip_geometry(nx, layout)
    s0, s1 = g["sheet_x"]
    return 2.0 * np.pi * H_CELLS / (2.0 * (s1 - s0) / _layout(layout).stripes)


def _layout(layout):
    if isinstance(layout, Layout):
        return layout
    if layout not in LAYOUTS:
        raise ValueError(f"layout = {layout!r}: allowed {sorted(LAYOUTS)}")
    return LAYOUTS[layout]


def strip_geometry(nx: int, layout="fig6") -> dict:
    """Node counts and catalase of the strip in a chamber of nx cells: the sheet spans the layout's
    share of it (nodes 1.5 dx apart), centred.  patch_x: where each catalase node range lies in x
    for the lubrication model.  The 3D sheet shares its area equally among its n nodes, so each
    node carries (n - 1) x 1.5 / n dx of the sheet's length, in node order from its first node."""
    lay = _layout(layout)
    if not (isinstance(nx, (int, np.integer)) and nx >= 16):
        raise ValueError(f"nx = {nx!r}: the chamber length must be an integer >= 16 cells")
    n = int(round(lay.sheet_fraction * nx / SPACING)) + 1
    x0 = 0.5 * nx - 0.5 * (n - 1) * SPACING          # first node, cells from the wall x = 0
    share = (n - 1) * SPACING / n
    ranges = lay.patches(n)
    return {"nx": int(nx), "layout": lay.name, "nodes": (n, NODES_Y), "patch_i": ranges,
            "sheet_x": (x0, x0 + (n - 1) * SPACING),
            "patch_x": [(x0 + a * share, x0 + (b + 1) * share) for a, b in ranges]}


WALL_R0_DX = 1.3            # the node-wall contact at the nodes' r0, as validation.compare.VALIDATION_SETS


def strip_scene_text(nx: int, dt: float = PAPER_DT, layout="fig6", wall_r0_dx: float = WALL_R0_DX) -> str:
    """The 3D scene of one chamber length, as a fullsim scene file; the sheet rests wall_r0_dx over the floor."""
    lay = _layout(layout)
    g = strip_geometry(nx, lay)
    n, m = g["nodes"]
    patches = "".join(f"""
[[sheet.patch]]
enzyme = "CAT"
i = [{a}, {b}]
j = [0, {m - 1}]
""" for a, b in g["patch_i"])
    return f"""# The {lay.name} layout as a strip periodic in y, for the H/L study (validation/aspect.py).
[scene]
description = "H/L study: {lay.name} layout, L = {nx} cells, H = {H_CELLS}, periodic in y"
duration = 25.0

[domain]
shape = [{nx}, {NY}, {H_CELLS}]
periodic = [false, true, false]
dx = 1.0e-4
dt = {dt!r}

[fluid]
collision = "trt"
precision = "double"
buoyancy_reference = "fixed"
u_char = 2e-05

[species.H2O2]
C_init = 55.6

[sheet]
nodes = [{n}, {m}]
excess_density = 0.008
wall_r0_dx = {float(wall_r0_dx)!r}
kappa_s = {KAPPA_S!r}
kappa_b = {lay.kappa_b!r}
rates = {{ CAT = {lay.rate_cat!r} }}
incompressible_advection = true
{patches}"""


def _n_chamber(nx, s0, s1):
    """The lubrication's cells: the first count from 256 per 40 3D cells up that puts the sheet's ends
    (s0, s1 in 3D cells, multiples of 1/4) on cell faces, as lubrication.discretisation needs."""
    n = int(256 * nx // 40)
    while any(abs(n * x / nx - round(n * x / nx)) > 1e-9 for x in (s0, s1)):
        n += 1
    return n


SHEET_BUOYANCY = ("paper", "3d")


def lubrication_config(scene_path: Path, nx: int, t_tilde=T_TILDE, layout="fig6", sheet_buoyancy="paper") -> dict:
    """The lubrication scene of the same physical inputs as the 3D strip (from_3d_scene), the sheet
    and patch where the 3D nodes are.  sheet_buoyancy: "paper" (eqn 23's sheet, as dense as the
    solvent: buoyant by rho0 beta c_ini in the solution) or "3d" (the 3D sheet, sheet.excess_density
    heavier than the initial solution: -excess / (rho0 beta C0))."""
    from fullsim.scene import load_scene
    from lubrication.params import from_3d_scene

    if sheet_buoyancy not in SHEET_BUOYANCY:
        raise ValueError(f"sheet_buoyancy = {sheet_buoyancy!r}: allowed {SHEET_BUOYANCY}")

    phys, _ = from_3d_scene(str(scene_path))
    g = strip_geometry(nx, layout)
    ts = sorted(float(t) for t in t_tilde)
    s0, s1 = g["sheet_x"]
    physical = {k: getattr(phys, k) for k in ("K_M", "h0", "H", "L", "F", "g", "mu", "rho", "beta", "D", "r",
                                              "c_ini")}
    model = {"sheet_start": s0 / nx, "sheet_end": s1 / nx,
             "patches": [[max(p0, s0) / nx, min(p1, s1) / nx] for p0, p1 in g["patch_x"]]}
    if sheet_buoyancy == "3d":
        excess = float(load_scene(str(scene_path))["sheet"]["excess_density"])
        model["sheet_buoyancy_over_C0"] = -excess / (phys.rho * phys.beta * phys.concentration_scale)
    return {"name": f"strip_L{nx}", "n_chamber": _n_chamber(nx, s0, s1), "t_end": ts[-1], "outputs": ts,
            "time_scale": "Ra", "physical": physical, "model": model,
            "solver": {"method": "cvode", "linsolver": "band", "rtol": 1e-6, "atol": 1e-9}}


def _rms_ratio(grid):
    """RMS of b over RMS of a on the common grid (means removed): the shapes' size, less sensitive than
    the peak-to-peak amplitude to a narrow feature of one of them."""
    _, ga, gb = grid
    ga, gb = np.asarray(ga) - np.mean(ga), np.asarray(gb) - np.mean(gb)
    return float(np.std(gb) / np.std(ga)) if np.std(ga) > 0 else None


def compare_rows(lub, ts, tri_curves):
    """The comparison's numbers per t~ of a lubrication solution against the 3D curves (tri_x_k,
    tri_dh_k: the sheet reacting - passive in node order of x; tri_xc_k, tri_c_k: the depth-averaged
    c~); and every curve, for curves_<layout>_L<nx>.npz."""
    rows, curves = [], dict(tri_curves)
    for k, t in enumerate(ts):
        x3, dh, xc3, c3 = (tri_curves[f"{q}_{k}"] for q in ("tri_x", "tri_dh", "tri_xc", "tri_c"))
        cmp_c, _ = metrics.compare_profiles(lub.x_chamber, lub.c[k], xc3, c3)
        chem, grid = metrics.compare_profiles(lub.x_sheet, lub.h[k] - 1.0, x3, dh, remove_mean=True)
        curves.update({f"lub_x_{k}": lub.x_sheet, f"lub_h_{k}": lub.h[k] - 1.0, f"lub_xc_{k}": lub.x_chamber,
                       f"lub_c_{k}": lub.c[k]})
        rows.append({"t_tilde": t,
                     "c_amplitude": [cmp_c["amplitude_a"], cmp_c["amplitude_b"]],
                     "c_ratio": cmp_c["amplitude_b"] / cmp_c["amplitude_a"],
                     "c_l2": cmp_c["normalised_l2"], "c_r": cmp_c["correlation"],
                     "chem_amplitude": [chem["shape_amplitude_a"], chem["shape_amplitude_b"]],
                     "chem_ratio": chem["amplitude_ratio_b_over_a"],
                     "chem_rms_ratio": _rms_ratio(grid), "chem_l2": chem["normalised_l2"],
                     "chem_r": chem["correlation"],
                     "chem_maxima": [chem["extrema_a"]["maxima"], chem["extrema_b"]["maxima"]]})
    return rows, curves


def recompare(curves_path, scene_path, nx: int, layout, sheet_buoyancy="paper") -> list[dict]:
    """The lubrication model run again on a stored study's inputs (its scene file) and compared with
    its stored 3D curves: the comparison of another lubrication model at no 3D cost."""
    with np.load(curves_path) as z:
        ts = [float(t) for t in z["t_tilde"]]
        tri = {k: z[k] for k in z.files if k.startswith("tri_")}
    lub = run_lubrication_config(lubrication_config(Path(scene_path), nx, ts, layout, sheet_buoyancy))
    return compare_rows(lub, ts, tri)[0]


def aspect_pair(nx: int, out: Path, t_tilde=T_TILDE, dt: float = PAPER_DT, threads: int = 1,
                layout="fig6", wall_r0_dx: float = WALL_R0_DX) -> dict:
    """Both models at one chamber length; the numbers of the comparison per t~, and the curves in
    OUT/curves_<layout>_L<nx>.npz (per time: the lubrication's x, h~ - 1, c~ and the 3D's)."""
    from chemomorph.io import savez_atomic
    from lubrication.params import PhysicalParameters

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lay = _layout(layout)
    scene = out / f"strip_{lay.name}_L{nx}.toml"
    write_text_atomic(scene, strip_scene_text(nx, dt, lay, wall_r0_dx))
    lcfg = lubrication_config(scene, nx, t_tilde, lay)
    phys = PhysicalParameters(**lcfg["physical"])
    tau, C0 = phys.time_scale("Ra"), phys.concentration_scale
    ts = lcfg["outputs"]
    lub = run_lubrication_config(lcfg)
    times_s = [t * tau for t in ts]
    tri = run_3d(str(scene), times_s, threads=threads)
    pas = run_3d(str(scene), times_s, sets=["sheet.rates.CAT=0.0"], threads=threads)
    tri_curves = {}
    for k in range(len(ts)):
        order = np.argsort(tri.x_sheet[k])
        tri_curves.update({f"tri_x_{k}": tri.x_sheet[k][order], f"tri_dh_{k}": (tri.h[k] - pas.h[k])[order],
                           f"tri_xc_{k}": tri.x_chamber, f"tri_c_{k}": tri.c[k] / C0})
    rows, curves = compare_rows(lub, ts, tri_curves)
    for k, r in enumerate(rows):
        r.update(time_s=tri.time_s[k], step_3d=tri.steps[k])
    savez_atomic(out / f"curves_{lay.name}_L{nx}.npz", t_tilde=np.array(ts), **curves)
    return {"nx": nx, "L_over_H": nx / H_CELLS, "H_over_L": H_CELLS / nx, "geometry": strip_geometry(nx, lay),
            "scene_3d": scene.as_posix(), "physical": lcfg["physical"], "tau_s": tau, "C0": C0,
            "numbers": {k: v for k, v in phys.numbers("Ra").items() if k != "tau"},
            "dt_3d_s": tri.dt, "wall_3d_s": tri.wall_s + pas.wall_s, "wall_lubrication_s": lub.wall_s,
            "rows": rows}


def fit_slope(h_over_l, ratios) -> dict:
    """Least-squares slope of log |1 - ratio| against log H/L.  None with fewer than two usable
    points (a ratio of exactly 1 has no logarithm), or when the ratio crosses 1 (|1 - ratio| then
    does not measure a convergence)."""
    x = np.asarray(h_over_l, float)
    d = 1.0 - np.asarray(ratios, float)
    e = np.abs(d)
    ok = e > 0
    if ok.sum() < 2:
        return {"slope": None, "points": int(ok.sum())}
    if np.any(d[ok] > 0) and np.any(d[ok] < 0):
        return {"slope": None, "points": int(ok.sum()), "note": "the ratio crosses 1"}
    p = np.polyfit(np.log(x[ok]), np.log(e[ok]), 1)
    return {"slope": float(p[0]), "intercept": float(p[1]), "points": int(ok.sum())}


def run_aspect_study(out, lengths=None, t_tilde=T_TILDE, dt: float = PAPER_DT, threads: int = 1,
                     command: str = "", layout="fig6") -> dict:
    """Every chamber length (default: the layout's); aspect_<layout>.json, .md and .png in `out`."""
    lay = _layout(layout)
    lengths = list(lay.lengths if lengths is None else lengths)
    for n in lengths:
        strip_geometry(n, lay)                  # refuses a bad length before any run
    if len(lengths) < 2:
        raise ValueError(f"lengths = {lengths}: the study needs at least two chamber lengths")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lengths = [int(n) for n in lengths]
    from lubrication.discretisation import Discretisation
    from lubrication.scene import scene_from_config

    for n in lengths:                           # both models' set-up of every length, before any run
        scene = out / f"strip_{lay.name}_L{n}.toml"
        write_text_atomic(scene, strip_scene_text(n, dt, lay))
        lub = scene_from_config(lubrication_config(scene, n, t_tilde, lay))
        Discretisation(lub.runs[0][1], lub.n_chamber)
    t0 = time.perf_counter()
    pairs = [aspect_pair(n, out, t_tilde, dt, threads, lay) for n in lengths]
    t_last = pairs[0]["rows"][-1]["t_tilde"]
    hl = [p["H_over_L"] for p in pairs]
    fits = {q: fit_slope(hl, [p["rows"][-1][q] for p in pairs]) for q in ("c_ratio", "chem_ratio")}
    report = {"command": command, "layout": lay.name, "t_tilde_fit": t_last, "dt_3d_s": dt, "pairs": pairs,
              "fits": fits,
              "wall_s": time.perf_counter() - t0}
    write_text_atomic(out / f"aspect_{lay.name}.json", dumps(report))
    write_aspect_report(report, out)
    plot_aspect(report, out / f"aspect_{lay.name}.png")
    return report


def _g(v, spec=".3g"):
    return "-" if v is None else format(v, spec)


def _row_cells(r, rms=False):
    """The table cells of one compared time: c~ amplitudes and ratio, the sheet's, L2, r, maxima."""
    ma, mb = (", ".join(f"{x:.3f}" for x in m) for m in r["chem_maxima"])
    c = (f"{r['c_amplitude'][0]:.3g}, {r['c_amplitude'][1]:.3g} | {r['c_ratio']:.3f} | "
         + ("" if rms else f"{_g(r['c_r'])} | ")
         + f"{r['chem_amplitude'][0]:.3g}, {r['chem_amplitude'][1]:.3g} | {_g(r['chem_ratio'])} | ")
    if rms:
        c += f"{_g(r.get('chem_rms_ratio'))} | "
    return c + f"{_g(r['chem_l2'])} | {_g(r['chem_r'])} | {ma} / {mb} |"


def _slopes_line(report, against):
    return (f"Slopes of log |1 - ratio| against log {against} at t~ = {report['t_tilde_fit']:g}: "
            + ", ".join(f"{q} {_g(f['slope'])} ({f['points']} points{', ' + f['note'] if 'note' in f else ''})"
                        for q, f in report["fits"].items()))


def write_aspect_report(report, out):
    lines = [f"# The lubrication limit: the {report['layout']} layout against H/L", "",
             f"`{report['command']}` ({report['wall_s']:.0f} s); 3D dt = {report['dt_3d_s']:.3g} s, strip periodic "
             "in y; a = lubrication, b = 3D; chem = the 3D sheet reacting - passive, mean removed, against the "
             "lubrication h~ - 1, mean removed.", "",
             "| L/H | nx | nodes | t~ | c~ amp a, b | c~ b/a | c~ r | chem amp a, b | chem b/a | L2 | r "
             "| maxima a / b |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in report["pairs"]:
        for r in p["rows"]:
            lines.append(f"| {p['L_over_H']:.3g} | {p['nx']} | {p['geometry']['nodes'][0]} | {r['t_tilde']:g} | "
                         + _row_cells(r))
    lines += ["", _slopes_line(report, "H/L"), "",
              "| L/H | tau_Ra (s) | C0 (mol/m^3) | Ra | B | D~ | Q | 3D wall (s, both runs) | lubrication wall (s) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for p in report["pairs"]:
        n = p["numbers"]
        lines.append(f"| {p['L_over_H']:.3g} | {p['tau_s']:.4g} | {p['C0']:.4g} | {n['Ra']:.3g} | {n['B']:.3g} | "
                     f"{n['D']:.3g} | {n['Q']:.3g} | {p['wall_3d_s']:.0f} | {p['wall_lubrication_s']:.2f} |")
    write_text_atomic(Path(out) / f"aspect_{report['layout']}.md", "\n".join(lines) + "\n")


def plot_aspect(report, path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.8), layout="constrained")
    ax = fig.add_subplot()
    hl = np.array([p["H_over_L"] for p in report["pairs"]])
    for q, label, mk in (("c_ratio", "c~ amplitude", "o"), ("chem_ratio", "chemically driven sheet amplitude", "s")):
        e = np.abs(1.0 - np.array([p["rows"][-1][q] for p in report["pairs"]], float))
        ax.loglog(hl, e, mk + "-", label=label)
        f = report["fits"][q]
        if f["slope"] is not None:
            ax.loglog(hl, np.exp(f["intercept"]) * hl ** f["slope"], "k:", lw=0.8)
            ax.annotate(f"slope {f['slope']:.2f}", (hl[-1], np.exp(f["intercept"]) * hl[-1] ** f["slope"]),
                        fontsize=7)
    ax.set_xlabel("H / L")
    ax.set_ylabel("|1 - 3D / lubrication|")
    ax.set_title(f"{report['layout']} layout against H/L at t~ = {report['t_tilde_fit']:g}", fontsize=9)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=130)


def run_stripe_study(out, nx: int = 100, stripes=STRIPE_COUNTS, t_tilde=T_TILDE, dt: float = PAPER_DT,
                     threads: int = 1, command: str = "", wall_r0_dx: float = WALL_R0_DX) -> dict:
    """The fig8 layout at one chamber length with several stripe counts: the lubrication limit in the
    stripes' own wavelength (k H -> 0), where the chamber study varies L/H.  stripes_L<nx>.json, .md
    and .png in `out`."""
    lays = [stripe_layout(n) for n in stripes]
    if len(lays) < 2:
        raise ValueError(f"stripes = {list(stripes)}: the study needs at least two stripe counts")
    for lay in lays:
        strip_geometry(nx, lay)                 # refuses a bad length before any run
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from lubrication.discretisation import Discretisation
    from lubrication.scene import scene_from_config

    for lay in lays:                            # both models' set-up of every count, before any run
        scene = out / f"strip_{lay.name}_L{nx}.toml"
        write_text_atomic(scene, strip_scene_text(nx, dt, lay, wall_r0_dx))
        lub = scene_from_config(lubrication_config(scene, nx, t_tilde, lay))
        Discretisation(lub.runs[0][1], lub.n_chamber)
    t0 = time.perf_counter()
    pairs = []
    for lay in lays:
        p = aspect_pair(nx, out, t_tilde, dt, threads, lay, wall_r0_dx)
        p.update(stripes=lay.stripes, kH=stripe_wavenumber(nx, lay))
        pairs.append(p)
    kh = [p["kH"] for p in pairs]
    fits = {q: fit_slope(kh, [p["rows"][-1][q] for p in pairs]) for q in ("c_ratio", "chem_ratio")}
    report = {"command": command, "layout": f"fig8 stripes, L = {nx}", "nx": nx, "t_tilde_fit": pairs[0]["rows"][-1][
        "t_tilde"], "dt_3d_s": dt, "wall_r0_dx": float(wall_r0_dx), "pairs": pairs, "fits": fits,
        "wall_s": time.perf_counter() - t0}
    write_text_atomic(out / f"stripes_L{nx}.json", dumps(report))
    write_stripe_report(report, out / f"stripes_L{nx}.md")
    plot_stripes(report, out / f"stripes_L{nx}.png")
    return report


def write_stripe_report(report, path):
    lines = [f"# The lubrication limit in the stripe wavelength: {report['layout']}", "",
             f"`{report['command']}` ({report['wall_s']:.0f} s); 3D dt = {report['dt_3d_s']:.3g} s, the sheet resting "
             f"{report.get('wall_r0_dx', WALL_R0_DX):g} dx over the floor, strip periodic in y; "
             "k = 2 pi / (two stripes); a = lubrication, b = 3D; chem = the 3D sheet reacting - passive, "
             "mean removed, against the lubrication h~ - 1, mean removed.", "",
             "| stripes | k H | t~ | c~ amp a, b | c~ b/a | chem amp a, b | chem b/a | chem RMS b/a | L2 | r "
             "| maxima a / b |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in report["pairs"]:
        for r in p["rows"]:
            lines.append(f"| {p['stripes']} | {p['kH']:.2f} | {r['t_tilde']:g} | " + _row_cells(r, rms=True))
    lines += ["", _slopes_line(report, "k H"), "",
              "| stripes | 3D wall (s, both runs) | lubrication wall (s) |", "|---|---|---|"]
    lines += [f"| {p['stripes']} | {p['wall_3d_s']:.0f} | {p['wall_lubrication_s']:.2f} |" for p in report["pairs"]]
    write_text_atomic(Path(path), "\n".join(lines) + "\n")


def plot_stripes(report, path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.8), layout="constrained")
    ax = fig.add_subplot()
    kh = np.array([p["kH"] for p in report["pairs"]])
    for k, t in enumerate(r["t_tilde"] for r in report["pairs"][0]["rows"]):
        ax.plot(kh, [p["rows"][k]["chem_ratio"] for p in report["pairs"]], "s-", label=f"sheet, t~ = {t:g}")
    ax.plot(kh, [p["rows"][-1]["c_ratio"] for p in report["pairs"]], "o--", color="0.4", label="c~")
    ax.axhline(1.0, color="k", lw=0.6)
    for p in report["pairs"]:
        ax.annotate(str(p["stripes"]), (p["kH"], p["rows"][-1]["chem_ratio"]), fontsize=7,
                    textcoords="offset points", xytext=(3, 3))
    ax.set_xlabel("k H of the stripes")
    ax.set_ylabel("3D / lubrication amplitude")
    ax.set_title(f"{report['layout']}: the stripes' wavelength", fontsize=9)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=130)


def _study_pairs(report):
    """(layout, nx, pair) of an aspect_<layout>.json or stripes_L<nx>.json report."""
    for p in report["pairs"]:
        lay = stripe_layout(p["stripes"]) if "stripes" in p else _layout(report["layout"])
        yield lay, p["nx"], p


def run_attribution(study_dir, depth_json, out=None, command: str = "") -> dict:
    """The 3D / lubrication ratios of every stored study in `study_dir` (aspect_*.json, stripes_*.json),
    the lubrication run again with the 3D sheet's buoyancy (sheet_buoyancy = "3d"), and both against
    the depletion's depth factor of validation.depth (depth_json, the same strips and times):
    attribution.json and .md in `out` (default study_dir)."""
    import json

    study_dir = Path(study_dir)
    out = Path(out) if out is not None else study_dir
    depth = json.loads(Path(depth_json).read_text())
    factor = {(c["layout"], c["nx"], round(r["t_tilde"], 9)): r["drive_factor"] for c in depth["cases"]
              for r in c["rows"]}
    t0 = time.perf_counter()
    rows = []
    for f in sorted(study_dir.glob("aspect_*.json")) + sorted(study_dir.glob("stripes_*.json")):
        report = json.loads(f.read_text())
        for lay, nx, p in _study_pairs(report):
            cur, scene = study_dir / f"curves_{lay.name}_L{nx}.npz", study_dir / f"strip_{lay.name}_L{nx}.toml"
            b3 = recompare(cur, scene, nx, lay, "3d")
            for r_paper, r3 in zip(p["rows"], b3):
                t = round(r_paper["t_tilde"], 9)
                fd = factor.get((lay.name, nx, t), factor.get(("fig8" if lay.name == "fig8s9" else lay.name, nx, t)))
                rows.append({"study": f.name, "layout": lay.name, "nx": nx, "L_over_H": nx / H_CELLS,
                             "t_tilde": r_paper["t_tilde"],
                             "ratio_paper": r_paper["chem_ratio"], "r_paper": r_paper["chem_r"],
                             "ratio_3d_sheet": r3["chem_ratio"], "r_3d_sheet": r3["chem_r"],
                             "rms_ratio_3d_sheet": r3["chem_rms_ratio"], "depth_factor": fd,
                             "residual": None if fd is None else r3["chem_ratio"] / fd})
    report = {"command": command, "study_dir": study_dir.as_posix(), "depth": Path(depth_json).as_posix(),
              "rows": rows, "wall_s": time.perf_counter() - t0}
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "attribution.json", dumps(report))
    lines = ["# The 3D / lubrication sheet ratio, attributed", "",
             f"`{command}` ({report['wall_s']:.0f} s, the lubrication only: the 3D curves are the stored studies'). "
             "ratio: the chemically driven amplitude, 3D / lubrication (peak to peak, means removed); paper: eqn "
             "(23)'s sheet, as dense as the solvent; 3D sheet: the lubrication's sheet given the 3D sheet's weight "
             "in the solution (sheet_buoyancy_over_C0 = -excess / (rho0 beta C0)); depth: the 3D depletion's floor "
             "drive over the depth-mixed one (validation/depth.py); residual = ratio (3D sheet) / depth.", "",
             "| study | layout | L/H | t~ | ratio, paper | r | ratio, 3D sheet | r | RMS ratio, 3D sheet | depth "
             "| residual |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['study']} | {r['layout']} | {r['L_over_H']:.3g} | {r['t_tilde']:g} | "
                     f"{_g(r['ratio_paper'])} | {_g(r['r_paper'])} | {_g(r['ratio_3d_sheet'])} | {_g(r['r_3d_sheet'])} "
                     f"| {_g(r['rms_ratio_3d_sheet'])} | {_g(r['depth_factor'], '.3f')} | {_g(r['residual'])} |")
    write_text_atomic(out / "attribution.md", "\n".join(lines) + "\n")
    return report

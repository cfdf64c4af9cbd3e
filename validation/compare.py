"""Lubrication model vs 3D simulation: the comparisons of the paper's Figs 6 and 8, as numbers.

Pairs (docs/model-notes.md, 1.1, and the scene files):

* ``fig6``: lubrication scene fig6 (central catalase patch 0.3..0.7, t~ = 0.004, 0.008, 0.012)
  vs 3D scene fig2b (catalase on the central 12 x 12 nodes of the 16 x 16 sheet, AP rim, urease
  side walls; under H2O2 only, so only catalase works).  Time scale tau_Ra and concentration
  scale C0 = r L^2 / D of ``lubrication.params.PhysicalParameters()`` (the Methods' list,
  L = 4 mm): tau_Ra = 2.07e3 s, C0 = 55.9 mol/m^3.
* ``fig8``: lubrication scene fig8 (four catalase stripes, t~ = 0.004) vs 3D scene fig4b (the
  striped strip under H2O2).  The paper's Fig 8 numbers (Ra 1, B 6e-8, D~ = Q = 0.06) are not one
  consistent set for L = 10 mm (with C0 = r L^2/D, tau_Ra does not depend on L and gives
  D~ = 0.03).  We take the time scale from D~ = tau D / L^2 (the number that sets the
  concentration profile): tau = 0.06 L^2 / D = 4.2e3 s, and C0 = r L^2 / D = 350 mol/m^3 for
  L = 10 mm, so that Q = tau r / C0 = 0.06 as well.

3D -> lubrication variables: c~ = (c_ini - <c>_z) / C0 with c_ini the 3D scene's C_init of H2O2
(55.6 mol/m^3) and C0 the lubrication's; h~ = z / h0 with h0 the 3D sheet's initial node height
(1.2 r0 = 1.56 dx = 0.156 mm).  x/L from the left wall, L = each model's own chamber length
(3D: nx dx = 4.2 mm and 10.2 mm; lubrication: 4 mm and 10 mm).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chemomorph.config import dumps
from chemomorph.io import write_text_atomic

from . import metrics
from .profiles import save_profiles
from .runs import run_3d, run_lubrication

__all__ = ["PAIRS", "Pair", "compare_pair", "dt_study", "run_comparison", "write_report"]

PAPER_DT = 1.67e-3   # s, the paper's lattice time step

# The comparison is an early-time one (8-25 s) against the lubrication model's c_ini = C0 and a
# sheet settling from 1.2 r0: it keeps the sheet density and reactant concentration its numbers
# (validation/README.md) were measured with, whatever the long-run scenes are tuned to, and the
# C_init-referenced buoyancy they were measured with (at 8-25 s the reactant is still at C_init, so
# the scenes' plane-mean reference would change them only at the compressibility-error level).
# It keeps the numerics they were measured with too: dt = 10 x the paper's for the scene's own dt
# (--quick), double precision, the species every step and the node-wall contact at the nodes' r0.
VALIDATION_SETS = ("sheet.excess_density=0.008", "species.H2O2.C_init=55.6", "fluid.buoyancy_reference=fixed",
                   "domain.dt=1.67e-2", "fluid.precision=double", "domain.species_every=1", "sheet.wall_r0_dx=1.3")


@dataclass(frozen=True)
class Pair:
    name: str
    lubrication: str
    three_d: str
    t_tilde: tuple
    L: float                 # lubrication chamber length, m
    time_scale: str          # "Ra" or "D~" (see module docstring)
    h_probes: tuple          # x/L at which the sheet shape is reported
    expected: str            # what the paper says, for the report
    sets_3d: tuple = ()      # --set overrides of the 3D scene that every run of this pair uses


    def scales(self, model):
        from lubrication.params import PhysicalParameters

        phys = PhysicalParameters(L=self.L)
        if self.time_scale == "Ra":
            tau = phys.time_scale("Ra")
        elif self.time_scale == "D~":
            tau = model.D * phys.time_scale("D")
        else:
            raise ValueError(f"Pair.time_scale = {self.time_scale!r}; allowed 'Ra', 'D~'")
        return tau, phys.concentration_scale


PAIRS = {
    "fig6": Pair("fig6", "fig6", "fig2b", (0.004, 0.008, 0.012), 4e-3, "Ra",
                 (0.25, 0.3, 0.5, 0.7, 0.75),
                 "edges and centre of the sheet move down, x/L ~ 0.3 and 0.7 move up", VALIDATION_SETS),
    "fig8": Pair("fig8", "fig8", "fig4b", (0.004,), 10e-3, "D~", (),
                 "four peaks in the sheet profile, periodic c~", VALIDATION_SETS),
}


def _lub_model(pair):
    from lubrication.scene import load_scene

    return load_scene(pair.lubrication).runs[0][1]


def passive_sets(pair):
    """--set list that switches off the chemistry of the 3D sheet (every enzyme rate = 0); pair: a Pair
    or a 3D scene name."""
    from fullsim.scene import load_scene

    rates = load_scene(pair if isinstance(pair, str) else pair.three_d)["sheet"]["rates"]
    return [f"sheet.rates.{e}=0.0" for e in sorted(rates)]


def compare_pair(pair, t_tilde=None, sets=(), threads=1, passive=True):
    """Run both models of a pair at t_tilde (default: the paper's times) and compare.

    passive: also run the 3D scene with every sheet enzyme rate set to 0 (same settling of the
    sheet from its initial height, no chemistry) and compare the chemically driven part
    h~(reacting) - h~(passive) with the lubrication h~ - 1 as well."""
    if isinstance(pair, str):
        if pair not in PAIRS:
            raise ValueError(f"pair = {pair!r}; known: {sorted(PAIRS)}")
        pair = PAIRS[pair]
    ts = sorted(pair.t_tilde if t_tilde is None else t_tilde)
    model = _lub_model(pair)
    tau, C0 = pair.scales(model)
    lub = run_lubrication(pair.lubrication, ts)
    times_s = [t * tau for t in ts]
    sets = list(pair.sets_3d) + list(sets)
    tri = run_3d(pair.three_d, times_s, sets=sets, threads=threads)
    pas = run_3d(pair.three_d, times_s, sets=list(sets) + passive_sets(pair), threads=threads) if passive else None
    s0, s1 = lub.sheet_span
    probes_h = tuple(pair.h_probes) if pair.h_probes else ()
    results = []
    curves = []
    for k, t in enumerate(ts):
        c3 = tri.c[k] / C0
        cmp_c, _ = metrics.compare_profiles(lub.x_chamber, lub.c[k], tri.x_chamber, c3)
        # total depletion per unit width: integral of c~ over x in metres (each model's own L)
        L3 = tri.meta["shape"][0] * tri.meta["dx_m"]
        cmp_c["integral_ratio_b_over_a"] = float(np.sum(c3) * L3 / c3.size / _integral(lub.x_chamber, lub.c[k], pair.L))
        hx3, h3 = tri.x_sheet[k], tri.h[k] - 1.0
        order = np.argsort(hx3)
        hx3, h3 = hx3[order], h3[order]
        lo, hi = max(lub.x_sheet[0], hx3[0]), min(lub.x_sheet[-1], hx3[-1])
        probes = (lo,) + tuple(p for p in probes_h if lo <= p <= hi) + (hi,)
        h_lub = lub.h[k] - 1.0
        cmp_h, grid_h = metrics.compare_profiles(lub.x_sheet, h_lub, hx3, h3, remove_mean=True, probes=probes)
        raw_h, _ = metrics.compare_profiles(lub.x_sheet, h_lub, hx3, h3, remove_mean=False)
        row = {"t_tilde": t, "time_s_lubrication": t * tau, "time_s_3d": tri.time_s[k], "step_3d": tri.steps[k],
               "c_tilde": cmp_c, "h_shape": cmp_h,
               "h_raw": {key: raw_h[key] for key in ("amplitude_a", "amplitude_b", "mean_a", "mean_b",
                                                     "normalised_l2", "correlation")}}
        cv = {"t": t, "lub_c": (lub.x_chamber, lub.c[k]), "tri_c": (tri.x_chamber, c3),
              "lub_h": (lub.x_sheet, h_lub), "tri_h": (hx3, h3), "grid_h": grid_h}
        if pas is not None:
            # same node order in both runs: the chemically driven part node by node
            dh = (tri.h[k] - pas.h[k])[order]
            cmp_d, grid_d = metrics.compare_profiles(lub.x_sheet, h_lub, hx3, dh, remove_mean=False, probes=probes)
            cmp_ds, grid_ds = metrics.compare_profiles(lub.x_sheet, h_lub, hx3, dh, remove_mean=True, probes=probes)
            row["h_chem"], row["h_chem_shape"] = cmp_d, cmp_ds
            row["passive_c_tilde_max"] = float(np.abs(pas.c[k] / C0).max())
            row["passive_h_mean_minus_1"] = float(pas.h[k].mean() - 1.0)
            cv["tri_dh"] = (hx3, dh)
            cv["grid_ds"] = grid_ds
        results.append(row)
        curves.append(cv)
    info = {"pair": pair.name, "lubrication_scene": pair.lubrication, "scene_3d": pair.three_d,
            "paper_says": pair.expected, "tau_s": tau, "time_scale": pair.time_scale, "C0": C0,
            "c_ini_3d": tri.c_ini, "h0_3d_lu": tri.h0_lu,
            "lubrication_sheet_span": [s0, s1], "lubrication_chamber_L_m": pair.L,
            "lubrication_wall_s": lub.wall_s, "lubrication_solver": lub.stats,
            "wall_3d_s": tri.wall_s, "build_3d_s": tri.build_s, "dt_3d_s": tri.dt, "steps_3d": tri.steps[-1],
            "steps_per_s_3d": tri.meta["steps_per_s"], "meta_3d": tri.meta, "sets_3d": tri.sets,
            "wall_3d_passive_s": None if pas is None else pas.wall_s,
            "sets_3d_passive": None if pas is None else pas.sets,
            "times": results}
    return info, curves, (tri, pas)


def dt_study(pair, t_tilde, factor, reference, threads=1):
    """The pair rerun with the 3D scene at dt = factor x the paper's dt.

    reference = (reacting, passive) Profiles3D at the scene's own dt.  Returns the relative L2
    change of the 3D profiles against the reference and the comparison with the lubrication
    model at this dt (the same numbers as compare_pair)."""
    if isinstance(pair, str):
        pair = PAIRS[pair]
    if not (isinstance(factor, (int, float)) and factor > 0):
        raise ValueError(f"dt factor = {factor!r}; must be > 0 (multiple of the paper's dt {PAPER_DT} s)")
    ts = sorted(t_tilde)
    ref, ref_pas = reference
    info, _, (alt, alt_pas) = compare_pair(pair, ts, sets=[f"domain.dt={factor * PAPER_DT!r}"], threads=threads,
                                           passive=ref_pas is not None)
    C0 = info["C0"]
    rows = []
    for k, t in enumerate(ts):
        ha, hr = alt.h[k] - 1.0, ref.h[k] - 1.0
        sa, sr = ha - ha.mean(), hr - hr.mean()
        ca, cr = alt.c[k] / C0, ref.c[k] / C0
        row = {"t_tilde": t, "time_s_alt": alt.time_s[k], "time_s_ref": ref.time_s[k],
               "h_rel_diff": _rel(ha, hr), "h_shape_rel_diff": _rel(sa, sr), "c_rel_diff": _rel(ca, cr),
               "h_shape_amplitude_alt": float(np.abs(sa).max()), "h_shape_amplitude_ref": float(np.abs(sr).max()),
               "c_amplitude_alt": float(np.abs(ca).max()), "c_amplitude_ref": float(np.abs(cr).max()),
               "vs_lubrication": {key: info["times"][k][key] for key in ("c_tilde", "h_shape", "h_chem", "h_chem_shape")
                                  if key in info["times"][k]}}
        if alt_pas is not None:
            da, dr = alt.h[k] - alt_pas.h[k], ref.h[k] - ref_pas.h[k]
            row.update({"h_chem_rel_diff": _rel(da, dr), "h_chem_amplitude_alt": float(np.abs(da).max()),
                        "h_chem_amplitude_ref": float(np.abs(dr).max())})
        rows.append(row)
    return {"dt_alt_s": alt.dt, "dt_ref_s": ref.dt, "factor": factor,
            "wall_alt_s": info["wall_3d_s"] + (info["wall_3d_passive_s"] or 0.0),
            "steps_alt": alt.steps[-1], "tau_alt": alt.meta["tau"],
            "note": "relative L2 difference ||q(dt_alt) - q(dt_ref)|| / ||q(dt_ref)|| over sheet nodes / x cells",
            "rows": rows}


def _integral(x, q, L):
    """Integral over the chamber of a cell-centred profile on equal cells of x/L: mean x L."""
    q = np.asarray(q, float)
    if q.sum() == 0.0:
        return float("inf")
    return float(np.mean(q) * L)


def _rel(a, b):
    nb = float(np.sqrt(np.sum(b * b)))
    return None if nb == 0 else float(np.sqrt(np.sum((a - b) ** 2)) / nb)


def run_comparison(out, quick=False, pairs=("fig6", "fig8"), dt_factors=(10.0, 0.5), passive=True, threads=1,
                   command=None):
    """The whole comparison; writes comparison.json, comparison.md, one PNG per pair and the 3D
    reference's curves (profiles_<pair>.npz, validation.profiles: what paper_figs draws) into out.

    The 3D side runs at the paper's dt (PAPER_DT), the reference; quick: only the first time of each
    pair, at the 3D scene's own dt (10 x the paper's, about 10 x cheaper), which the report states.
    dt_factors: the 3D time-step study on every pair against the reference, at these multiples of
    the paper's dt (default: the scenes' 10 and the refinement 0.5), skipped with quick."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    ref_sets = [] if quick else [f"domain.dt={PAPER_DT!r}"]
    report = {"command": command, "quick": bool(quick), "pairs": {}, "dt_study": {},
              "reference_dt": "the 3D scene's own dt (--quick)" if quick else f"the paper's, {PAPER_DT} s"}
    for name in pairs:
        if name not in PAIRS:
            raise ValueError(f"pairs: {name!r} unknown; known {sorted(PAIRS)}")
        pair = PAIRS[name]
        ts = pair.t_tilde[:1] if quick else pair.t_tilde
        info, curves, ref = compare_pair(pair, ts, sets=ref_sets, threads=threads, passive=passive)
        report["pairs"][name] = info
        png = out / f"compare_{name}.png"
        plot_pair(info, curves, png)
        info["png"] = png.name
        info["profiles"] = save_profiles(out / f"profiles_{name}.npz", info, curves, ref[0].flow).name
        if dt_factors and not quick:
            report["dt_study"][name] = [dt_study(pair, ts, f, ref, threads=threads) for f in dt_factors]
    report["total_wall_s"] = time.perf_counter() - t0
    write_report(report, out)
    return report


def _fmt(v, spec=".3g"):
    if v is None:
        return "n/a"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x, ".3f") for x in v) + "]"
    return format(v, spec)


def write_report(report, out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "comparison.json", dumps(report))
    lines = ["# Lubrication vs 3D: numbers", "",
             "a = lubrication, b = 3D.  c~ = (c_ini - c)/C0 depth averaged in y = L/2; h~ - 1 on the sheet "
             "mid-line (shape: each profile minus its mean on the common x range).  L2 = rms of the "
             "difference of the two profiles each divided by its own max |.| (0: same shape); r: correlation.",
             ""]
    if report.get("reference_dt"):
        quick = " Not the reference: a quick look." if report.get("quick") else ""
        lines += [f"The 3D side runs at {report['reference_dt']}.{quick}", ""]
    for name, info in report["pairs"].items():
        lines += [f"## {name}: lubrication {info['lubrication_scene']} vs 3D {info['scene_3d']}", "",
                  f"Paper: {info['paper_says']}.  tau = {info['tau_s']:.4g} s ({info['time_scale']}), "
                  f"C0 = {info['C0']:.4g} mol/m^3, 3D c_ini = {info['c_ini_3d']:.4g} mol/m^3, "
                  f"3D h0 = {info['h0_3d_lu']:.4g} dx.  Total depletion (integral of c~ over x in m) 3D / lubrication: "
                  + ", ".join(f"{_fmt(r['c_tilde']['integral_ratio_b_over_a'])} (t~ = {r['t_tilde']:g})"
                              for r in info["times"]) + ".", "",
                  "| t~ | t (s) 3D | quantity | amp a | amp b | b/a | L2 | r "
                  "| maxima a | maxima b | minima a | minima b |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for row in info["times"]:
            keys = [("c~", "c_tilde"), ("h~-1 shape", "h_shape")]
            if "h_chem" in row:
                keys += [("h~-1 chem (3D minus passive)", "h_chem"), ("h~-1 chem shape", "h_chem_shape")]
            for q, key in keys:
                m = row[key]
                lines.append(f"| {row['t_tilde']:g} | {row['time_s_3d']:.3g} | {q} | {_fmt(m['shape_amplitude_a'])} | "
                             f"{_fmt(m['shape_amplitude_b'])} | {_fmt(m['amplitude_ratio_b_over_a'])} | "
                             f"{_fmt(m['normalised_l2'])} | {_fmt(m['correlation'])} | "
                             f"{_fmt(m['extrema_a']['maxima'])} | {_fmt(m['extrema_b']['maxima'])} | "
                             f"{_fmt(m['extrema_a']['minima'])} | {_fmt(m['extrema_b']['minima'])} |")
            r = row["h_raw"]
            lines.append(f"| {row['t_tilde']:g} | {row['time_s_3d']:.3g} | h~-1 raw (mean a {r['mean_a']:.3g}, "
                         f"b {r['mean_b']:.3g}) | {_fmt(r['amplitude_a'])} | {_fmt(r['amplitude_b'])} | "
                         f"{_fmt(None if not r['amplitude_a'] else r['amplitude_b'] / r['amplitude_a'])} | "
                         f"{_fmt(r['normalised_l2'])} | {_fmt(r['correlation'])} | | | | |")
        lines.append("")
        last = info["times"][-1]
        probes = last["h_shape"]["probes"]
        if probes:
            chem = last.get("h_chem_shape", {}).get("probes", {})
            lines += [f"Sheet shape (h~ - 1 minus its mean over the common x range) at t~ = {last['t_tilde']:g}:", "",
                      "| x/L | lubrication | 3D | 3D chem (minus passive) |", "|---|---|---|---|"]
            lines += [f"| {p} | {v['a']:.3g} | {v['b']:.3g} | {_fmt(chem.get(p, {}).get('b'))} |"
                      for p, v in probes.items()]
            lines.append("")
        lines += [f"Wall time: lubrication {info['lubrication_wall_s']:.3g} s; 3D {info['wall_3d_s']:.4g} s for "
                  f"{info['steps_3d']} steps of dt = {info['dt_3d_s']:.4g} s ({info['steps_per_s_3d']:.3g} steps/s; "
                  f"build {info['build_3d_s']:.3g} s).", ""]
    for name, st in ((n, st) for n, studies in report.get("dt_study", {}).items() for st in studies):
        lines += [f"## 3D time-step study ({name}): dt = {st['dt_alt_s']:.4g} s vs {st['dt_ref_s']:.4g} s", "",
                  st["note"] + f"; the dt = {st['dt_alt_s']:.4g} s run took {st['wall_alt_s']:.4g} s "
                  f"({st['steps_alt']} steps).", "",
                  "| t~ | h~-1 | h~-1 shape | h~-1 chem | c~ "
                  "| shape amp (alt, ref) | chem amp (alt, ref) | c~ amp (alt, ref) |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in st["rows"]:
            chem = (f"{r['h_chem_amplitude_alt']:.3g}, {r['h_chem_amplitude_ref']:.3g}"
                    if "h_chem_rel_diff" in r else "n/a")
            lines.append(f"| {r['t_tilde']:g} | {_fmt(r['h_rel_diff'])} | {_fmt(r['h_shape_rel_diff'])} | "
                         f"{_fmt(r.get('h_chem_rel_diff'))} | "
                         f"{_fmt(r['c_rel_diff'])} | "
                         f"{r['h_shape_amplitude_alt']:.3g}, {r['h_shape_amplitude_ref']:.3g} | "
                         f"{chem} | {r['c_amplitude_alt']:.3g}, {r['c_amplitude_ref']:.3g} |")
        lines.append("")
        lines += [f"Against the lubrication model at dt = {st['dt_alt_s']:.4g} s (tau = {st['tau_alt']:.3g}):", "",
                  "| t~ | quantity | amp a | amp b | b/a | L2 | r | maxima b | minima b |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in st["rows"]:
            for q, m in r["vs_lubrication"].items():
                lines.append(f"| {r['t_tilde']:g} | {q} | {_fmt(m['shape_amplitude_a'])} | "
                             f"{_fmt(m['shape_amplitude_b'])} | "
                             f"{_fmt(m['amplitude_ratio_b_over_a'])} | {_fmt(m['normalised_l2'])} | "
                             f"{_fmt(m['correlation'])} | {_fmt(m['extrema_b']['maxima'])} | "
                             f"{_fmt(m['extrema_b']['minima'])} |")
        lines.append("")
    if report.get("command"):
        lines.append(f"Command: `{report['command']}`.  ")
    lines.append(f"Total wall time {report.get('total_wall_s', float('nan')):.4g} s.")
    (out / "comparison.md").write_text("\n".join(lines) + "\n")


def plot_pair(info, curves, path):
    from matplotlib.figure import Figure  # no pyplot: no global backend or figure state

    n = len(curves)
    ncol = 4 if "tri_dh" in curves[0] else 3
    fig = Figure(figsize=(4.3 * ncol, 3.2 * n))
    ax = fig.subplots(n, ncol, squeeze=False)
    for r, cv in enumerate(curves):
        a = ax[r, 0]
        a.plot(*cv["lub_c"], "-", label="lubrication")
        a.plot(*cv["tri_c"], "o-", ms=3, label="3D")
        a.set_title(f"c~ at t~ = {cv['t']:g}")
        a.set_xlabel("x/L")
        a.legend(fontsize=8)
        a = ax[r, 1]
        xg, ga, gb = cv["grid_h"]
        for g, lab in ((ga, "lubrication"), (gb, "3D")):
            amp = np.abs(g).max()
            if amp > 0:
                a.plot(xg, g / amp, label=f"{lab} (amp {amp:.2g})")
        a.set_title("sheet shape: (h~ - 1 - mean) / amplitude")
        a.set_xlabel("x/L")
        a.legend(fontsize=8)
        a = ax[r, 2]
        a.plot(*cv["lub_h"], "-", label="lubrication")
        a.plot(*cv["tri_h"], "o-", ms=3, label="3D")
        a.set_title("h~ - 1 (raw)")
        a.set_xlabel("x/L")
        a.legend(fontsize=8)
        if ncol == 4:
            a = ax[r, 3]
            xl, hl = cv["lub_h"]
            xd, dh = cv["tri_dh"]
            a.plot(xl, hl, "-", label="lubrication h~ - 1")
            a.plot(xd, dh, "o-", ms=3, label="3D h~(react) - h~(passive)")
            a.set_title("chemically driven part")
            a.set_xlabel("x/L")
            a.legend(fontsize=8)
    fig.suptitle(f"{info['pair']}: lubrication {info['lubrication_scene']} vs 3D {info['scene_3d']}")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


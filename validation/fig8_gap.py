"""python -m validation.fig8_gap [--width-nodes N] [--ny CELLS]

Where the Fig 8 gap comes from: the 3D strip's chemically driven sheet amplitude at t~ = 0.004
against the lubrication model's, with the two suspects changed one at a time.

* Side flow in y (the 3D strip is 1.05 mm wide in a 1.5 mm chamber; the lubrication model is an
  x-z model of an infinitely wide strip): the 3D pair rerun on a wide strip, `--width-nodes`
  nodes across (default 28 = 4.05 mm) in a box `--ny` cells wide (default 45), the stripes
  running across the whole width.
* The lubrication numbers: Fig 8 prints Ra = 1, B = 6e-8 with D~ = 0.06, which for L = 10 mm is
  not one physical set (validation/README.md); the set that matches tau = D~ L^2/D and the 3D
  sheet's bending stiffness F = kappa_b / b0 (kappa_b = 0.25 pN mm^2) is computed by
  lubrication.params and run, and B is scanned at that Ra.

Prints two markdown tables (3D strips; lubrication sets); every number is computed here.
"""
import argparse
import time

import numpy as np

from . import compare as C
from .runs import run_lubrication

T_TILDE = 0.004


def _patch_sets(cfg, n_j):
    """--set value that widens every [[sheet.patch]] of cfg across all n_j node rows."""
    items = []
    for p in cfg["sheet"]["patch"]:
        items.append(f'{{enzyme = "{p["enzyme"]}", i = [{p["i"][0]}, {p["i"][1]}], j = [0, {n_j - 1}]}}')
    return "sheet.patch=[" + ", ".join(items) + "]"


def three_d(width_nodes=None, ny=None):
    """Chemically driven sheet shape of the 3D pair against the printed lubrication fig8: its
    amplitude, the ratio, L2, r; the c~ amplitude ratio; the 3D wall time (s)."""
    from fullsim.scene import load_scene

    pair = C.PAIRS["fig8"]
    sets = ()
    if width_nodes is not None:
        cfg = load_scene(pair.three_d)
        nx, _, nz = cfg["domain"]["shape"]
        ni = cfg["sheet"]["nodes"][0]
        sets = (f"domain.shape=[{nx}, {ny}, {nz}]", f"sheet.nodes=[{ni}, {width_nodes}]",
                _patch_sets(cfg, width_nodes))
    info = C.compare_pair(pair, sets=sets)[0]
    row = info["times"][0]
    m = row["h_chem_shape"]
    return dict(ratio=m["amplitude_ratio_b_over_a"], shape_amp_b=m["shape_amplitude_b"], l2=m["normalised_l2"],
                r=m["correlation"], c_ratio=row["c_tilde"]["amplitude_ratio_b_over_a"], wall=info["wall_3d_s"])


def lubrication_shape_amplitude(overrides=()):
    p = run_lubrication("fig8", [T_TILDE], list(overrides))
    h = np.asarray(p.h[0]) - 1.0
    return float(np.abs(h - h.mean()).max())


def consistent_set(kappa_b=0.25e-18, spacing_dx=1.5, dx=1e-4, L=10e-3, D_tilde=0.06):
    """Ra and B of the fig8 lubrication model for tau = D~ tau_D (the choice of the comparison)
    and the 3D sheet's F = kappa_b / b0 (lubrication.params)."""
    from lubrication.params import PhysicalParameters

    p = PhysicalParameters(L=L, F=kappa_b / (spacing_dx * dx))
    tau = D_tilde * p.time_scale("D")
    return tau / p.time_scale("Ra"), tau / p.time_scale("B"), tau


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m validation.fig8_gap", description=__doc__.split("\n\n")[1])
    ap.add_argument("--width-nodes", type=int, default=28)
    ap.add_argument("--ny", type=int, default=45)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    narrow = three_d()
    wide = three_d(a.width_nodes, a.ny)
    ra, b, tau = consistent_set()
    lines = ["| 3D strip | chem shape amp 3D | / lubrication (Ra 1, B 6e-8) | shape L2 | r | c~ 3D / lub "
             "| 3D wall (s) |",
             "|---|---|---|---|---|---|---|"]
    for name, r in ((f"{C.PAIRS['fig8'].three_d} (60 x 8 nodes)", narrow),
                    (f"{a.width_nodes} nodes wide, ny = {a.ny}", wide)):
        lines.append(f"| {name} | {r['shape_amp_b']:.3g} | {r['ratio']:.2f} | {r['l2']:.3f} | {r['r']:.3f} | "
                     f"{r['c_ratio']:.3f} | {r['wall']:.1f} |")
    lines += ["", f"Consistent lubrication set for the 3D sheet (tau = {tau:.4g} s): Ra = {ra:.3g}, B = {b:.3g}", "",
              "| lubrication fig8 | shape amp | 3D (60 x 8) / it |", "|---|---|---|"]
    for ov in ([], [f"Ra={ra:.3g}"], *([f"Ra={ra:.3g}", f"B={bb:.3g}"] for bb in (3e-8, 1.5e-8, 1e-8, b))):
        amp = lubrication_shape_amplitude(ov)
        lines.append(f"| {' '.join(ov) or 'printed (Ra 1, B 6e-8)'} | {amp:.3g} | {narrow['shape_amp_b'] / amp:.3g} |")
    lines.append(f"\nTotal wall time {time.perf_counter() - t0:.1f} s.")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

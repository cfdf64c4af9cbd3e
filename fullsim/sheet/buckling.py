"""The sheet alone on the floor under an inward in-plane load: the compression at which it buckles.

    python -m fullsim.sheet.buckling SCENE [--set KEY=VALUE ...] [--load S1,S2,...] [--bump B] [--json]

The paper's shapes form as "the chemically generated inward flows drag the edges or center of the
elastic sheet upward": the floor current that converges on the sheet pushes its nodes inwards,
compresses the sheet in its plane and, past a threshold, buckles it up against its weight. Here the
flow is replaced by a conservative inward load on every node,

    f = -s W_n (r - r_c) / (L / 2)        (in the plane; r_c the flat sheet's centre, fixed)

with W_n a node's excess weight and s the load at the mid-edge in units of W_n, and the scene's
sheet (moduli, diagonal rods or not, weight, the floor's Morse repulsion, all in lattice units as
the coupled run has them) is brought to the minimum of its energy for each s (L-BFGS from the flat
sheet at z = r0 with a bump at the centre, 3 dx by default: at the loads tried lying flat on the
floor is a local minimum, as lifting any part costs its weight before the compression is released).
Printed per s: the bond strain (min, mean: fullsim.sheet.diagnostics.bond_strain), the centre's
and the highest node's height over r0, and the label of fullsim.sheet.shape. A coupled
run's snapshot reports its own `bond_strain` (python -m fullsim.sheet.shape FILE.npz): set beside
this table it says how far from buckling the flow holds the sheet. The load is a model of the
flow's: it says what compression the flat sheet stands; the buckled states it leads to (drawn in
until they meet the lid) are not the flow's.
"""
from __future__ import annotations

import argparse
import json

import numpy as np
from scipy.optimize import minimize

from . import diagnostics, network, shape
from .section import _spec as parse_sheet
from .spec import to_lattice

__all__ = ["problem", "equilibrium", "scan", "main"]

DEFAULT_LOADS = (0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0)
BUMP_DX = 3.0      # dx: flat on the floor is a local minimum at the loads tried (lifting costs weight first)


def _sheet(cfg):
    from ..scene import build_units

    spec = parse_sheet(cfg["sheet"])
    shape_ = tuple(int(v) for v in cfg["domain"]["shape"])
    lat = to_lattice(spec, build_units(cfg), shape_)
    net = network.square_network(*spec.nodes, lat.b0, spec.shear_bonds)
    return spec, lat, net, shape_


def problem(cfg, load: float, bump: float = BUMP_DX):
    """(energy, start, spec, lat): energy(x) -> (E / W_n, dE/dx / W_n) of the flattened positions x under
    the load s = `load`, and the start, the flat sheet at z = r0 with a centred bump of `bump` dx."""
    spec, lat, net, box = _sheet(cfg)
    if lat.weight <= 0.0:
        raise ValueError("[sheet] excess_density must be > 0: the load is measured in node weights")
    forces = network.make_sheet_forces(net, lat.kappa_s, lat.kappa_b, lat.epsilon, lat.omega, lat.r0, box,
                                       lat.weight, r0_wall=lat.r0_wall)
    pos0 = network.flat_positions(net, (*lat.origin[:2], lat.r0_wall))
    c = pos0[:, :2].mean(0)
    half = 0.5 * max(np.ptp(pos0[:, 0]), np.ptp(pos0[:, 1]))
    r2 = ((pos0[:, :2] - c) ** 2).sum(1)
    pos0[:, 2] += bump * np.exp(-r2 / (0.25 * half) ** 2)
    k = load * lat.weight / half
    W = lat.weight

    def energy(x):
        p = x.reshape(-1, 3)
        f, e, _, _ = forces(p)
        d = p[:, :2] - c
        E = e["stretch"] + e["bend"] + e["steric"] + W * p[:, 2].sum() + 0.5 * k * (d * d).sum()
        g = -f
        g[:, :2] += k * d
        return E / W, g.ravel() / W       # in node weights: gradients of order one

    return energy, pos0.ravel(), spec, lat


def equilibrium(cfg, load: float, bump: float = BUMP_DX, gtol: float = 1e-9, maxiter: int = 20000) -> dict:
    """The sheet's energy minimum under the inward load s = `load` (mid-edge, in node weights), from the
    flat sheet with a centred bump of height `bump` (dx)."""
    energy, x0, spec, lat = problem(cfg, load, bump)
    res = minimize(energy, x0, jac=True, method="L-BFGS-B",
                   options={"gtol": gtol, "ftol": 1e-15, "maxiter": maxiter, "maxcor": 30})
    pos = res.x.reshape(-1, 3)
    n_i, n_j = spec.nodes
    lo, mean, _ = diagnostics.bond_strain(pos, n_i, n_j, lat.b0)
    centre, _ = diagnostics.heights(pos, n_i, n_j)
    lab = shape.classify(pos, (n_i, n_j), lat.r0_wall, lat.b0)
    return {"load": float(load), "strain_min": lo, "strain_mean": mean, "centre_h": centre - lat.r0_wall,
            "max_h": float(pos[:, 2].max() - lat.r0_wall), "label": lab["label"], "converged": bool(res.success),
            "max_force_per_weight": float(np.abs(res.jac).max()), "iterations": int(res.nit),
            "positions": pos}


def scan(cfg, loads=DEFAULT_LOADS, bump: float = BUMP_DX) -> list[dict]:
    return [equilibrium(cfg, s, bump) for s in loads]


def main(argv=None) -> int:
    from ..scene import load_scene

    ap = argparse.ArgumentParser(prog="python -m fullsim.sheet.buckling",
                                 description="Fluid-free: the scene's sheet on the floor under an inward "
                                             "in-plane load; where it buckles.")
    ap.add_argument("scene")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--load", default=",".join(f"{v:g}" for v in DEFAULT_LOADS),
                    help="mid-edge loads s in node weights, comma-separated (default %(default)s)")
    ap.add_argument("--bump", type=float, default=BUMP_DX,
                    help="height (dx) of the centred bump the minimisation starts from (default %(default)s)")
    ap.add_argument("--json", action="store_true", help="one JSON line per load")
    a = ap.parse_args(argv)
    try:
        loads = [float(v) for v in a.load.split(",") if v.strip()]
    except ValueError:
        ap.error(f"--load {a.load!r}: comma-separated numbers >= 0")
    if not loads or any(not np.isfinite(v) or v < 0 for v in loads):
        ap.error(f"--load {a.load!r}: comma-separated numbers >= 0")
    cfg = load_scene(a.scene, a.set)
    if not a.json:
        print("| load s (node weights at the mid-edge) | bond strain min | mean | centre (dx) | highest (dx) "
              "| label | converged |\n|---|---|---|---|---|---|---|")
    for s in loads:
        r = equilibrium(cfg, s, a.bump)
        r.pop("positions")
        if a.json:
            print(json.dumps({"scene": a.scene, **r}))
        else:
            print(f"| {s:g} | {r['strain_min']:+.4f} | {r['strain_mean']:+.4f} | {r['centre_h']:.2f} "
                  f"| {r['max_h']:.2f} | {r['label']} | {'yes' if r['converged'] else 'no'} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

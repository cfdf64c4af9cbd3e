"""The solutal drive of a scene at its start, against the weight of its sheet.

    python -m fullsim.sheet.drive SCENE [SCENE ...] [--set KEY=VALUE ...]

For every enzyme source that works in the scene (sheet patches and enzyme-coated walls whose
substrate has an initial value), the molar rate at the initial substrate concentration,

    R = r_max S C_init / (K_M + C_init)        (first-order walls: r_max S C_init / K_M)

with S the coated area (sheet: nodes of that enzyme x coated area per node; wall: the face), and
its buoyancy flux, the volume of density deficit made per second,

    Q = R (sum_p y_p beta_p - beta_substrate)  [m^3/s]

(y_p: moles of product p per mole of substrate; beta from the scene's species, else Table 1).
Q > 0 makes the fluid denser where the source is, Q < 0 lighter.  The sheet's excess weight
W = V_sheet (rho_s - rho0) g is printed beside it: a fold grows when the flow the sources drive
lifts the sheet against W, so |Q| / (W / (rho0 g)) (1/s) compares scenes on one sheet.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from .. import chemistry
from .section import _spec as parse_sheet
from .spec import G, enzyme_map

FACE_AXES = {"x_lo": (1, 2), "x_hi": (1, 2), "y_lo": (0, 2), "y_hi": (0, 2), "z_lo": (0, 1), "z_hi": (0, 1)}

__all__ = ["sources", "summary", "main"]


def _species_cfg(cfg, name):
    """The scene's [species.X] table of chemical `name` (any alias), or {}."""
    want = chemistry.chemical(name).name
    for k, v in cfg.get("species", {}).items():
        if chemistry.chemical(k).name == want:
            return v
    return {}


def _beta(cfg, name):
    b = _species_cfg(cfg, name).get("beta")
    return float(b) if b is not None else chemistry.chemical(name).beta_si


def _net_beta(cfg, enz):
    out = -_beta(cfg, enz.substrate)
    for p, y in enz.product_yield().items():
        if chemistry.chemical(p).tracked:
            out += y * _beta(cfg, p)
    return out


def sources(cfg) -> list[dict]:
    """One dict per working source: where, enzyme, substrate, C_init, area S (m^2), the
    saturation C/(K_M + C), the molar rate R (mol/s) and the buoyancy flux Q (m^3/s)."""
    out = []

    def add(where, enz, r_max, area, K_M, first_order=False):
        C = float(_species_cfg(cfg, enz.substrate).get("C_init", 0.0) or 0.0)
        if C <= 0.0 or r_max <= 0.0:
            return
        sat = C / K_M if first_order else C / (K_M + C)
        R = r_max * area * sat
        out.append({"where": where, "enzyme": enz.name, "substrate": enz.substrate, "C_init": C, "area_m2": area,
                    "saturation": sat, "rate_mol_s": R, "net_beta": _net_beta(cfg, enz),
                    "buoyancy_flux_m3_s": R * _net_beta(cfg, enz)})

    if "sheet" in cfg:
        spec = parse_sheet(cfg["sheet"])
        n_i, n_j = spec.nodes
        dx = float(cfg["domain"]["dx"])
        side = ((n_i - 1) * spec.spacing_dx * dx, (n_j - 1) * spec.spacing_dx * dx)
        per_node = spec.coated_faces * side[0] * side[1] / (n_i * n_j)
        names, counts = np.unique(enzyme_map(spec), return_counts=True)
        for name, n in zip(names, counts):
            if name and name in spec.rates:
                enz = chemistry.enzyme(name)
                add(f"sheet ({n} nodes)", enz, float(spec.rates[name]), n * per_node, enz.K_M_si)
    dx = float(cfg["domain"]["dx"])
    shape = cfg["domain"]["shape"]
    for face, w in cfg.get("walls", {}).items():
        if not w.get("enzyme"):
            continue
        enz = chemistry.enzyme(w["enzyme"])
        a, b = FACE_AXES[face]
        K_M = float(w["K_M"]) if w.get("K_M") is not None else enz.K_M_si
        add(f"wall {face}", enz, float(w["r_max"]), shape[a] * shape[b] * dx * dx, K_M,
            w.get("kinetics") == "first-order")
    return out


def summary(cfg) -> dict:
    """The sources, their total buoyancy flux and the sheet's excess weight (N)."""
    src = sources(cfg)
    out = {"sources": src, "buoyancy_flux_m3_s": float(sum(s["buoyancy_flux_m3_s"] for s in src))}
    if "sheet" in cfg:
        spec = parse_sheet(cfg["sheet"])
        n_i, n_j = spec.nodes
        dx = float(cfg["domain"]["dx"])
        V = (n_i - 1) * spec.spacing_dx * dx * (n_j - 1) * spec.spacing_dx * dx * spec.thickness
        rho0 = float(cfg.get("fluid", {}).get("rho0", 1000.0))
        out["sheet_weight_N"] = V * spec.excess_density * G
        out["sheet_weight_volume_m3"] = V * spec.excess_density / rho0    # W / (rho0 g)
        if spec.excess_density > 0:
            out["flux_per_weight_1_s"] = abs(out["buoyancy_flux_m3_s"]) / out["sheet_weight_volume_m3"]
    return out


def main(argv=None) -> int:
    from ..scene import load_scene

    ap = argparse.ArgumentParser(prog="python -m fullsim.sheet.drive", description=__doc__.split("\n\n")[1])
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", action="store_true", help="one JSON line per scene instead of the table")
    a = ap.parse_args(argv)
    if not a.json:
        print("| scene | source | enzyme | C_init (mol/m^3) | C/(K_M+C) | R (mol/s) | Q (m^3/s) "
              "| sheet W/(rho0 g) (m^3) | abs(Q) / that (1/s) |\n|---|---|---|---|---|---|---|---|---|")
    for name in a.scenes:
        s = summary(load_scene(name, a.set))
        if a.json:
            print(json.dumps({"scene": name, **s}))
            continue
        for src in s["sources"]:
            print(f"| {name} | {src['where']} | {src['enzyme']} | {src['C_init']:g} | {src['saturation']:.3f} "
                  f"| {src['rate_mol_s']:.3e} | {src['buoyancy_flux_m3_s']:+.3e} | | |")
        wv, ratio = s.get("sheet_weight_volume_m3"), s.get("flux_per_weight_1_s")
        print(f"| {name} | total | | | | | {s['buoyancy_flux_m3_s']:+.3e} | "
              + (f"{wv:.3e}" if wv is not None else "") + " | " + (f"{ratio:.3e}" if ratio is not None else "")
              + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

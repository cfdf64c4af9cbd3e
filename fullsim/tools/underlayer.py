"""How much lighter is the fluid under the sheet than the fluid beside it, against the sheet's weight?

    python -m fullsim.tools.underlayer RUN [RUN ...]

Reads RUN/checkpoint.npz (concentrations and node positions at the checkpoint) and
RUN/meta.json, and prints, for the nodes still resting on the floor:

* ``deficit``: how much lighter (kg/m^3) the fluid in the first cell layer (cell centres at
  z = 0.5 dx) under those nodes is than the same layer far from the sheet (cells more than
  ``far`` dx, horizontally, from every node).  Density from the Boussinesq law the engine
  uses, rho = rho0 (1 + sum_i beta_i C_i), over the species the run tracks.
* ``load``: the upward buoyancy of that gap fluid per sheet area, deficit x gap height,
  over the sheet's excess weight per area, (rho_s - rho0) x thickness.  An order-of-magnitude
  index, not a force balance: ``load`` approaching 1 says the light gap fluid outweighs the
  sheet, so the sheet goes up with it.

Why this number: a catalytic sheet on the floor makes the fluid at and under it lighter
(catalase and AP do: H2O2 and PNPP are denser than their products; urease makes denser
fluid), so the sheet sits at the foot of its own buoyant plume.  The sheet moves with the fluid
(eqn 5), so whether it stays down is a contest between that light fluid's buoyancy and the
sheet's weight; in the runs of docs/results/log.md sheets lifted off once the
index reached ~0.8 and stayed flat at 0.5 or less.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from .runargs import add_running_run_options, scene_config


def density_field(conc, betas, rho0):
    """rho0 sum_i beta_i C_i (kg/m^3, up to the constant rho0): conc[species, x, y, z] in mol/m^3."""
    conc = np.asarray(conc, float)
    return rho0 * np.tensordot(np.asarray(betas, float), conc, axes=1)


def underlayer(conc, betas, rho0, positions, excess_density, thickness_dx, resting_below=2.0, far=4.0):
    """Density deficit under the resting part of the sheet and its load index (module docstring).

    positions in dx (lattice units, walls at 0, cell centres at k + 0.5); thickness_dx in dx.
    Returns a dict with deficit (kg/m^3), load, the number of resting nodes and of far cells.
    """
    pos = np.asarray(positions, float)
    rho = density_field(conc, betas, rho0)[:, :, 0]
    nx, ny = rho.shape
    resting = pos[pos[:, 2] < resting_below]
    xc, yc = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5, indexing="ij")
    d2 = (xc[..., None] - pos[:, 0]) ** 2 + (yc[..., None] - pos[:, 1]) ** 2
    far_cells = d2.min(axis=-1) > far * far
    if not far_cells.any():
        raise ValueError(f"underlayer: no cell of the bottom layer is more than far = {far} dx from the sheet")
    out = {"resting_nodes": int(len(resting)), "far_cells": int(far_cells.sum()),
           "deficit": float("nan"), "load": float("nan"), "gap_dx": float("nan")}
    if len(resting) == 0:
        return out
    i = np.clip(resting[:, 0].astype(int), 0, nx - 1)
    j = np.clip(resting[:, 1].astype(int), 0, ny - 1)
    deficit = float(rho[far_cells].mean() - rho[i, j].mean())
    gap = float(resting[:, 2].mean())
    out.update(deficit=deficit, gap_dx=gap,
               load=deficit * gap / (excess_density * thickness_dx) if excess_density > 0 else float("inf"))
    return out


def run_underlayer(run_dir, cfg=None, **kw):
    """underlayer() for a run directory, at its checkpoint; cfg: the scene if the run has no meta.json yet."""
    from ..scene import build_simulation

    d = Path(run_dir)
    if (d / "meta.json").exists():
        cfg = json.loads((d / "meta.json").read_text())["config"]
    elif cfg is None:
        raise FileNotFoundError(f"{d}: no meta.json (run still going?): give --scene and its --set values")
    sim = build_simulation(cfg)
    with np.load(d / "checkpoint.npz") as z:
        conc = z["conc"]
        pos = z["coupler0.positions"]
        step = int(z["time_step"])
    betas = [s.beta for s in sim.species_specs]
    if len(betas) != conc.shape[0]:
        raise ValueError(f"{d}: checkpoint has {conc.shape[0]} species fields, the scene {len(betas)}")
    from ..sheet.spec import SheetSpec

    sheet = cfg["sheet"]
    rho_excess = float(sheet.get("excess_density", SheetSpec.excess_density))
    thickness = float(sheet.get("thickness", SheetSpec.thickness)) / sim.units.dx
    res = underlayer(conc, betas, sim.units.rho0, pos, rho_excess, thickness, **kw)
    res.update(time_min=sim.units.time_si(step) / 60.0, excess_density=rho_excess)
    return res


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.underlayer", description=__doc__.splitlines()[0])
    add_running_run_options(p)
    p.add_argument("--far", type=float, default=4.0, help="far-field cells: farther than this (dx) from every node")
    a = p.parse_args(argv)
    cfg = scene_config(a)
    print("| run | t (min) | rho_s - rho0 (kg/m^3) | resting nodes | gap (dx) | deficit (kg/m^3) | load |")
    print("|---|---|---|---|---|---|---|")
    for r in a.runs:
        u = run_underlayer(r, cfg=cfg, far=a.far)
        print(f"| {r} | {u['time_min']:.0f} | {u['excess_density']:g} | {u['resting_nodes']} | {u['gap_dx']:.2f} "
              f"| {u['deficit']:.4f} | {u['load']:.2f} |")


if __name__ == "__main__":
    main()

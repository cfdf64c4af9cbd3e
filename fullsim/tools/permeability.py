"""How much fluid passes through the immersed-boundary sheet: a held net in a pressure-driven flow.

    python -m fullsim.tools.permeability [--spacing 0.75,1.0,1.5,2.0,3.0] [--tau 10.5,1.0]
                                         [--shifts 0,0.25,0.5] [--box 12] [--height 24] [--out DIR]
    python -m fullsim.tools.permeability --summary DIR      (summary.md again from DIR's JSON)

The sheet's nodes exert forces on the fluid only through the 4-point kernel, so fluid can pass
between and through them.  This measures that leak.  A square net of nodes, `spacing` dx apart, spans
a box that is periodic on all three axes, at mid-height.  Each node moves with the fluid, as in the
scenes (X += u(X) dt), and a stiff tether, F = -K (X - X0), holds it near its place.  A uniform body
force G along z drives the fluid through the net.  At steady state the net carries the whole drive,
so the pressure jump across it is dp = G H (H the box height), and the flow per area is the mean u_z
over the box, the same through every plane.  The net's permeance is

    kappa = eta <u_z> / dp        (a length: Darcy's law for a membrane, <u_z> = kappa dp / eta)

A wall would give kappa = 0.  kappa is reported in dx for each spacing and relaxation time tau (the
fluid's viscosity in lattice units: tau = 10.5 is the scenes' 20 x dt) and for each shift of the net
along x and y, its registration on the lattice.  A run whose flow is still falling at every check when
it stops is flagged: its kappa is an upper bound.

The leak velocity of the scenes' sheet under a pressure jump equal to its own weight per area,
(rho_s - rho0) t g, is kappa (rho_s - rho0) t g / eta.  It is reported in dx per 30 minutes at the
fig2b sheet's excess density, thickness and node spacing.  That is the scale of the branches'
steadiness test (0.1 dx per 30 min).
"""
from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path

import numpy as np

from fullsim.engine import Simulation
from fullsim.sheet import kernel
from fullsim.units import Units, refuse

DAMPING = 1.75         # per area of net (x spacing^2 per node): overdamps the fluid column on the tethers;
                       # per node it is the gain of an explicit feedback on u, which must stay < ~2 per step
DRIVE = 1.0e-6         # lattice force density: creeping flow (Re << 1) at every tau measured
G_SI = 9.81


class HeldNet:
    """A coupler (Simulation.couplers): nodes held at X0 by the force F = -K xi - D u(X0), where
    xi = sum of u(X0) dt is how far each node would have moved with the fluid (the tether of a node
    carried by the flow, evaluated at its place; reported as max_displacement_dx) and D damps the fluid
    column's oscillation on the tethers.  At steady state u(X0) = 0, so the damping does no work
    and the steady flow is that through a net of nodes the fluid carries."""

    def __init__(self, positions, shape, stiffness, damping, periodic):
        self.x0 = np.array(positions, float)
        self.xi = np.zeros_like(self.x0)
        self.k, self.d = float(stiffness), float(damping)
        self.cells, self.W = kernel.weights_arrays(len(self.x0))
        kernel.node_weights(self.x0, *shape, np.asarray(periodic, np.bool_), self.cells, self.W)
        self.force = np.zeros_like(self.x0)
        self._u = np.empty_like(self.x0)
        self._F = np.zeros((3,) + tuple(shape))

    def apply(self, sim):
        u = kernel.interpolate_weighted(sim.u, self.cells, self.W, self._u)
        self.xi += u
        self.force = -self.k * self.xi - self.d * u
        self._F.fill(0.0)
        kernel.spread_weighted(self.force, self.cells, self.W, self._F)
        sim.body_force += self._F


def net_positions(box, spacing, height, shift=0.0):
    """Nodes of a square net spanning the periodic box (box / spacing nodes per side) at mid-height,
    moved by `shift` dx along x and y (its registration on the lattice)."""
    m = box / spacing
    if abs(m - round(m)) > 1e-9 or round(m) < 2:
        raise ValueError(f"spacing = {spacing} dx: the box of {box} cells needs a whole number >= 2 of "
                         f"nodes per side (box / spacing); allowed spacings divide {box}")
    m = int(round(m))
    s = (np.arange(m) + 0.5) * spacing + shift
    X, Y = np.meshgrid(s, s, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), np.full(m * m, 0.5 * height)])


def measure(spacing, tau, box=12, height=24, shift=0.0, drive=DRIVE, damping=DAMPING, tol=1e-6, max_steps=60000,
            check=250):
    """Steady leak through a held net: a dict with kappa (dx), <u_z>, the force balance and the steps."""
    if not tau > 0.5:
        refuse("permeability", "tau", tau, "> 0.5")
    if height < 8:
        refuse("permeability", "height", height, ">= 8 cells (the kernel's reach on both sides of the net)")
    pos = net_positions(box, spacing, height, shift)
    shape = (box, box, height)
    periodic = (True, True, True)
    sim = Simulation(shape, Units(dx=1.0, dt=1.0), tau, collision="trt", precision="double", periodic=periodic,
                     external_force=(0.0, 0.0, drive))
    sim.set_equilibrium()
    # the fluid column on the tethers: mass N_cells, damping D N_nodes, stiffness K N_nodes; K at half
    # of critical damping makes its slow rate K / D = D N_nodes / (8 N_cells) per step as fast as it can be
    d = damping * spacing ** 2
    k = d * d * len(pos) / (8.0 * np.prod(shape))
    net = HeldNet(pos, shape, k, d, periodic)
    sim.couplers.append(net)
    eta = (tau - 0.5) / 3.0
    dp = drive * height
    t0 = time.perf_counter()
    prev = None
    steps = 0
    steady = False
    history = []
    while steps < max_steps:
        sim.step(check)
        steps += check
        uz = float(sim.u[2].mean())
        history.append(uz)
        if prev is not None and abs(uz - prev) <= tol * max(abs(uz), 1e-30) + 1e-16:
            steady = True
            break
        prev = uz
    balance = float(net.force[:, 2].sum() + drive * np.prod(shape)) / (drive * np.prod(shape))
    return {"spacing_dx": spacing, "tau": tau, "shift_dx": shift, "box": box, "height": height, "nodes": len(pos),
            "uz_mean": uz, "kappa_dx": eta * uz / dp, "force_balance": balance, "steady": steady,
            "steps": steps, "max_displacement_dx": float(np.abs(net.xi).max()),
            "wall_s": time.perf_counter() - t0, "check_steps": check, "uz_history": history}


@functools.lru_cache(maxsize=1)
def fig2b_sheet():
    """(excess density kg/m^3, thickness m, dx m, nu m^2/s, rho0 kg/m^3) of the fig2b scene's sheet and fluid."""
    from fullsim.scene import load_scene
    from fullsim.sheet.spec import SheetSpec

    cfg = load_scene("fig2b")
    sh, f = cfg["sheet"], cfg["fluid"]
    return (float(sh["excess_density"]), float(sh.get("thickness", SheetSpec.thickness)),
            float(cfg["domain"]["dx"]), float(f["nu"]), float(f["rho0"]))


def own_weight_leak(kappa_dx, excess_density=None, thickness=None, dx=None, nu=None, rho0=None):
    """dx per 30 min that fluid passes through the net under a pressure jump of the sheet's own weight;
    a value not given is the fig2b scene's (fig2b_sheet)."""
    given = (excess_density, thickness, dx, nu, rho0)
    excess_density, thickness, dx, nu, rho0 = (g if g is not None else d for g, d in zip(given, fig2b_sheet()))
    w = excess_density * thickness * G_SI          # Pa
    v = kappa_dx * dx * w / (rho0 * nu)            # m/s
    return v / dx * 1800.0


def _floats(text, name):
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise SystemExit(f"--{name} = {text!r}: need numbers separated by commas") from None


def falling(row, last=20):
    """A run that ended unsteady with its flow still falling at every one of its last checks: its
    kappa is an upper bound (a near-null mode of the net decays slowly, geometrically, towards no flow)."""
    h = np.asarray(row["uz_history"][-last - 1:])
    return (not row["steady"]) and len(h) > last and bool(np.all(np.diff(h) < 0) and h[-1] > 0)


def summary(rows):
    """Markdown: kappa and the own-weight leak per tau and spacing, the range over the net's shifts."""
    out = ["| tau | spacing (dx) | kappa (dx), over the shifts | own-weight leak (dx / 30 min) | steady |",
           "|---|---|---|---|---|"]
    keys = sorted({(r["tau"], r["spacing_dx"]) for r in rows}, key=lambda k: (-k[0], k[1]))
    for t, sp in keys:
        g = [r for r in rows if r["tau"] == t and r["spacing_dx"] == sp]
        k = [r["kappa_dx"] for r in g]
        v = [r["own_weight_dx_per_30min"] for r in g]
        bound = [falling(r) for r in g]
        note = f", {sum(bound)} still falling (upper bounds)" if any(bound) else ""
        out.append(f"| {t:g} | {sp:g} | {min(k):.3g} - {max(k):.3g} | {min(v):.3g} - {max(v):.3g} | "
                   f"{sum(r['steady'] for r in g)} of {len(g)}{note} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m fullsim.tools.permeability", description=__doc__.split("\n\n")[0])
    p.add_argument("--spacing", default="0.75,1.0,1.5,2.0,3.0", help="node spacings, dx")
    p.add_argument("--tau", default="10.5,1.0", help="relaxation times (> 0.5)")
    p.add_argument("--shifts", default="0,0.25,0.5", help="the net's offsets along x and y, dx")
    p.add_argument("--box", type=int, default=12, help="cells per side of the periodic box")
    p.add_argument("--height", type=int, default=24, help="cells along z (the period of the flow)")
    p.add_argument("--out", type=Path, default=None, help="folder for permeability.json and summary.md")
    p.add_argument("--summary", type=Path, default=None, metavar="DIR", help="only rewrite DIR/summary.md")
    a = p.parse_args(argv)
    if a.summary is not None:
        print(summary(write_summary(a.summary)))
        return None
    spacings, taus = _floats(a.spacing, "spacing"), _floats(a.tau, "tau")
    shifts = _floats(a.shifts, "shifts")
    for s in spacings:
        net_positions(a.box, s, a.height)          # refuse a bad spacing before any run
    for t in taus:
        if not t > 0.5:
            raise SystemExit(f"--tau = {t}: allowed > 0.5")
    rows = []
    for t in taus:
        for s in spacings:
            for sh in shifts:
                r = measure(s, t, a.box, a.height, shift=sh)
                r["own_weight_dx_per_30min"] = own_weight_leak(r["kappa_dx"])
                rows.append(r)
                print(f"tau {t:5.2f}  spacing {s:5.2f} dx  shift {sh:4.2f}  kappa {r['kappa_dx']:.4g} dx  "
                      f"own-weight leak {r['own_weight_dx_per_30min']:.3g} dx/30 min  "
                      f"balance {r['force_balance']:.1e}  steps {r['steps']}{'' if r['steady'] else ' (not steady)'}",
                      flush=True)
                if a.out is not None:
                    a.out.mkdir(parents=True, exist_ok=True)
                    (a.out / "permeability.json").write_text(json.dumps(rows, indent=1))
                    (a.out / "summary.md").write_text(summary(rows))
    print(summary(rows))
    return rows


def write_summary(folder):
    """summary.md again from a folder's permeability.json."""
    rows = json.loads((Path(folder) / "permeability.json").read_text())
    (Path(folder) / "summary.md").write_text(summary(rows))
    return rows


if __name__ == "__main__":
    main()

"""Immersed-boundary coupling of the sheet to the lattice-Boltzmann engine.

Per time step n (the engine calls ``apply(sim)`` after the buoyancy, before its ADR and fluid
update; `Simulation.step` runs the same in compiled code, fullsim.stepper, with the arrays of
``jit_args``):

1. eqn (5), dr/dt = u: every node moves with the fluid velocity interpolated to it,
   X^n = X^{n-1} + u^n(X^{n-1}) dt (skipped on the very first step, X^0 is the initial
   sheet).  u^n is the engine's half-force-corrected velocity, i.e. the fluid's answer
   to the force of step n-1: the usual explicit IB-LBM order (Feng & Michaelides 2004).
2. Node forces at X^n: elastic (stretch + bend), Morse node-node and node-wall (eqn 1),
   gravity V (rho_s - rho0) g; with ``buoyancy = "displaced"`` (a solid sheet) also
   + g V rho0 sum_i beta_i (C_i(X^n) - C_i,ref), the species interpolated to the nodes with the
   same kernel, so a node weighs V (rho_s - rho_local) g.  They are spread with the same kernel into
   sim.body_force, the "sheet" part of the force density F of eqn (3) (the kernel
   weights are per cell volume dx^3 = 1, so a node force becomes a force density).
   With ``node_radius`` a > 0 (off by default) step 1 adds the slip of the node's own
   force, X^n = X^{n-1} + [u^n(X^{n-1}) + mu F^{n-1}] dt, mu = 1/(6 pi eta a): the node is
   a sphere of radius a with a finite drag (the paper's Methods), not a point carried by
   the fluid.  The force on the fluid is still F (overdamped: drag = -F).  Explicit, so
   mu dt times the stiffest spring must stay below 1 (checked at set-up).
3. Node reactions (eqns 4, 6) at X^n, added into sim.source as concentration change
   per step.  Only enzymes whose substrate is a lattice species do any work.  With
   ``reaction_offset_dx`` = d > 0 each node reacts at X^n + d n (n: the unit normal on
   the top side, network.face_points) instead of at X^n.

The coupler's state (node positions, the first-step flag) goes into the engine's
checkpoint, so a resumed run continues bit for bit.
"""
import time

import numpy as np

from . import diagnostics, kernel, network, reactions
from .relax import stiffest_spring
from .spec import enzyme_map, to_lattice


def node_mobility(lat, tau):
    """mu = 1/(6 pi eta a) in lattice units (eta = (tau - 1/2)/3, rho0 = 1); 0 when a = 0.

    Refuses a radius so small that the explicit slip step mu F dt would overshoot the
    stiffest spring of the sheet (relax.stiffest_spring).
    """
    a = lat.node_radius
    if a == 0.0:
        return 0.0
    mu = 1.0 / (6.0 * np.pi * (tau - 0.5) / 3.0 * a)
    k = stiffest_spring(lat.kappa_s, lat.kappa_b, lat.b0, lat.epsilon, lat.omega)
    if mu * k >= 1.0:
        raise ValueError(f"[sheet] node_radius = {a:.3g} dx gives mobility x stiffness = {mu * k:.3g} per step; "
                         f"the explicit slip step needs < 1: node_radius >= {a * mu * k:.3g} dx at this dt")
    return mu


def displaced_buoyancy(spec, lat, sim):
    """(beta, C_ref, g V) of the solid sheet's buoyancy (spec.buoyancy "displaced"), or None: printed,
    or nothing to displace (no species or no gravity)."""
    if spec.buoyancy != "displaced" or sim.conc is None or sim.gravity_lu == 0.0:
        return None
    return (np.array([s.beta for s in sim.species_specs]), np.array([s.C_ref for s in sim.species_specs]),
            float(sim.gravity_lu * lat.volume))


class SheetCoupler:
    """Sheet nodes coupled to a Simulation through the IB kernel."""

    def __init__(self, spec, sim):
        self.spec = spec
        self.lat = to_lattice(spec, sim.units, sim.shape, tuple(sim.periodic))
        self.network = network.square_network(*spec.nodes, self.lat.b0, spec.shear_bonds)
        self.positions = network.flat_positions(self.network, self.lat.origin)
        # the kernel wraps on the domain's periodic axes, which have no walls
        self.periodic = np.asarray(sim.periodic, np.bool_)
        kernel.check_inside(self.positions, sim.shape, self.periodic)
        lat = self.lat
        self._forces = network.make_sheet_forces(self.network, lat.kappa_s, lat.kappa_b, lat.epsilon,
                                                 lat.omega, lat.r0, sim.shape, lat.weight, r0_wall=lat.r0_wall,
                                                 periodic=self.periodic)
        self._displaced = displaced_buoyancy(spec, lat, sim)
        self.enzymes = enzyme_map(spec)
        species = list(sim.species) if sim.species else []
        self.reactions = reactions.build_reactions(self.enzymes, spec.rates, species)
        self._react = (reactions.make_sheet_chemistry(self.reactions, lat.area_per_node, lat.to_conc)
                       if self.reactions else None)
        self._offset = float(spec.reaction_offset_dx)
        self.mobility = node_mobility(lat, sim.tau)
        self._node_forces = np.zeros_like(self.positions)   # F^{n-1}, for the slip term
        self.started = False
        self.last_rates = {}
        self.last_energies = {}
        self.timers = {"ibm": 0.0, "chemistry": 0.0}
        self.shape = sim.shape
        self.series = []   # rows: step, centre height, 4 corner heights, stretch, bend, steric

    # ---------------------------------------------------------------- engine hook
    def apply(self, sim):
        t0 = time.perf_counter()
        pos = self.positions
        if self.started:
            pos += kernel.interpolate(sim.u, pos, self.periodic)
            if self.mobility:
                pos += self.mobility * self._node_forces
            if not np.isfinite(pos).all():
                raise FloatingPointError(f"sheet node position not finite at step {sim.time_step}")
        self.started = True
        if sim.time_step % 500 == 0:
            kernel.check_inside(pos, self.shape, self.periodic)
        f, self.last_energies, _, _ = self._forces(pos)
        if self._displaced is not None:
            beta, C_ref, gV = self._displaced
            network.add_displaced_buoyancy(f, kernel.interpolate(sim.conc, pos, self.periodic), beta, C_ref, gV)
        if self.mobility:
            self._node_forces[:] = f
        kernel.spread(f, pos, sim.body_force, self.periodic)
        t1 = time.perf_counter()
        if self._react is not None and sim.species_due():   # by species_every x dt
            where = pos if self._offset == 0.0 else network.face_points(pos, *self.spec.nodes, self._offset,
                                                                         self.shape)
            self.last_rates = self._react(sim.conc, where, sim.source, sim.species_every, self.periodic)
        self.timers["ibm"] += t1 - t0
        self.timers["chemistry"] += time.perf_counter() - t1

    # ---------------------------------------------------------------- jitted driver (fullsim.stepper)
    def jit_args(self):
        """The sheet's arguments of stepper.advance: the same state and parameters apply() uses."""
        if not hasattr(self, "_jit"):
            n = self.positions.shape[0]
            rs = self.reactions
            ms = max([len(r.species) for r in rs] + [1])
            r_species, r_coeffs = np.zeros((len(rs), ms), np.int64), np.zeros((len(rs), ms))
            for k, r in enumerate(rs):
                r_species[k, :len(r.species)] = r.species
                r_coeffs[k, :len(r.species)] = r.coeffs
            self._jit = dict(
                started=np.zeros(1, np.bool_), I0=np.zeros((n, 3, kernel.SUPPORT), np.int64),
                W=np.zeros((n, 3, kernel.SUPPORT)),
                fnode=np.zeros((n, 3)), es=np.zeros(n), eb=np.zeros(n), energies=np.zeros(3),
                r_nodes=np.concatenate([r.nodes for r in rs] + [np.zeros(0, np.int64)]).astype(np.int64),
                r_ptr=np.cumsum([0] + [len(r.nodes) for r in rs]).astype(np.int64), r_species=r_species,
                r_nspec=np.array([len(r.species) for r in rs], np.int64), r_coeffs=r_coeffs,
                r_rmax=np.array([r.r_max for r in rs], float), r_KM=np.array([r.K_M for r in rs], float),
                rates=np.zeros(len(rs)), where=np.zeros((n, 3)), I0r=np.zeros((n, 3, kernel.SUPPORT), np.int64),
                Wr=np.zeros((n, 3, kernel.SUPPORT)), box=np.asarray(self.shape, float))
            beta, C_ref, gV = self._displaced if self._displaced is not None else (np.zeros(0), np.zeros(0), 0.0)
            self._jit.update(d_beta=beta, d_Cref=C_ref, d_gV=gV, cnode=np.zeros((n, len(beta))))
        j = self._jit
        j["started"][0] = self.started
        kernel.node_weights(self.positions, *self.shape, self.periodic, j["I0"], j["W"])
        bonds, rest, kappa_s, triplets, cbend, _, periodic, eps, omega, r0, r0w, weight, nbr_ref, nbr_keys = \
            self._forces.args
        area, to_conc = (self._react.area, self._react.to_conc) if self._react is not None else (1.0, 1.0)
        return (self.positions, j["started"], float(self.mobility), self._node_forces, bonds, rest, kappa_s, triplets,
                cbend, j["box"], periodic, eps, omega, r0, r0w, weight, nbr_ref, nbr_keys, j["I0"], j["W"], j["fnode"],
                j["es"], j["eb"], j["energies"], j["r_nodes"], j["r_ptr"], j["r_species"], j["r_nspec"], j["r_coeffs"],
                j["r_rmax"], j["r_KM"], float(area), float(to_conc), j["rates"], float(self._offset),
                int(self.spec.nodes[0]), int(self.spec.nodes[1]), j["where"], j["I0r"], j["Wr"], j["d_gV"], j["d_beta"],
                j["d_Cref"], j["cnode"])

    def jit_done(self, steps, wall_s=0.0):
        """After stepper.advance ran `steps` steps (in wall_s seconds): the energies and rates of the
        last one.  The driver does not split its time: timers["jitted_steps"] is the whole coupled
        step's, "ibm" and "chemistry" count the steps run from Python only."""
        self.timers["jitted_steps"] = self.timers.get("jitted_steps", 0.0) + wall_s
        if steps == 0:
            return
        j = self._jit
        self.started = bool(j["started"][0])
        e = j["energies"]
        self.last_energies = {"stretch": float(e[0]), "bend": float(e[1]), "steric": float(e[2])}
        if self._react is not None:
            self.last_rates = {r.enzyme: float(j["rates"][k]) for k, r in enumerate(self.reactions)}

    def jit_failed(self, status, step):
        from ..stepper import NODE_NOT_FINITE
        if status == NODE_NOT_FINITE:
            raise FloatingPointError(f"sheet node position not finite at step {step}")
        kernel.check_inside(self.positions, self.shape, self.periodic)   # raises with the node and the coordinate
        raise RuntimeError(f"stepper status {status} at step {step}")

    def record(self, step):
        c, corners = self.heights()
        e = self.last_energies or self._forces(self.positions)[1]
        self.series.append([step, c, *corners, e["stretch"], e["bend"], e["steric"]])

    def series_arrays(self, dt):
        s = np.array(self.series, float).reshape(-1, 9)
        return {"time_s": s[:, 0] * dt, "time_step": s[:, 0], "centre_height": s[:, 1],
                "corner_heights": s[:, 2:6], "stretch_energy": s[:, 6], "bend_energy": s[:, 7],
                "steric_energy": s[:, 8]}

    def state(self):
        return {"positions": self.positions.copy(), "started": np.array(self.started),
                "node_forces": self._node_forces.copy(),
                "series": np.array(self.series, float).reshape(-1, 9)}

    def load_state(self, d):
        if d["positions"].shape != self.positions.shape:
            raise ValueError(f"checkpoint sheet has {d['positions'].shape[0]} nodes, scene has "
                             f"{self.positions.shape[0]}")
        self.positions[:] = d["positions"]
        self.started = bool(d["started"])
        if "node_forces" in d:
            self._node_forces[:] = d["node_forces"]
        self.series = [list(r) for r in d.get("series", np.zeros((0, 9)))]

    # ---------------------------------------------------------------- diagnostics
    def snapshot(self):
        """Node positions and per-node diagnostics (lattice units; energies in lattice units)."""
        n_i, n_j = self.spec.nodes
        pos = self.positions.copy()
        _, e, es, eb = self._forces(pos)
        centre, corners = diagnostics.heights(pos, n_i, n_j)
        return {
            "positions": pos,
            "gaussian_curvature": diagnostics.gaussian_curvature(pos, n_i, n_j),
            "mean_curvature": diagnostics.mean_curvature(pos, n_i, n_j),
            "stretching_energy": es,
            "bending_energy": eb,
            "centre_height": np.array(centre),
            "corner_heights": corners,
            "energies": np.array([e["stretch"], e["bend"], e["steric"]]),
        }

    def heights(self):
        return diagnostics.heights(self.positions, *self.spec.nodes)

    def metadata(self):
        return {"sheet": self.spec.as_dict(), "sheet_lattice": self.lat.as_dict(),
                "sheet_node_mobility_lu": self.mobility,
                "sheet_buoyancy_displaced_gV_lu": self._displaced[2] if self._displaced is not None else None,
                "sheet_active_enzymes": [r.enzyme for r in self.reactions],
                "sheet_node_enzymes": {e: int((self.enzymes == e).sum()) for e in set(self.enzymes) if e}}

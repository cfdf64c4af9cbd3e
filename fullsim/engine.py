"""The 3D fluid + chemistry engine: a Simulation advanced by `step(n)`.

Order of one step (time n -> n+1), all in lattice units:
  1. body_force and source are zeroed;
  2. enzyme-coated walls add their eqn (7) flux into source (only if a wall is coated);
  3. Boussinesq buoyancy  F_z += -g rho0 sum_i beta_i (C_i - C_i0), the constant
     external force and the fixed force field `force_field` (if set: the [lift] table) are
     added into body_force (buoyancy_reference = "plane_mean": the horizontal mean of each
     z-plane is the reference instead of C_i0, see add_buoyancy_plane_mean);
  4. every coupler's apply(sim) runs: it reads rho, u (the half-force-corrected
     velocity of time n), conc (time n) and adds into body_force / source;
  5. ADR (FTCS) update conc(n) -> conc(n+1) with u(n) and source;
  6. LBM: stream, collide with body_force (Guo), giving f(n+1), rho(n+1), u(n+1);
  7. time_step += 1.
The force of a step is thus computed from the fields of the previous time level
(explicit coupling, as in immersed-boundary LBM practice).

With species_every = k > 1 the chemistry (2., the buoyancy of 3., the sheet's reactions in 4., and 5.)
runs at the steps n with n % k == 0 only, by k dt: the reactions' amounts times k, the ADR with
k D_lu and k u(n); the sheet and the fluid run every step.  Between the
updates body_force starts every step from that update's buoyancy (+ the external force and field),
and the couplers' force is taken out of it again after the fluid step.  The ADR's FTCS limits are
checked with k D_lu and k u (build time and run time).

`step(n)` runs these n steps in one compiled call (fullsim.stepper.advance, bit-identical to
`_one_step`) when every coupler is one the driver knows (the sheet and its incompressible
correction); otherwise, or with `sim.jitted = False`, it runs `_one_step` n times from Python.
"""
import time
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit, prange

from . import adr, lbm, stepper
from .units import CS, PECLET_CENTRAL_MAX, SetupError


@njit(parallel=True, cache=True)
def add_buoyancy(F, conc, beta, C_ref, g):
    """Boussinesq solutal buoyancy F_z += -g rho0 sum_i beta_i (C_i - C_i0), rho0 = 1 (no BLAS:
    its threads fight numba's on a small machine)."""
    ns, nx, ny, nz = conc.shape
    for x in prange(nx):
        for y in range(ny):
            for z in range(nz):
                d = 0.0
                for k in range(ns):
                    d += beta[k] * (conc[k, x, y, z] - C_ref[k])
                F[2, x, y, z] -= g * d


@njit(cache=True)
def add_buoyancy_plane_mean(F, conc, beta, g):
    """Buoyancy relative to the horizontal mean of each z-plane:
    F_z += -g rho0 [d(x, y, z) - <d>_xy(z)],  d = sum_i beta_i C_i.

    A force that depends on z only is a gradient, so in incompressible flow it changes the pressure
    and nothing else: this term drives exactly the velocity of the C_i0-referenced one.  But the
    weakly compressible LBM must carry that hydrostatic pressure as a density stratification
    3 g beta (C - C_i0) H (in lattice units, growing as dt^2), and in a closed box the stratification
    drives a spurious current: measured for a uniform C_init - C_ref = -4.4 mol/m^3 of H2O2 in the
    42 x 42 x 17 box, 2.3e-8 / 2.3e-7 / 4.8e-7 m/s at 1 / 10 / 20 x the paper's dt, the size of the
    real flow late in a run, when the reactant has been depleted well below C_i0.  The plane sums are
    taken row by row (adr.plane_row_sums, then adr.plane_means), the order the jitted step
    (adr.species_pass) keeps."""
    ns, nx, ny, nz = conc.shape
    P = np.empty((nx, nz))
    mean = np.empty(nz)
    adr.plane_row_sums(conc, beta, P)
    adr.plane_means(P, ny, mean)
    for x in range(nx):
        for y in range(ny):
            for z in range(nz):
                d = 0.0
                for k in range(ns):
                    d += beta[k] * conc[k, x, y, z]
                F[2, x, y, z] -= g * (d - mean[z])


def buoyancy_plane_mean_numpy(conc, beta, g):
    """Reference implementation of add_buoyancy_plane_mean: the z-force it adds."""
    d = np.tensordot(beta, conc, axes=(0, 0))
    return -g * (d - d.mean(axis=(0, 1), keepdims=True))


BUOYANCY_REFERENCES = ("fixed", "plane_mean")


@dataclass
class SpeciesSpec:
    name: str
    D_lu: float
    beta: float  # m^3/mol (rho = rho0 (1 + sum beta C))
    C_init: float  # mol/m^3, uniform initial value
    C_ref: float  # mol/m^3, reference of the buoyancy term
    advection: str = "central"
    walls: dict = field(default_factory=dict)  # face name -> fixed value (mol/m^3)


@dataclass
class WallReaction:
    face: str
    enzyme: str
    substrate: str
    products: dict  # product name -> moles per mole substrate
    r_max_lu: float  # concentration per step in the adjacent cell
    K_M: float  # mol/m^3
    first_order: bool = False


class Simulation:
    """Arrays in lattice units; see the module docstring for the order of a step."""

    def __init__(self, shape, units, tau, collision="trt", precision="double", periodic=(False, False, False),
                 gravity_lu=0.0, external_force=(0.0, 0.0, 0.0), species=(), wall_reactions=(),
                 magic=lbm.MAGIC_TRT, check_every=500, buoyancy_reference="fixed", species_every=1):
        self.shape = tuple(int(n) for n in shape)
        if len(self.shape) != 3 or min(self.shape) < 1:
            raise SetupError(f"domain shape = {shape}; need three positive integers")
        self.units = units
        self.tau = float(tau)
        self.collision = collision
        self.precision = precision
        self.periodic = tuple(bool(p) for p in periodic)
        self.omega_plus, self.omega_minus = lbm.relaxation_rates(self.tau, collision, magic)
        self._step_fluid = lbm.make_fused_step(self.shape, precision, self.periodic)
        dt = self._step_fluid.dtype
        self.dtype = dt
        self._f = np.zeros(lbm.padded_shape(self.shape), dt)
        self._f_new = np.zeros_like(self._f)
        self.rho = np.ones(self.shape, dt)
        self.u = np.zeros((3,) + self.shape, dt)
        self.body_force = np.zeros((3,) + self.shape, dt)
        self.gravity_lu = float(gravity_lu)
        if buoyancy_reference not in BUOYANCY_REFERENCES:
            raise SetupError(f"buoyancy_reference = {buoyancy_reference!r}; allowed {BUOYANCY_REFERENCES}")
        if buoyancy_reference == "plane_mean" and self.periodic[2]:
            raise SetupError("buoyancy_reference = 'plane_mean' needs walls in z (periodic z given): a force "
                             "f(z) is then not the gradient of a periodic pressure")
        self.buoyancy_reference = buoyancy_reference
        self.external_force = np.asarray(external_force, dtype=float)
        self.force_field = None   # (3, nx, ny, nz) force density added every step, or None
        self.time_step = 0
        self.couplers = []
        self.check_every = int(check_every)
        if int(species_every) != species_every or species_every < 1:
            raise SetupError(f"species_every = {species_every!r}; need an integer >= 1 (steps)")
        self.species_every = int(species_every)
        # species: only those listed get arrays
        self.species_specs = list(species)
        self.species = {s.name: k for k, s in enumerate(self.species_specs)}
        self.wall_reactions = list(wall_reactions)
        ns = len(self.species_specs)
        if ns:
            self.conc = np.empty((ns,) + self.shape)
            for k, s in enumerate(self.species_specs):
                self.conc[k] = s.C_init
            self._conc_new = np.empty_like(self.conc)
            self.source = np.zeros_like(self.conc)
            self._beta = np.array([s.beta for s in self.species_specs])
            self._C_ref = np.array([s.C_ref for s in self.species_specs])
            self._face_kinds, self._face_values = self._species_walls()
        else:
            self.conc = None
            self.source = None
        for wr in self.wall_reactions:
            for nm in [wr.substrate, *wr.products]:
                if nm not in self.species:
                    raise SetupError(f"wall reaction on {wr.face}: species {nm!r} has no field")
        self._buoyant = ns > 0 and self.gravity_lu != 0.0 and bool(np.any(self._beta != 0.0))
        self.jitted = True   # False: every step from Python (_one_step), for comparison and debugging
        self._jit = None

    # ------------------------------------------------------------ setup helpers
    def _species_walls(self):
        ns = len(self.species_specs)
        kinds = np.zeros((ns, 6), np.int64)
        vals = np.zeros((ns, 6))
        for k, s in enumerate(self.species_specs):
            for a in range(3):
                if self.periodic[a]:
                    kinds[k, 2 * a: 2 * a + 2] = adr.PERIODIC
            for face, value in s.walls.items():
                j = adr.FACES.index(face)
                if self.periodic[j // 2]:
                    raise SetupError(f"species {s.name!r}: fixed value on {face}, but that axis is periodic")
                kinds[k, j] = adr.FIXED
                vals[k, j] = value
        return kinds, vals

    def set_equilibrium(self, rho=None, u=None):
        """Initialise populations to equilibrium (post-collision state) at rho, u (lattice units)."""
        rho = np.ones(self.shape) if rho is None else np.broadcast_to(rho, self.shape)
        u = np.zeros((3,) + self.shape) if u is None else np.broadcast_to(u, (3,) + self.shape)
        lbm.interior(self._f)[:] = lbm.equilibrium(np.asarray(rho, float), np.asarray(u, float))
        self.rho[:] = rho
        self.u[:] = u

    @property
    def f(self):
        """Post-collision populations minus weights, fluid cells only (view)."""
        return lbm.interior(self._f)

    # ------------------------------------------------------------ time stepping
    def step(self, n=1):
        n = int(n)
        if n > 0 and self.jitted and self._jit_couplers() is not None:
            self._step_jitted(n)
            return
        for _ in range(n):
            self._one_step()
            if self.check_every and self.time_step % self.check_every == 0:
                self.check()

    def species_due(self):
        """Whether this step (time_step) updates the species (always at species_every = 1)."""
        return self.conc is not None and self.time_step % self.species_every == 0

    def species_velocity(self):
        """The velocity the species update of this step uses: u, times species_every (by k dt)."""
        if self.species_every == 1:
            return self.u
        return self.u * self.dtype(self.species_every)

    def _one_step(self):
        F = self.body_force
        k = self.species_every
        hold = k > 1 and self.conc is not None
        due = self.species_due()
        rate_factor = k if hold else 1
        if not hold:
            F.fill(0.0)
            if self.conc is not None:
                self.source.fill(0.0)
        if hold and not due:
            self._one_step_between()
            return
        if hold:
            F.fill(0.0)
        for wr in self.wall_reactions:
            sp = self.species
            adr.wall_reaction(self.conc, self.source, adr.FACES.index(wr.face), sp[wr.substrate],
                              np.array([sp[p] for p in wr.products], np.int64),
                              np.array(list(wr.products.values()), float), wr.r_max_lu * rate_factor, wr.K_M,
                              wr.first_order)
        if self._buoyant:
            # F = rho0 g sum beta_i (C_i - C_i0), g = (0, 0, -g)
            if self.buoyancy_reference == "plane_mean":
                add_buoyancy_plane_mean(F, self.conc, self._beta, self.gravity_lu)
            else:
                add_buoyancy(F, self.conc, self._beta, self._C_ref, self.gravity_lu)
        if self.external_force.any():
            F += self.external_force.reshape(3, 1, 1, 1)
        if self.force_field is not None:
            F += self.force_field
        base = F.copy() if hold else None
        for cp in self.couplers:
            cp.apply(self)
        if self.conc is not None:
            u = self.species_velocity()
            for i, s in enumerate(self.species_specs):
                D = s.D_lu * k if k > 1 else s.D_lu
                if s.advection == "minmod":
                    adr.adr_update_minmod(self.conc[i], self._conc_new[i], u, self.source[i], D,
                                          self._face_kinds[i], self._face_values[i])
                else:
                    adr.adr_update(self.conc[i], self._conc_new[i], u, self.source[i], D,
                                   s.advection == "upwind", self._face_kinds[i], self._face_values[i])
            self.conc, self._conc_new = self._conc_new, self.conc
            if hold:
                self.source.fill(0.0)   # consumed (the steps between the updates add none)
        self._fluid_step(F, base)

    def _one_step_between(self):
        """A step between two species updates (species_every > 1): the couplers add to the held force,
        which is put back after the fluid step."""
        base = self.body_force.copy()
        for cp in self.couplers:
            cp.apply(self)
        self._fluid_step(self.body_force, base)

    def _fluid_step(self, F, base):
        self._step_fluid(self._f, self._f_new, self.rho, self.u, F, self.omega_plus, self.omega_minus)
        self._f, self._f_new = self._f_new, self._f
        if base is not None:
            F[:] = base
        self.time_step += 1

    # ------------------------------------------------------------ jitted steps (fullsim.stepper)
    def _jit_couplers(self):
        """(sheet coupler or None, incompressible?) when the driver can run every coupler, else None."""
        from .sheet.coupler import SheetCoupler
        from .sheet.incompressible import IncompressibleAdvection

        kinds = [type(cp) for cp in self.couplers]
        sheet, incompressible = None, False
        if kinds and kinds[-1] is IncompressibleAdvection:
            incompressible = self.conc is not None
            kinds = kinds[:-1]
        if kinds == [SheetCoupler]:
            sheet = self.couplers[0]
        elif kinds:
            return None
        return sheet, incompressible

    def _jit_static(self):
        """The driver's arrays that do not change between calls (built once)."""
        if self._jit is not None:
            return self._jit
        ns = len(self.species_specs)
        nx, ny, nz = self.shape
        j = {"P": np.zeros((nx, nz)), "mean": np.zeros(nz)}
        if ns:
            j["D"] = np.array([s.D_lu * self.species_every if self.species_every > 1 else s.D_lu
                               for s in self.species_specs])
            j["scheme"] = np.array([adr.SCHEMES.index(s.advection) for s in self.species_specs], np.int64)
            j["kinds"], j["cw"] = self._face_kinds, self._face_values
            j["beta"], j["C_ref"] = self._beta, self._C_ref
        else:
            z = np.zeros(0)
            j.update(D=z, scheme=np.zeros(0, np.int64), kinds=np.zeros((0, 6), np.int64), cw=np.zeros((0, 6)),
                     beta=z, C_ref=z)
            j["conc_dummy"] = np.zeros((0,) + self.shape)
        if not self._buoyant:
            j["buoyancy"] = adr.BUOYANCY_NONE
        else:
            j["buoyancy"] = adr.BUOYANCY_PLANE_MEAN if self.buoyancy_reference == "plane_mean" else adr.BUOYANCY_FIXED
        m = len(self.wall_reactions)
        mp = max([len(wr.products) for wr in self.wall_reactions] + [1])
        sp = self.species
        wr_prod, wr_yield = np.zeros((m, mp), np.int64), np.zeros((m, mp))
        for r, wr in enumerate(self.wall_reactions):
            wr_prod[r, :len(wr.products)] = [sp[p] for p in wr.products]
            wr_yield[r, :len(wr.products)] = list(wr.products.values())
        j["walls"] = (np.array([adr.FACES.index(wr.face) for wr in self.wall_reactions], np.int64),
                      np.array([sp[wr.substrate] for wr in self.wall_reactions], np.int64), wr_prod, wr_yield,
                      np.array([len(wr.products) for wr in self.wall_reactions], np.int64),
                      np.array([wr.r_max_lu for wr in self.wall_reactions], float),
                      np.array([wr.K_M for wr in self.wall_reactions], float),
                      np.array([wr.first_order for wr in self.wall_reactions], np.bool_))
        self._jit = j
        return j

    def _step_jitted(self, n):
        sheet, incompressible = self._jit_couplers()
        j = self._jit_static()
        ns = len(self.species_specs)
        ext = self.external_force.astype(float)
        sheet_args = sheet.jit_args() if sheet is not None else stepper.no_sheet()
        has_field = self.force_field is not None
        if has_field and self.force_field.shape != (3,) + self.shape:
            raise SetupError(f"force_field has shape {self.force_field.shape}; need {(3,) + self.shape}")
        field = np.asarray(self.force_field, self.dtype) if has_field else np.zeros((3, 1, 1, 1), self.dtype)
        every = self.species_every
        if ns:
            self.source.fill(0.0)   # the Python step leaves its last source there
            if j["buoyancy"] == adr.BUOYANCY_PLANE_MEAN:
                adr.plane_row_sums(self.conc, self._beta, j["P"])
        done = 0
        while done < n:
            k = n - done
            if self.check_every:
                k = min(k, self.check_every - self.time_step % self.check_every)
            t0 = time.perf_counter()
            C = self.conc if ns else j["conc_dummy"]
            Cn = self._conc_new if ns else j["conc_dummy"]
            src = self.source if ns else j["conc_dummy"]
            steps, status, parity, cparity = stepper.advance(
                k, self.time_step,
                self._f.reshape(19, -1), self._f_new.reshape(19, -1), self.rho, self.u,
                self.body_force, self.dtype(self.omega_plus), self.dtype(self.omega_minus), numba.get_num_threads(),
                ext, bool(ext.any()),
                C, Cn, src, j["D"], j["scheme"], j["kinds"], j["cw"], incompressible, *self.periodic,
                j["buoyancy"], j["beta"], j["C_ref"], float(self.gravity_lu), j["P"], j["mean"],
                *j["walls"], *sheet_args, field, has_field, every, *self._every_buffers())
            if parity:
                self._f, self._f_new = self._f_new, self._f
            if cparity and ns:
                self.conc, self._conc_new = self._conc_new, self.conc
            self.time_step += steps
            done += steps
            if sheet is not None:
                sheet.jit_done(steps, time.perf_counter() - t0)
            if status != stepper.OK:
                sheet.jit_failed(status, self.time_step)
            if self.check_every and self.time_step % self.check_every == 0:
                self.check()

    def _every_buffers(self):
        """The driver's work arrays for species_every > 1 (tiny placeholders at 1)."""
        if self.species_every == 1 or self.conc is None:
            return np.zeros((3, 1, 1, 1), self.dtype), np.zeros((3, 1, 1, 1), self.dtype)
        b = getattr(self, "_every_buf", None)
        if b is None:
            b = self._every_buf = (np.zeros_like(self.u), np.zeros_like(self.body_force))
        return b

    def check(self):
        """Stop with a clear message when the run has become unstable or left the scheme's range."""
        umax = float(np.sqrt((self.u.astype(float) ** 2).sum(axis=0)).max())
        if not np.isfinite(umax):
            raise FloatingPointError(f"non-finite velocity at time step {self.time_step}")
        if umax / CS > 0.3:
            raise FloatingPointError(f"lattice Mach number {umax / CS:.3g} > 0.3 at time step {self.time_step}")
        if self.conc is not None:
            if not np.isfinite(self.conc).all():
                raise FloatingPointError(f"non-finite concentration at time step {self.time_step}")
            k = self.species_every
            for s in self.species_specs:
                if s.advection in ("upwind", "minmod"):
                    lim = 6.0 * s.D_lu * k + (3.0 if s.advection == "upwind" else 6.0) * umax * k
                    if lim > 1.0:
                        raise FloatingPointError(
                            f"species {s.name!r}: the {s.advection} FTCS sum {lim:.3g} > 1 at time step "
                            f"{self.time_step} (max |u| {umax:.3g} lattice units, species_every = {k}); "
                            f"lower domain.species_every or dt")
                if s.advection == "central" and umax > 0 and (s.D_lu == 0 or umax / s.D_lu > PECLET_CENTRAL_MAX):
                    pe = np.inf if s.D_lu == 0 else umax / s.D_lu
                    raise FloatingPointError(
                        f"species {s.name!r}: cell Peclet number {pe:.3g} at time step {self.time_step} exceeds "
                        f'{PECLET_CENTRAL_MAX} (central advection); use advection = "upwind" or a finer lattice')

    # ------------------------------------------------------------ checkpoint
    def state(self):
        d = {"f": self._f.copy(), "rho": self.rho.copy(), "u": self.u.copy(), "time_step": self.time_step}
        if self.conc is not None:
            d["conc"] = self.conc.copy()
            if self.species_every > 1:   # mid-cycle: the held force
                d["body_force"] = self.body_force.copy()
        for k, cp in enumerate(self.couplers):
            if hasattr(cp, "state"):
                for key, v in cp.state().items():
                    d[f"coupler{k}.{key}"] = v
        return d

    def load_state(self, d):
        if d["f"].shape != self._f.shape:
            raise ValueError(f"state f has shape {d['f'].shape}, simulation needs {self._f.shape}")
        self._f[:] = d["f"]
        self.rho[:] = d["rho"]
        self.u[:] = d["u"]
        self.time_step = int(d["time_step"])
        if self.conc is not None:
            self.conc[:] = d["conc"]
            if self.species_every > 1:
                if "body_force" in d:
                    self.body_force[:] = d["body_force"]
                elif self.time_step % self.species_every:
                    raise ValueError(f"the state at time step {self.time_step} has no held force of "
                                     f"species_every = {self.species_every}, and the step is not a species "
                                     f"update; resume it with the species_every it was written with")
        for k, cp in enumerate(self.couplers):
            if hasattr(cp, "load_state"):
                pre = f"coupler{k}."
                cp.load_state({key[len(pre):]: v for key, v in d.items() if key.startswith(pre)})

    # ------------------------------------------------------------ diagnostics
    def total_mass(self):
        return float(self.rho.astype(float).sum())

    def momentum(self):
        """Total physical momentum sum rho u (lattice units)."""
        return (self.rho.astype(float) * self.u.astype(float)).sum(axis=(1, 2, 3))


"""SI <-> lattice units, and the checks that refuse unstable or inaccurate setups.

Lattice units: length dx, time dt, density rho0 (so rho_lu = 1), concentration
in mol/m^3 unchanged (1 lattice concentration unit = 1 mol/m^3).
"""
import math
from dataclasses import dataclass

import numpy as np

CS = 1.0 / np.sqrt(3.0)
TAU_MIN, TAU_MAX = 0.5 + 1e-3, 3.0
# TRT with the magic parameter 3/16 keeps the bounce-back walls at the same place for
# every tau, so creeping (Stokes) flow stays accurate at large tau; the larger-dt study
# of fullsim/sheet/README.md measures the error.  BGK keeps TAU_MAX.
TAU_MAX_TRT = 60.0
MACH_MAX = 0.1
D_FTCS_MAX = 1.0 / 6.0  # 3D FTCS diffusion limit: 6 D dt/dx^2 <= 1
PECLET_CENTRAL_MAX = 2.0  # cell Peclet limit for central advection (no spurious oscillation)
ADVECTIONS = ("central", "upwind", "minmod")


class SetupError(ValueError):
    """A scene that would be unstable or inaccurate; the message names the number."""


# ---------------------------------------------------------------- input checks
def refuse(where, key, value, rule):
    raise SetupError(f"[{where}] {key} = {value!r} is not allowed: it must be {rule}")


def is_number(v):
    # bool is an int subclass; a TOML true is not a number
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _range_text(lo, lo_open, hi):
    if lo is not None and hi is not None:
        return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
    if lo is not None:
        return f" {'>' if lo_open else '>='} {lo:g}"
    return f" <= {hi:g}" if hi is not None else ""


def check_number(where, key, value, lo=None, lo_open=False, hi=None, unit="", integer=False, optional=False):
    """Refuse anything but a finite number (an integer if `integer`) in the range; returns the value.
    `where` is the table ('species.H2O2'); `unit` is added to the message; None passes if `optional`."""
    if value is None and optional:
        return value
    ok = is_number(value) and math.isfinite(value)
    if ok and integer:
        ok = float(value).is_integer()
    if ok:
        ok = ((lo is None or (value > lo if lo_open else value >= lo))
              and (hi is None or value <= hi))
    if not ok:
        kind = "an integer" if integer else "a finite number"
        refuse(where, key, value, kind + _range_text(lo, lo_open, hi) + (f" ({unit})" if unit else ""))
    return value


def check_choice(where, key, value, allowed):
    if not (isinstance(value, str) and value in allowed):
        refuse(where, key, value, "one of " + ", ".join(allowed))
    return value


def check_bool(where, key, value):
    if not isinstance(value, bool):
        refuse(where, key, value, "true or false")
    return value


def check_list(where, key, value, n, item_rule, item_ok):
    """A list of exactly n items, each passing item_ok; item_rule describes one item in the message."""
    if not (isinstance(value, (list, tuple)) and len(value) == n and all(item_ok(v) for v in value)):
        refuse(where, key, value, f"a list of {n} {item_rule}")
    return value


@dataclass(frozen=True)
class Units:
    dx: float  # m
    dt: float  # s
    rho0: float = 1000.0  # kg/m^3

    # --- conversions SI -> lattice
    def length(self, L):
        return L / self.dx

    def time(self, t):
        return t / self.dt

    def velocity(self, v):
        return v * self.dt / self.dx

    def viscosity(self, nu):
        return nu * self.dt / self.dx**2

    diffusivity = viscosity

    def acceleration(self, a):
        return a * self.dt**2 / self.dx

    def force_density(self, F):
        """N/m^3 -> lattice force density (rho0 = 1)."""
        return F * self.dt**2 / (self.rho0 * self.dx)

    def force(self, F):
        """N (force on a point) -> lattice force."""
        return F * self.dt**2 / (self.rho0 * self.dx**4)

    def conc_rate(self, r):
        """Volumetric rate mol/(m^3 s) -> concentration change per time step."""
        return r * self.dt

    def areal_rate(self, r):
        """Areal rate mol/(m^2 s) on one lattice face -> concentration change per step in the adjacent cell."""
        return r * self.dt / self.dx

    # --- lattice -> SI
    def velocity_si(self, v):
        return v * self.dx / self.dt

    def time_si(self, n):
        return n * self.dt

    def force_density_si(self, F):
        return F * self.rho0 * self.dx / self.dt**2

    def as_dict(self):
        return {"dx": self.dx, "dt": self.dt, "rho0": self.rho0}


def tau_from_viscosity(nu_lu):
    return 3.0 * nu_lu + 0.5


def check_tau(tau, collision="bgk"):
    tmax = TAU_MAX_TRT if collision == "trt" else TAU_MAX
    if not (TAU_MIN <= tau <= tmax):
        raise SetupError(f"relaxation time tau = {tau:.4g} out of range [{TAU_MIN}, {tmax}] for {collision} "
                         f"(tau = 3 nu dt/dx^2 + 1/2); change dt, dx or the viscosity")


def check_mach(u_lu, what="characteristic velocity"):
    ma = abs(u_lu) / CS
    if ma > MACH_MAX:
        raise SetupError(f"lattice Mach number {ma:.3g} of the {what} exceeds {MACH_MAX} "
                         f"(u dt/dx = {u_lu:.3g}); reduce dt or the velocity")


def check_species(name, D_lu, u_lu, advection, every=1):
    """The FTCS limits of the species' update; every > 1: updated every `every` steps by every x dt
    (domain.species_every), so the limits apply to every x D_lu and every x u_lu."""
    D_lu, u_lu = D_lu * every, u_lu * every
    fix = "reduce dt" if every == 1 else f"lower domain.species_every (now {every}) or dt"
    what = "D_lu = D dt/dx^2" if every == 1 else f"species_every x D dt/dx^2 = {every} D_lu"
    if not (0.0 <= D_lu <= D_FTCS_MAX):
        raise SetupError(f"species {name!r}: {what} = {D_lu:.4g} above the FTCS limit {D_FTCS_MAX:.4g} "
                         f"(or negative); {fix}")
    if advection == "central":
        if u_lu > 0 and (D_lu == 0 or u_lu / D_lu > PECLET_CENTRAL_MAX):
            pe = np.inf if D_lu == 0 else u_lu / D_lu
            raise SetupError(f"species {name!r}: cell Peclet number u dx/D = {pe:.3g} too high for central "
                             f'advection (limit {PECLET_CENTRAL_MAX}); use advection = "upwind" or "minmod", '
                             "or refine dx")
    elif advection == "upwind":
        s = 6.0 * D_lu + 3.0 * u_lu
        if s > 1.0:
            raise SetupError(f"species {name!r}: 6 D_lu + 3 |u|_lu = {s:.3g} > 1 (species_every = {every}), "
                             f"upwind FTCS not positive; {fix}")
    elif advection == "minmod":
        s = 6.0 * D_lu + 6.0 * u_lu  # TVD limit of the limited slope: CFL 1/2 summed over 3 axes
        if s > 1.0:
            raise SetupError(f"species {name!r}: 6 D_lu + 6 |u|_lu = {s:.3g} > 1 (species_every = {every}), "
                             f"minmod FTCS not TVD; {fix}")
    else:
        check_choice(f"species.{name}", "advection", advection, ADVECTIONS)

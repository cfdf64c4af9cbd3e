"""Scene table [cavity]: the differentially heated cube (de Vahl Davis problem in 3D).

The hot wall x = 0 and the cold wall x = L hold a scalar T at T_hot, T_cold; the
other four walls are zero-flux; all six are no-slip; gravity along -z. T is a
species with a (negative) beta, so buoyancy is the same Boussinesq term as for
the solutes.  Lattice numbers follow from Ra, Pr and the Mach number of the
free-fall velocity U = sqrt(g |beta| dT L):  nu = U L sqrt(Pr/Ra), D = nu/Pr;
the SI values written into the scene are those that give these numbers with the
scene's dx and dt.

Nusselt number on the hot wall, averaged over the wall:
  Nu = -(L / dT) <dT/dx>_wall,  dT/dx from the quadratic through the wall value
  and the first two cell centres, (-8 T_w + 9 T_0 - T_1) / (3 dx).
Reference values (mean Nu on the hot wall, Pr = 0.71): Fusegi et al. 1991
(Int. J. Heat Mass Transfer 34, 1543): 1.085, 2.100, 4.361 for Ra = 1e3, 1e4, 1e5;
Tric et al. 2000 (Int. J. Heat Mass Transfer 43, 4043): 1.0700, 2.0542, 4.3370.
"""
import math

from chemomorph.trackers import StopRun, Tracker

from .sections import Section
from .units import CS, SetupError

KEYS = {"n": 0, "Ra": 1e4, "Pr": 0.71, "mach": 0.1, "tol": 1e-6, "check_every": 500, "min_steps": 2000,
        "T_hot": 1.0, "T_cold": 0.0}
REFERENCE = {"fusegi1991": {1e3: 1.085, 1e4: 2.100, 1e5: 4.361},
             "tric2000": {1e3: 1.0700, 1e4: 2.0542, 1e5: 4.3370}}


def lattice_numbers(Ra, Pr, n, mach):
    U = mach * CS
    nu = U * n * math.sqrt(Pr / Ra)
    return {"U": U, "nu": nu, "D": nu / Pr, "g_beta_dT": U * U / n}


def peak_cell_peclet(Ra, Pr, n):
    """Cell Peclet number of the expected peak velocity 0.3 U: 0.3 U / D = 0.3 Pr / (n sqrt(Pr/Ra))."""
    return 0.3 * Pr / (n * math.sqrt(Pr / Ra))


def auto_size(Ra, Pr, n_min):
    """n = 0 (auto): the domain's size, or the next multiple of 16 that keeps central advection at
    cell Peclet <= 2 (Ra = 1e5 -> 48, 1e6 -> 128)."""
    n = n_min
    while peak_cell_peclet(Ra, Pr, n) > 2.0:
        n = 16 * (n // 16 + 1)
    return n


def prepare(cfg):
    c = cfg["cavity"]
    Ra, Pr = float(c["Ra"]), float(c["Pr"])
    if not (Ra > 0 and Pr > 0):
        raise SetupError(f"[cavity] Ra = {Ra}, Pr = {Pr}; both must be > 0")
    shape = [int(v) for v in cfg["domain"]["shape"]]
    if len(set(shape)) != 1:
        raise SetupError(f"[cavity] needs a cube; domain.shape = {shape}")
    n = int(c["n"]) if int(c["n"]) > 0 else auto_size(Ra, Pr, shape[0])
    cfg["domain"]["shape"] = [n, n, n]
    dx, dt = float(cfg["domain"]["dx"]), float(cfg["domain"]["dt"])
    g = float(cfg["fluid"]["gravity"])
    if not g > 0:   # Ra sets g beta dT through beta / g: without gravity Ra means nothing
        raise SetupError(f"[fluid] gravity = {g} is not allowed with [cavity]: it must be > 0 (m/s^2)")
    lat = lattice_numbers(Ra, Pr, n, float(c["mach"]))
    dT = float(c["T_hot"]) - float(c["T_cold"])
    g_lu = g * dt * dt / dx
    cfg["fluid"]["nu"] = lat["nu"] * dx * dx / dt
    # expected peak velocity ~0.3 U (Fusegi et al.: 0.14 U at Ra 1e3 to 0.26 U at 1e5): Mach / Peclet checks
    cfg["fluid"]["u_char"] = 0.3 * lat["U"] * dx / dt
    T_mid = 0.5 * (float(c["T_hot"]) + float(c["T_cold"]))
    sp = cfg.setdefault("species", {})
    t = sp.get("T", {})
    t.update({"D": lat["D"] * dx * dx / dt, "beta": -lat["g_beta_dT"] / (g_lu * dT), "C_init": T_mid, "C_ref": T_mid,
              "fixed": {"x_lo": float(c["T_hot"]), "x_hi": float(c["T_cold"])}})
    t.setdefault("advection", "central")
    sp["T"] = t
    c["_lattice"] = lat


def nusselt(sim, table):
    T = sim.conc[sim.species["T"]]
    n = sim.shape[0]
    dT = float(table["T_hot"]) - float(table["T_cold"])
    Tw_h, Tw_c = float(table["T_hot"]), float(table["T_cold"])
    grad_hot = (-8.0 * Tw_h + 9.0 * T[0] - T[1]) / 3.0
    grad_cold = (8.0 * Tw_c - 9.0 * T[-1] + T[-2]) / 3.0
    return {"nusselt_hot": float(-grad_hot.mean() * n / dT),
            "nusselt_cold": float(-grad_cold.mean() * n / dT),
            "nusselt_hot_scheme_flux": float(2.0 * (Tw_h - T[0]).mean() * n / dT)}


class NusseltTracker(Tracker):
    """Ends the run (StopRun 'converged') when Nu changes by less than tol (relative) between
    two checks; at the end, the Nusselt numbers and the published references."""

    def __init__(self, table):
        self.table, self.interval, self.history = table, int(table["check_every"]), []

    def handle(self, sim, step):
        self.history.append((step, nusselt(sim, self.table)["nusselt_hot"]))
        h = self.history
        if len(h) >= 2 and step >= int(self.table["min_steps"]) and \
                abs(h[-1][1] - h[-2][1]) < float(self.table["tol"]) * abs(h[-1][1]):
            raise StopRun("converged")

    def finish(self, sim, step):
        table = self.table
        out = nusselt(sim, table)
        Ra = float(table["Ra"])
        ref = {k: v[Ra] for k, v in REFERENCE.items() if Ra in v}
        out.update({"Ra": Ra, "Pr": float(table["Pr"]), "reference_nusselt_mean_hot": ref,
                    "nusselt_history": self.history[-20:], "lattice_cavity": table.get("_lattice")})
        print(f"cavity Ra = {Ra:g}: mean Nusselt number on the hot wall = {out['nusselt_hot']:.4f} "
              f"(cold wall {out['nusselt_cold']:.4f}; references {ref})")
        return out


def attach(sim, table, ctx):
    ctx.trackers.append(NusseltTracker(table))


SCENE_SECTION = Section("cavity", dict(KEYS, _lattice=None), prepare=prepare, attach=attach)

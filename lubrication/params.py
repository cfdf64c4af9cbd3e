"""Physical parameters -> dimensionless numbers for each choice of time scale (Tables 3, 4).

``python -m lubrication params`` prints Table 4 from the parameter list of the Methods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

__all__ = ["PhysicalParameters", "TIME_SCALES", "from_3d_scene", "table4"]

TIME_SCALES = ("B", "Ra", "D", "Q")


@dataclass(frozen=True)
class PhysicalParameters:
    """SI values; defaults are the Methods' list (Fig 6).  ``c_ini`` None means c_ini = C0
    (our default, docs/model-notes.md, 1); ``C0`` None means C0 = r L^2 / D as in the Methods."""

    K_M: float = 100.0        # mol/m^3
    h0: float = 0.15e-3       # m
    H: float = 1.5e-3         # m
    L: float = 4e-3           # m
    F: float = 1.5e-15        # N m (bending stiffness, F = kappa_b / b0)
    g: float = 9.81           # m/s^2
    mu: float = 1e-3          # Pa s
    rho: float = 1e3          # kg/m^3
    beta: float = 1e-5        # m^3/mol
    D: float = 1.43e-9        # m^2/s
    r: float = 0.005          # mol/(m^3 s)
    C0: float | None = None   # mol/m^3
    c_ini: float | None = None

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name in ("C0", "c_ini"):
                continue
            if not (isinstance(v, (int, float)) and v > 0 and v < float("inf")):
                raise ValueError(f"physical parameter {f.name} = {v!r} is not allowed: it must be a "
                                 "finite number > 0")
        if self.h0 >= self.H:
            raise ValueError(f"h0 = {self.h0} is not allowed: it must be below H = {self.H}")

    @property
    def concentration_scale(self) -> float:
        return self.C0 if self.C0 is not None else self.r * self.L**2 / self.D

    @property
    def initial_concentration(self) -> float:
        return self.c_ini if self.c_ini is not None else self.concentration_scale

    def time_scale(self, which: str) -> float:
        """tau_B, tau_Ra, tau_D or tau_Q of Table 3, in seconds."""
        p, C0 = self, self.concentration_scale
        taus = {
            "B": 12 * p.mu * p.L**6 / (p.h0**3 * p.F),
            "Ra": 24 * p.mu * p.L**2 / (p.rho * p.g * p.beta * C0 * p.h0**2 * p.H),
            "D": p.L**2 / p.D,
            "Q": C0 / p.r,
        }
        if which not in taus:
            raise ValueError(f"time scale {which!r} is not allowed: it must be one of {TIME_SCALES}")
        return taus[which]

    def numbers(self, which: str = "Ra") -> dict:
        """The dimensionless numbers of eqn (25) on time scale tau_which, plus the ratios."""
        p, C0, tau = self, self.concentration_scale, self.time_scale(which)
        return dict(
            tau=tau,
            B=tau * p.h0**3 * p.F / (12 * p.mu * p.L**6),
            Ra=tau * p.g * p.rho * p.beta * C0 * p.h0**2 * p.H / (24 * p.mu * p.L**2),
            D=tau * p.D / p.L**2,
            Q=tau * p.r / C0,
            h0_over_H=p.h0 / p.H,
            cini_over_C0=self.initial_concentration / C0,
            KM_over_C0=p.K_M / C0,
        )

    def with_(self, **changes) -> PhysicalParameters:
        return replace(self, **changes)

    def from_numbers(self, numbers: dict, which: str = "Ra") -> PhysicalParameters:
        """The inverse of numbers(): the physical inputs that give these dimensionless numbers on the time
        scale ``which``, keeping this one's L, H, mu, rho, g, D and r (C0 = r L^2 / D, so Q = D~ and r
        are fixed together).  The numbers set h0 (h0_over_H), the time scale (D~ = tau D / L^2), then F (B),
        beta (Ra), c_ini (cini_over_C0) and K_M (KM_over_C0).  Raises ValueError when D~ and Q disagree
        (no r gives them with C0 = r L^2 / D) or a number is missing."""
        need = ("B", "Ra", "D", "Q", "h0_over_H", "cini_over_C0", "KM_over_C0")
        missing = [k for k in need if k not in numbers]
        if missing:
            raise ValueError(f"from_numbers: {missing} missing; give all of {list(need)}")
        p = self if self.C0 is None else replace(self, C0=None)
        C0 = p.concentration_scale
        tau = numbers["D"] * p.L**2 / p.D
        if not math.isclose(numbers["Q"], numbers["D"], rel_tol=1e-9):
            raise ValueError(f"from_numbers: Q = {numbers['Q']:g} and D = {numbers['D']:g} differ; with C0 = r L^2 / D "
                             f"they are equal on every time scale")
        h0 = numbers["h0_over_H"] * p.H
        F = numbers["B"] * 12 * p.mu * p.L**6 / (tau * h0**3)
        beta = numbers["Ra"] * 24 * p.mu * p.L**2 / (tau * p.g * p.rho * C0 * h0**2 * p.H)
        out = replace(p, h0=h0, F=F, beta=beta, c_ini=numbers["cini_over_C0"] * C0, K_M=numbers["KM_over_C0"] * C0)
        if not math.isclose(out.time_scale(which), tau, rel_tol=1e-9):
            raise ValueError(f"from_numbers: the numbers are not on the time scale tau_{which} (D~ = {numbers['D']:g} "
                             f"gives tau = {tau:.4g} s, tau_{which} of the result is {out.time_scale(which):.4g} s)")
        return out


def table4(p: PhysicalParameters | None = None) -> str:
    """Table 4 as text: one row per time scale."""
    p = p or PhysicalParameters()
    lines = [f"C0 = r L^2 / D = {p.concentration_scale:.4g} mol/m^3",
             f"{'time scale':>12} {'tau (s)':>10} {'B':>10} {'Ra':>10} {'D~':>10} {'Q':>10}"]
    for w in TIME_SCALES:
        n = p.numbers(w)
        lines.append(f"{'tau_' + w:>12} {n['tau']:10.2e} {n['B']:10.2e} {n['Ra']:10.2e} "
                     f"{n['D']:10.2e} {n['Q']:10.2e}")
    return "\n".join(lines)


def from_3d_scene(scene, sets=(), enzyme: str | None = None) -> tuple[PhysicalParameters, dict]:
    """The lubrication model's physical inputs from a fullsim scene's own: one conversion for both
    models (docs/model-notes.md).  Returns (PhysicalParameters, where), `where` naming the scene
    value each field came from.

    * L, H: the box's x length and height (shape x dx);
    * h0: the sheet's initial height above the floor (initial_height_r0 x the node-wall r0), the
      film the lubrication sheet starts on;
    * F = kappa_b / b0 (b0 = spacing_dx x dx), the plate's bending stiffness of the node network;
    * r = 2 r_m / H: the sheet's areal rate r_m on both faces spread over the chamber height (the
      lubrication source is per volume); K_M the enzyme's (Table 2);
    * D, beta, c_ini: the enzyme's substrate in the scene (its D and beta where the scene sets
      them, else Table 1's), c_ini its C_init; C0 = r L^2 / D as in the Methods;
    * mu = nu rho0, rho = rho0, g: the fluid's.

    enzyme: which of the sheet's enzymes drives the model (default: the one with the largest rate
    whose substrate is a species of the scene); where none acts, the x-walls' enzyme, r their r_max
    per wall area summed over the walls and over L (the chamber's mean rate per volume)."""
    from fullsim.chemistry import chemical
    from fullsim.chemistry import enzyme as enzyme_of
    from fullsim.scene import load_scene
    from fullsim.sheet.section import OUTPUT_KEYS
    from fullsim.sheet.spec import parse_sheet, wall_r0

    cfg = load_scene(scene, list(sets))
    d, f, sh = cfg["domain"], cfg["fluid"], cfg.get("sheet")
    if not sh:
        raise ValueError(f"scene {scene!r} has no [sheet]: nothing to convert")
    dx = float(d["dx"])
    nx, _, nz = (int(n) for n in d["shape"])
    species = {chemical(k).name: (k, v) for k, v in cfg.get("species", {}).items()}
    rates = {k: float(v) for k, v in sh.get("rates", {}).items() if float(v) > 0}
    usable = {e: r for e, r in rates.items() if chemical(enzyme_of(e).substrate).name in species}
    H, L = nz * dx, nx * dx
    # the side walls' enzymes, where no sheet enzyme acts: their rate per volume, r_max per wall area over L
    walls = {}
    for face, w in cfg.get("walls", {}).items():
        if w.get("enzyme") and chemical(enzyme_of(w["enzyme"]).substrate).name in species and face in ("x_lo", "x_hi"):
            walls[w["enzyme"]] = walls.get(w["enzyme"], 0.0) + float(w["r_max"]) / L
    wall_rate = None
    if enzyme is None and not usable and walls:
        enzyme = max(walls, key=walls.get)
    if enzyme in walls and enzyme not in usable:
        wall_rate = walls[enzyme]
        usable = {enzyme: wall_rate}
    if enzyme is None:
        if not usable:
            raise ValueError(f"scene {scene!r}: no sheet enzyme with a rate > 0 has its substrate among the "
                             f"species {sorted(species)}")
        enzyme = max(usable, key=usable.get)
    elif enzyme not in usable:
        raise ValueError(f"enzyme = {enzyme!r} is not allowed: it must be one of {sorted(usable)} (a sheet enzyme "
                         f"with a rate > 0 whose substrate is a species of {scene!r})")
    enz = enzyme_of(enzyme)
    sub = chemical(enz.substrate)
    key, sp = species[sub.name]
    spec = parse_sheet({k: v for k, v in sh.items() if k not in OUTPUT_KEYS})
    H = nz * dx
    vals = dict(L=nx * dx, H=H, h0=spec.initial_height_r0 * wall_r0(spec) * dx,
                F=spec.kappa_b / (spec.spacing_dx * dx), g=float(f["gravity"]),
                mu=float(f["nu"]) * float(f["rho0"]), rho=float(f["rho0"]),
                beta=float(sp["beta"]) if sp.get("beta") is not None else sub.beta_si,
                D=float(sp["D"]) if sp.get("D") is not None else sub.diffusivity,
                r=2.0 * rates[enzyme] / H if wall_rate is None else wall_rate, K_M=enz.K_M_si,
                c_ini=float(sp["C_init"]))
    table1 = f"Table 1 ({sub.name})"
    where = dict(L="domain.shape[0] x dx", H="domain.shape[2] x dx", h0="sheet.initial_height_r0 x wall r0 x dx",
                 F="sheet.kappa_b / (sheet.spacing_dx x dx)", g="fluid.gravity", mu="fluid.nu x fluid.rho0",
                 rho="fluid.rho0", beta=f"species.{key}.beta" if sp.get("beta") is not None else table1,
                 D=f"species.{key}.D" if sp.get("D") is not None else table1,
                 r=f"2 sheet.rates.{enzyme} / H" if wall_rate is None else f"walls' r_max ({enzyme}) / L",
                 K_M=f"Table 2 ({enzyme})", c_ini=f"species.{key}.C_init")
    return PhysicalParameters(**vals), where

"""Physical parameters -> dimensionless numbers for each choice of time scale (Tables 3, 4).

``python -m lubrication params`` prints Table 4 from the parameter list of the Methods.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

__all__ = ["PhysicalParameters", "TIME_SCALES"]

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

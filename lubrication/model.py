"""The lubrication model, eqns (23)-(24) of Manna et al. (2020), in dimensionless form.

Unknowns: the sheet height ``h`` (h~ = h/h0) on the sheet and the reactant depletion
``c`` (c~, with c = c_ini - C0 c~) on the whole chamber.  With e = h0/H and
g = H/h0 - h (the gap to the ceiling)::

    h_t = d/dx [ M(h) ( B h_xxxxx - Ra ( 2 e (c_ini/C0 - c) h_x + c_x (1 - e h) ) ) ]   (23)
    M(h) = h^3 g^3 / (h^3 + g^3) = 1 / (h^-3 + g^-3)
    c_t = D c_xx + Q (c_ini/C0 - c) / ((K_M + c_ini)/C0 - c) f(x)                        (24)

Eqn (24) is printed with "-Q" in the paper; substituting c = c_ini - C0 c~ into eqn (20)
gives "+Q" (the depletion grows where the enzyme works), which is what we use.

Boundary conditions (21): free sheet ends h_xx = h_xxx = h_xxxx = 0; zero flux of c at
the chamber walls.  ``sheet_ends="periodic"`` replaces both by periodicity on a sheet that
spans the chamber (an infinite sheet; used for the dispersion relation).

This module holds only the model's parameters and their validation: no grids, no solvers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

__all__ = ["DimensionlessNumbers", "Patch", "SheetModel", "mobility"]


def _require(cond: bool, name: str, allowed: str, value) -> None:
    if not cond:
        raise ValueError(f"{name} = {value!r} is not allowed: {name} must be {allowed}")


def _finite_nonneg(name: str, value: float) -> None:
    _require(isinstance(value, (int, float)) and math.isfinite(value) and value >= 0,
             name, "a finite number >= 0", value)


@dataclass(frozen=True)
class Patch:
    """An enzyme-coated (active) interval [start, end] of the sheet, in x/L from the left wall."""

    start: float
    end: float

    def __post_init__(self):
        for n in ("start", "end"):
            v = getattr(self, n)
            _require(isinstance(v, (int, float)) and math.isfinite(v), f"patch.{n}",
                     "a finite number", v)
        _require(self.end > self.start, "patch.end", f"> patch.start = {self.start}", self.end)


@dataclass(frozen=True)
class DimensionlessNumbers:
    """The numbers of eqn (25) that every lubrication model shares (defaults: Table 4's tau_Ra row)."""

    Ra: float = 1.0
    B: float = 2.1e-7
    D: float = 0.19
    Q: float = 0.19
    h0_over_H: float = 0.1
    cini_over_C0: float = 1.0
    KM_over_C0: float = 100.0 / 55.6


@dataclass(frozen=True)
class SheetModel(DimensionlessNumbers):
    """Dimensionless numbers and geometry of one lubrication scene (x in units of L)."""

    sheet_start: float = 0.21875
    sheet_end: float = 0.78125
    patches: tuple[Patch, ...] = field(default_factory=lambda: (Patch(0.3, 0.7),))
    sheet_ends: str = "free"
    # Optional contact regularisation (off by default): a wall repulsion of the Morse form
    # of eqn (1) acting as a disjoining pressure Pi(h) = -dU/dh,
    # U = contact_strength (1 - exp(-contact_width (h - contact_range)))^2 for h < contact_range,
    # which enters eqn (23) as B h_xxxxx -> B h_xxxxx - d/dx Pi(h).  It lets the sheet rest on
    # the bottom wall instead of ending the run at touchdown.  Heights in units of h0.
    contact_strength: float = 0.0
    contact_range: float = 0.1
    contact_width: float = 40.0
    # The sheet's buoyancy against the solution around it, rho0 beta C0 units, in the drive's
    # 2 e (. - c) h_x term.  None: c_ini/C0, the paper's sheet as dense as the solvent.  A sheet of
    # excess density d over the initial solution has -d / (rho0 beta C0) (validation/README.md).
    sheet_buoyancy_over_C0: float | None = None

    def __post_init__(self):
        for n in ("Ra", "B", "D", "Q", "cini_over_C0", "KM_over_C0", "contact_strength"):
            _finite_nonneg(n, getattr(self, n))
        for n in ("contact_range", "contact_width"):
            v = getattr(self, n)
            _require(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, n,
                     "a finite number > 0", v)
        if self.contact_strength > 0:
            _require(self.contact_range < 1, "contact_range", "< 1 (below the initial height h0)",
                     self.contact_range)
        sb = self.sheet_buoyancy_over_C0
        _require(sb is None or (isinstance(sb, (int, float)) and math.isfinite(sb)), "sheet_buoyancy_over_C0",
                 "None (the paper's: cini_over_C0) or a finite number", sb)
        e = self.h0_over_H
        _require(isinstance(e, (int, float)) and math.isfinite(e) and 0 < e < 1,
                 "h0_over_H", "in the open interval (0, 1)", e)
        _require(self.sheet_ends in ("free", "periodic"), "sheet_ends",
                 "'free' or 'periodic'", self.sheet_ends)
        s0, s1 = self.sheet_start, self.sheet_end
        for n, v in (("sheet_start", s0), ("sheet_end", s1)):
            _require(isinstance(v, (int, float)) and math.isfinite(v), n, "a finite number", v)
        _require(0 <= s0 < s1 <= 1, "sheet_start, sheet_end",
                 "0 <= sheet_start < sheet_end <= 1 (the sheet must fit in the chamber 0 <= x/L <= 1)",
                 (s0, s1))
        if self.sheet_ends == "periodic":
            _require(s0 == 0 and s1 == 1, "sheet_start, sheet_end",
                     "0 and 1 for a periodic sheet", (s0, s1))
        for p in self.patches:
            _require(isinstance(p, Patch), "patches", "a sequence of Patch", p)
            _require(s0 <= p.start and p.end <= s1, "patch",
                     f"inside the sheet [{s0}, {s1}]", (p.start, p.end))
        if self.KM_over_C0 == 0 and self.cini_over_C0 == 0 and self.Q > 0:
            raise ValueError("KM_over_C0 = 0 and cini_over_C0 = 0 make the reaction rate 0/0: "
                             "KM_over_C0 + cini_over_C0 must be > 0")

    @property
    def buoyancy_over_C0(self) -> float:
        """The sheet's buoyancy in the drive: sheet_buoyancy_over_C0, or c_ini/C0 (the paper's)."""
        return self.cini_over_C0 if self.sheet_buoyancy_over_C0 is None else float(self.sheet_buoyancy_over_C0)

    @property
    def ceiling(self) -> float:
        """H/h0: the height of the chamber ceiling in units of h0."""
        return 1.0 / self.h0_over_H

    def replace(self, **changes) -> SheetModel:
        return replace_checked(self, changes)

    def growth_rate(self, k: float) -> float:
        """Linear growth rate s(k) of a mode exp(ikx + st) about h = 1, c = 0 (docs/model-notes.md, 1.2)."""
        return mobility(1.0, self.ceiling) * (
            2 * self.Ra * self.h0_over_H * self.buoyancy_over_C0 * k**2 - self.B * k**6)

    def fastest_wavenumber(self) -> float:
        """k at which s(k) is largest: k^4 = 2 Ra e b / (3 B), b the sheet's buoyancy (c_ini/C0 for the paper's)."""
        b = self.buoyancy_over_C0
        if not b > 0:
            raise ValueError(f"sheet buoyancy {b} <= 0: no mode grows (s(k) < 0 for every k)")
        return (2 * self.Ra * self.h0_over_H * b / (3 * self.B)) ** 0.25


def replace_checked(model, changes: dict):
    """A copy of the frozen dataclass `model` with `changes`, unknown names refused by name."""
    names = {f.name for f in fields(model)}
    unknown = set(changes) - names
    if unknown:
        raise ValueError(f"unknown model parameter(s) {sorted(unknown)}; allowed: {sorted(names)}")
    d = {f.name: getattr(model, f.name) for f in fields(model)}
    d.update(changes)
    return type(model)(**d)


def mobility(h, ceiling):
    """M(h) = 1 / (h^-3 + (H/h0 - h)^-3), the mobility of eqn (23)."""
    g = ceiling - h
    return 1.0 / (h**-3.0 + g**-3.0)

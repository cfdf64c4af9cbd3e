"""The lubrication model in two lateral dimensions: the sheet as a plate over (x, y).

Unknowns (dimensionless as in eqns (23)-(24), x and y in units of the chamber length L): the sheet
height h(x, y) on the sheet, the depletion c(x, y) on the whole chamber, and the pressure P(x, y)
above the sheet.  With g = H/h0 - h (the gap to the ceiling) and e = h0/H (docs/lubrication-2d.md)::

    p^- - p^+ = B lap^2 h + w                               (the plate: bending pressure and its weight)
    q^- = -h^3 grad p^-,   q^+ = -g^3 (grad p^+ + G)        (the two layers' fluxes)
    G   = Ra ( 2 e (b - c) grad h + (1 - e h) grad c ),  b the sheet's buoyancy (c_ini/C0 unless given)
    h_t = -div q^-                                          (kinematic condition)
    0   = div (q^- + q^+)                                   (incompressible: P is algebraic)
    c_t = D lap c + Q (c_ini/C0 - c) / ((K_M + c_ini)/C0 - c) f(x, y)

with P = p^+.  In one lateral dimension q^- + q^+ = 0 and the first four lines give eqn (23).
Beside the sheet (chamber = "whole") the chamber is one open layer of depth H: q = -(H/h0)^3 (grad P + Ra
grad c), P the floor's pressure, 0 = div q.  Free sheet edges: h_nn = h_nnn = 0, p^+ = p^- (lap^2 h = 0),
the pressure continuous into the open layer and the flux conserved; chamber = "edge_closure" instead has
no net flux through the edge (the 1D closure: the fluid drawn under the edge leaves above it).  No flux
of c or of fluid at the chamber walls.

This module holds the model's parameters and their validation: no grids, no solvers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .model import DimensionlessNumbers, SheetModel, _finite_nonneg, _require, replace_checked

__all__ = ["Rect", "PlateModel", "PlateReaction", "PlateSpecies", "BENDINGS", "CHAMBERS", "WALLS"]

CHAMBERS = ("whole", "edge_closure")
BENDINGS = ("plate", "network")
WALLS = ("x_lo", "x_hi", "y_lo", "y_hi")   # the chamber's side walls x = 0, x = 1, y = 0, y = width


def _finite(name, v):
    _require(isinstance(v, (int, float)) and math.isfinite(v), name, "a finite number", v)


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle [x0, x1] x [y0, y1] in units of L (a patch or the sheet)."""

    x0: float
    x1: float
    y0: float
    y1: float

    def __post_init__(self):
        for n in ("x0", "x1", "y0", "y1"):
            _finite(f"rect.{n}", getattr(self, n))
        _require(self.x1 > self.x0, "rect.x1", f"> rect.x0 = {self.x0}", self.x1)
        _require(self.y1 > self.y0, "rect.y1", f"> rect.y0 = {self.y0}", self.y1)

    def inside(self, other: Rect) -> bool:
        return (other.x0 <= self.x0 and self.x1 <= other.x1 and other.y0 <= self.y0
                and self.y1 <= other.y1)


@dataclass(frozen=True)
class PlateSpecies:
    """One solute of a several-species plate model.  Its field c is its depletion, (C_init - C) / C0, so a
    product's is negative; ``weight`` is its expansion coefficient over the reference species' (the one
    Ra is made with): the drive's c is sum(weight c) over the species."""

    name: str
    D: float                 # diffusivity on the run's scales, tau D / L^2
    weight: float = 1.0      # beta / beta_ref
    cini_over_C0: float = 0.0

    def __post_init__(self):
        _require(isinstance(self.name, str) and self.name, "species.name", "a non-empty string", self.name)
        _finite_nonneg(f"species {self.name}: D", self.D)
        _finite(f"species {self.name}: weight", self.weight)
        _finite_nonneg(f"species {self.name}: cini_over_C0", self.cini_over_C0)


@dataclass(frozen=True)
class PlateReaction:
    """One enzyme of a several-species plate model: substrate -> products at the Michaelis-Menten rate
    Q C / (K_M + C), C the substrate's concentration over C0, on its patches (less its masks) of the sheet
    and on the named chamber walls (WALLS: there Q is per wall area, tau r_wall / (C0 L), and acts in the
    cells beside the wall).  Indices are into PlateModel.species; each product as (index, moles per mole
    of substrate)."""

    substrate: int
    Q: float
    KM_over_C0: float
    products: tuple[tuple[int, float], ...] = ()
    patches: tuple[Rect, ...] = ()
    masks: tuple[Rect, ...] = ()
    walls: tuple[str, ...] = ()
    name: str = ""

    def __post_init__(self):
        label = f"reaction {self.name or self.substrate}"
        _finite_nonneg(f"{label}: Q", self.Q)
        _finite_nonneg(f"{label}: KM_over_C0", self.KM_over_C0)
        for w in self.walls:
            _require(w in WALLS, f"{label}: walls", f"names from {WALLS}", w)
        _require(bool(self.patches) or bool(self.walls), f"{label}: patches / walls", "at least one of them", ())


@dataclass(frozen=True)
class PlateModel(DimensionlessNumbers):
    """Dimensionless numbers and geometry of one 2D lubrication scene (the chamber [0, 1] x [0, width])."""

    width: float = 1.0
    sheet: Rect = field(default_factory=lambda: Rect(0.21875, 0.78125, 0.21875, 0.78125))
    patches: tuple[Rect, ...] = field(default_factory=lambda: (Rect(0.3, 0.7, 0.3, 0.7),))
    masks: tuple[Rect, ...] = ()     # enzyme-free rectangles painted over the patches (an AP rim: sheet - centre)
    # the sheet's own buoyancy in the drive 2 e (b - c) grad h, over C0; None: c_ini/C0 (the paper's sheet, with the
    # density of solvent); negative for a sheet heavier than the solution (SheetModel's, in 2D)
    sheet_buoyancy_over_C0: float | None = None
    # the floor's contact (SheetModel's, in 2D): a Morse repulsion U = contact_strength (1 - exp(-contact_width
    # (h - contact_range)))^2 for h < contact_range, its disjoining pressure -dU/dh added to the sheet's pressure;
    # off at contact_strength = 0 (then a touchdown event ends the run)
    contact_strength: float = 0.0
    contact_range: float = 0.1
    contact_width: float = 40.0
    # the sheet's weight per area as a normal load, p^- - p^+ = B lap^2 h + sheet_weight, over the pressure scale
    # 12 mu L^2 / (tau h0^2); 0: a sheet of the solution's weight (the paper's)
    sheet_weight: float = 0.0
    # "whole": beside the sheet the chamber is one open layer of depth H with its own flux and buoyancy, the pressure
    # continuous and the flux conserved at a free edge; "edge_closure": no net flux through a free edge (the 1D's)
    chamber: str = "whole"
    # the sheet's bending pressure: "plate", B lap^2 h (an isotropic plate, the paper's eqn (11)); "network",
    # B (h_xxxx + h_yyyy), the continuum limit of the 3D sheet's row and column triplets (fullsim.sheet.network),
    # which store no twist and no cross term (energy B/2 (h_xx^2 + h_yy^2))
    bending: str = "plate"
    # a prescribed upward force on the fluid over the sheet's centre (fullsim's [lift] table): its total in sheet
    # weights (lift x sheet_weight x the sheet's area), a Gaussian of width lift_sigma (in L) about the sheet's
    # centre.  It enters as its column integral Phi(x, y), a pressure in the drive beside Ra (1 - e h) c
    lift: float = 0.0
    lift_sigma: float = 0.075
    # several solutes (PlateSpecies) and their enzymes (PlateReaction), in place of the one reactant that D, Q,
    # cini_over_C0, KM_over_C0 and patches describe (which are then not used); empty: the one reactant
    species: tuple = ()
    reactions: tuple = ()

    def __post_init__(self):
        _require(self.chamber in CHAMBERS, "chamber", f"one of {CHAMBERS}", self.chamber)
        _require(self.bending in BENDINGS, "bending", f"one of {BENDINGS}", self.bending)
        for n in ("Ra", "B", "D", "Q", "cini_over_C0", "KM_over_C0", "contact_strength", "sheet_weight", "lift"):
            _finite_nonneg(n, getattr(self, n))
        if self.lift > 0:
            _require(self.sheet_weight > 0, "sheet_weight", "> 0 with a lift (the lift is given in sheet weights)",
                     self.sheet_weight)
        for n in ("contact_range", "contact_width", "lift_sigma"):
            v = getattr(self, n)
            _require(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, n, "a finite number > 0", v)
        if self.contact_strength > 0:
            _require(self.contact_range < 1, "contact_range", "< 1 (below the initial height h0)", self.contact_range)
        e = self.h0_over_H
        _require(isinstance(e, (int, float)) and math.isfinite(e) and 0 < e < 1,
                 "h0_over_H", "in the open interval (0, 1)", e)
        _require(isinstance(self.width, (int, float)) and math.isfinite(self.width) and self.width > 0,
                 "width", "a finite number > 0 (the chamber's width / its length L)", self.width)
        _require(isinstance(self.sheet, Rect), "sheet", "a Rect", self.sheet)
        _require(self.sheet.inside(Rect(0.0, 1.0, 0.0, self.width)), "sheet",
                 f"inside the chamber [0, 1] x [0, {self.width:g}]", self.sheet)
        for name, rects in (("patch", self.patches), ("mask", self.masks)):
            for p in rects:
                _require(isinstance(p, Rect), name + "es", "a sequence of Rect", p)
                _require(p.inside(self.sheet), name, f"inside the sheet {self.sheet}", p)
        if self.KM_over_C0 == 0 and self.cini_over_C0 == 0 and self.Q > 0:
            raise ValueError("KM_over_C0 = 0 and cini_over_C0 = 0 make the reaction rate 0/0: "
                             "KM_over_C0 + cini_over_C0 must be > 0")
        sb = self.sheet_buoyancy_over_C0
        _require(sb is None or (isinstance(sb, (int, float)) and not isinstance(sb, bool) and math.isfinite(sb)),
                 "sheet_buoyancy_over_C0", "None (the paper's: cini_over_C0) or a finite number", sb)
        _require(bool(self.species) == bool(self.reactions), "species / reactions",
                 "given together (several solutes need their enzymes, and the enzymes their solutes)", ())
        for sp_ in self.species:
            _require(isinstance(sp_, PlateSpecies), "species", "a sequence of PlateSpecies", sp_)
        n = len(self.species)
        for r in self.reactions:
            _require(isinstance(r, PlateReaction), "reactions", "a sequence of PlateReaction", r)
            for i in (r.substrate, *(k for k, _ in r.products)):
                _require(isinstance(i, int) and 0 <= i < n, f"reaction {r.name}: species index",
                         f"an integer in [0, {n})", i)
            for name, rects in (("patch", r.patches), ("mask", r.masks)):
                for p in rects:
                    _require(isinstance(p, Rect) and p.inside(self.sheet), f"reaction {r.name}: {name}",
                             f"a Rect inside the sheet {self.sheet}", p)
            sub = self.species[r.substrate]
            if r.KM_over_C0 == 0 and sub.cini_over_C0 == 0 and r.Q > 0:
                raise ValueError(f"reaction {r.name}: KM_over_C0 = 0 with its substrate's cini_over_C0 = 0 makes "
                                 f"the rate 0/0")

    @property
    def buoyancy_over_C0(self) -> float:
        """The sheet's buoyancy in the drive: sheet_buoyancy_over_C0, or the initial solution's over the
        solvent's, c_ini/C0 (the paper's; with several species the sum of weight c_ini/C0)."""
        if self.sheet_buoyancy_over_C0 is not None:
            return float(self.sheet_buoyancy_over_C0)
        if self.species:
            return float(sum(s.weight * s.cini_over_C0 for s in self.species))
        return self.cini_over_C0

    @property
    def ceiling(self) -> float:
        """H/h0: the height of the chamber ceiling in units of h0."""
        return 1.0 / self.h0_over_H

    def replace(self, **changes) -> PlateModel:
        return replace_checked(self, changes)

    def growth_rate(self, k: float) -> float:
        """Linear growth rate s(k), k = ``|k|``, of a mode about h = 1, c = 0: the 1D one, isotropic in (x, y)."""
        return self.as_strip().growth_rate(k)

    @classmethod
    def strip(cls, m: SheetModel, width: float = 0.25) -> PlateModel:
        """The 1D model `m` as a y-uniform plate: the sheet and patches span the chamber's width."""
        _require(m.sheet_ends == "free", "sheet_ends", "'free' for a plate", m.sheet_ends)
        return cls(Ra=m.Ra, B=m.B, D=m.D, Q=m.Q, h0_over_H=m.h0_over_H, cini_over_C0=m.cini_over_C0,
                   KM_over_C0=m.KM_over_C0, width=width, sheet_buoyancy_over_C0=m.sheet_buoyancy_over_C0,
                   contact_strength=m.contact_strength, contact_range=m.contact_range, contact_width=m.contact_width,
                   sheet=Rect(m.sheet_start, m.sheet_end, 0.0, width),
                   patches=tuple(Rect(p.start, p.end, 0.0, width) for p in m.patches))

    def as_strip(self) -> SheetModel:
        """The x-section of this plate as a 1D model (patches projected on x)."""
        from .model import Patch
        return SheetModel(Ra=self.Ra, B=self.B, D=self.D, Q=self.Q, h0_over_H=self.h0_over_H,
                          cini_over_C0=self.cini_over_C0, KM_over_C0=self.KM_over_C0,
                          sheet_buoyancy_over_C0=self.sheet_buoyancy_over_C0, contact_strength=self.contact_strength,
                          contact_range=self.contact_range, contact_width=self.contact_width,
                          sheet_start=self.sheet.x0, sheet_end=self.sheet.x1,
                          patches=tuple(Patch(p.x0, p.x1) for p in self.patches))

"""The `[sheet]` section of a scene: SI parameters, validation, conversion to lattice units.

Everything the paper gives comes from its Methods and captions; everything it leaves
open (docs/model-notes.md, 2.1) has a default here, is a scene parameter, and goes into
each run's metadata (`SheetSpec.as_dict`).

Defaults chosen here (not in the paper):

* ``excess_density`` = 0.008 kg/m^3 (rho_s - rho_0).  Tuned on the Fig 1-2 scenes (20 x dt):
  the first choice, 0.05 kg/m^3 (a node's weight 2.5e-12 N, from the estimate that the buoyancy
  pressure ~ 0.03 kg/m^3 g H lifts a sheet of thickness t only if dRho_s t << that), kept every
  Fig 1-2 sheet flat on the floor for 122-159 simulated minutes, 0.012 fig1c/fig1d for 140
  (flat, the two moduli indistinguishable) and fig2d for 60; a
  neutrally buoyant sheet (0, as the lubrication model takes it) and 0.001-0.005 kg/m^3 were
  carried to the lid by the updraft within 45-90 minutes (fig1c, fig1d, fig2d).  0.008 lies
  between; the same for every scene.
* Morse ``epsilon`` = 4e-16 J, ``omega`` = 2e4 1/m (2/dx): the node-wall spring 2 eps omega^2
  = 3.2e-7 N/m would hold a 0.05 kg/m^3 node's weight (2.5e-12 N) 0.08 dx (6 %) below r0 (the
  paper tuned eps, omega "to ensure that the equilibrium distance ... is approximately r0").  First choice was
  10 x stiffer (4e-15 J); at 20 x the paper's dt that made the explicit IB coupling blow up
  once the inward flow had compressed the sheet to node-node contact (fig1c, fig2b after
  ~30-40 simulated minutes), so it was softened once; not tuned to any shape.
* ``coated_faces`` = 2 (both faces carry enzyme; the paper says so for catalase sheets);
  the coated area per node is S = coated_faces x (sheet area) / (number of nodes).
* ``reaction_offset_dx`` = 0 (the paper's eqn 4: each node reacts at its own position).  A value
  d > 0 moves every node's reaction point (substrate sampled and products released there) d dx
  along the sheet's unit normal, the side that faces up in the flat sheet: the top face of a
  sheet of half-thickness d.  A probe option (docs/results/log.md): it tested
  whether the underside's reaction, depleting the one-cell gap under the sheet, is what floats
  the sheet off.  It is not: with d = 1.3 the gap fluid was as light (species diffuse through
  the IB sheet) and fig1c lifted off as before.
* ``node_radius`` = 0 (off): the hydrodynamic radius a of a node (Methods: "each node ... is a sphere with
  effective hydrodynamic radius a that experiences fluid drag, characterized by the mobility
  mu = (6 pi eta a)^-1"; "the effective thickness of the elastic sheet is equal to the diameter 2a",
  so the paper's sheets have a = 0.13 mm).  With a > 0 a node moves with the fluid plus the slip of
  its own force, dr/dt = u(r) + mu F (the frictional point-particle coupling; the force F still goes
  to the fluid); a = 0 is eqn (5) as printed, dr/dt = u.  See docs/results/log.md.
* ``wall_r0_dx`` = None (the node-node ``r0_dx``, eqn (1) as printed): the Morse r0 of the node-wall
  term alone, i.e. the height at which a node rests on the floor.  The 4-point kernel reaches 2 dx,
  so a node resting below 1.5 dx draws its velocity from the cell next to the no-slip floor (its
  ghost cell dropped, the weights renormalised) and spreads its force into fluid the wall holds
  still: the resting sheet is glued to the floor (docs/model-notes.md, 6).  A rest height of 2.5 dx
  or more keeps the kernel clear of the floor's cells (``kernel.WALL_CLEAR_DX``).  The sheet starts
  at ``initial_height_r0`` times this rest height.
* ``buoyancy`` = "printed": eqn (3) as printed puts the solutal buoyancy everywhere, also in the fluid
  that fills the immersed sheet's volume: a sheet the solution permeates (a hydrogel; the species
  diffuse through it in this model, so this is the consistent reading).  "displaced": a solid sheet
  that holds no solute, net weight V (rho_s - rho_local) g with rho_local the solution's density at the
  node, i.e. each node's z force gains + g V rho0 sum_i beta_i (C_i(X) - C_i,ref) (C_i,ref: the species'
  buoyancy reference, the state in which rho_s - rho0 is the excess).  The IB sheet still lets the
  species through, so "displaced" describes a solid sheet only as far as its weight goes.
* ``shear_bonds`` = true: diagonal rods (same kappa_s) give the square network in-plane
  shear stiffness (see fullsim.sheet.network).
* Patch layouts of Figs 2-4 (the paper shows them only in schematics): in the scene files.
"""
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import chemistry
from ..units import check_bool, check_number, is_number, refuse

G = 9.81  # m/s^2


@dataclass(frozen=True)
class Patch:
    enzyme: str
    i: tuple  # inclusive node-index range along x
    j: tuple  # inclusive node-index range along y


@dataclass(frozen=True)
class SheetSpec:
    nodes: tuple = (16, 16)                 # n_i x n_j (2.25 mm = 15 b0 -> 16 nodes)
    spacing_dx: float = 1.5                 # b0 / dx
    thickness: float = 0.26e-3              # m
    kappa_s: float = 20e-12                 # N (20 pN)
    kappa_b: float = 0.22e-18               # N m^2 (0.22 pN mm^2)
    excess_density: float = 0.008           # kg/m^3, rho_s - rho_0 (tuned, see above)
    r0_dx: float = 1.3                      # Morse r0 / dx
    wall_r0_dx: float | None = None         # Morse r0 / dx of the node-wall term (None: r0_dx)
    epsilon: float = 4e-16                  # J (chosen)
    omega: float = 2e4                      # 1/m (chosen)
    initial_height_r0: float = 1.2          # node height above the bottom wall / the wall's r0
    centre_xy: tuple | None = None          # m; default: the box centre
    coated_faces: int = 2
    reaction_offset_dx: float = 0.0         # dx: react this far above the node line, along the normal
    node_radius: float = 0.0                # m; hydrodynamic radius a (0: no slip, dr/dt = u)
    shear_bonds: bool = True
    buoyancy: str = "printed"               # "printed" (permeable, eqn 3) | "displaced" (solid sheet)
    rates: dict = field(default_factory=dict)   # enzyme -> r_m,sheet (mol m^-2 s^-1)
    patches: tuple = ()

    def as_dict(self):
        d = asdict(self)
        d["patches"] = [asdict(p) for p in self.patches]
        return d


_KEYS = set(SheetSpec.__dataclass_fields__)
BUOYANCIES = ("printed", "displaced")


def wall_r0(spec):
    """The node-wall Morse r0 in dx: wall_r0_dx, or r0_dx when it is not given."""
    return spec.r0_dx if spec.wall_r0_dx is None else float(spec.wall_r0_dx)


# (key, unit) of the values that must be > 0: moduli, lengths, the Morse wall
_POSITIVE = (("spacing_dx", "dx"), ("thickness", "m"), ("kappa_s", "N"), ("kappa_b", "N m^2"), ("r0_dx", "dx"),
             ("epsilon", "J"), ("omega", "1/m"), ("initial_height_r0", "r0"))


def _int_pair(v, lo=None):
    return (isinstance(v, (list, tuple)) and len(v) == 2
            and all(isinstance(m, int) and not isinstance(m, bool) and (lo is None or m >= lo) for m in v))


def parse_sheet(table):
    """SheetSpec from the scene's [sheet] table (dict from tomllib); refuses bad input."""
    table = dict(table)
    allowed = (_KEYS - {"patches"}) | {"patch"}
    unknown = set(table) - allowed
    if unknown:
        raise ValueError(f"[sheet]: unknown key(s) {sorted(unknown)}; allowed {sorted(allowed)}")
    # shapes and types first, so that building the SheetSpec cannot fail on them
    if "nodes" in table and not _int_pair(table["nodes"], 3):
        refuse("sheet", "nodes", table["nodes"], "two integers >= 3")
    if table.get("centre_xy") is not None:
        c = table["centre_xy"]
        if not (isinstance(c, (list, tuple)) and len(c) == 2 and all(is_number(v) and np.isfinite(v) for v in c)):
            refuse("sheet", "centre_xy", c, "two finite numbers (m), the sheet centre in x and y")
        table["centre_xy"] = tuple(c)
    if "rates" in table and not isinstance(table["rates"], dict):
        refuse("sheet", "rates", table["rates"], "a table {ENZYME = mol m^-2 s^-1}")
    patches = table.pop("patch", [])
    if not isinstance(patches, list):
        refuse("sheet", "patch", patches, "an array of tables {enzyme, i = [first, last], j = [first, last]}")
    patches = tuple(_parse_patch(k, p) for k, p in enumerate(patches))
    if "nodes" in table:
        table["nodes"] = tuple(table["nodes"])
    spec = SheetSpec(**table, patches=patches)
    validate(spec)
    return spec


def _parse_patch(k, p):
    if not isinstance(p, dict):
        raise ValueError(f"[[sheet.patch]] #{k} = {p!r} is not allowed: it must be a table "
                         "{enzyme, i = [first, last], j = [first, last]}")
    missing = {"enzyme", "i", "j"} - set(p)
    if missing:
        raise ValueError(f"[[sheet.patch]] #{k}: missing {sorted(missing)} "
                         "(need enzyme, i = [first, last], j = [first, last])")
    unknown = set(p) - {"enzyme", "i", "j"}
    if unknown:
        raise ValueError(f"[[sheet.patch]] #{k}: unknown key(s) {sorted(unknown)}; allowed ['enzyme', 'i', 'j']")
    for ax in ("i", "j"):
        if not _int_pair(p[ax]):
            refuse(f"sheet.patch #{k}", ax, p[ax], "[first, last], two node indices (integers)")
    return Patch(p["enzyme"], tuple(p["i"]), tuple(p["j"]))


def validate(spec):
    n = spec.nodes
    if not _int_pair(n, 3):
        refuse("sheet", "nodes", n, "two integers >= 3")
    for name, unit in _POSITIVE:
        check_number("sheet", name, getattr(spec, name), lo=0, lo_open=True, unit=unit)
    # rho_s - rho0 of either sign: a lighter sheet rises and the Morse potential of the lid holds it
    check_number("sheet", "excess_density", spec.excess_density, unit="kg/m^3, rho_s - rho0")
    check_number("sheet", "node_radius", spec.node_radius, lo=0, unit="m; 0 switches the node slip off")
    if not (is_number(spec.coated_faces) and spec.coated_faces in (1, 2)):
        refuse("sheet", "coated_faces", spec.coated_faces, "1 or 2")
    check_number("sheet", "reaction_offset_dx", spec.reaction_offset_dx, lo=0, hi=2, unit="dx")
    check_bool("sheet", "shear_bonds", spec.shear_bonds)
    check_number("sheet", "wall_r0_dx", spec.wall_r0_dx, lo=0, lo_open=True, optional=True,
                 unit="dx, the node-wall Morse r0; omit it for r0_dx")
    if spec.buoyancy not in BUOYANCIES:
        refuse("sheet", "buoyancy", spec.buoyancy, "one of " + ", ".join(BUOYANCIES))
    known = ", ".join(chemistry.ENZYMES)
    for name, r in spec.rates.items():
        if name not in chemistry.ENZYMES:
            raise KeyError(f"[sheet.rates] unknown enzyme {name!r} is not allowed: it must be one of {known}")
        check_number("sheet.rates", name, r, lo=0, unit="mol m^-2 s^-1")
    for k, p in enumerate(spec.patches):
        if not (isinstance(p.enzyme, str) and p.enzyme in chemistry.ENZYMES):
            raise KeyError(f"[[sheet.patch]] #{k}: unknown enzyme {p.enzyme!r} is not allowed: "
                           f"it must be one of {known}")
        if p.enzyme not in spec.rates:
            raise ValueError(f"[[sheet.patch]] #{k}: enzyme {p.enzyme!r} has no rate in [sheet.rates]")
        for ax, rng, m in (("i", p.i, n[0]), ("j", p.j, n[1])):
            if len(rng) != 2 or not (0 <= rng[0] <= rng[1] <= m - 1):
                raise ValueError(f"[[sheet.patch]] #{k} ({p.enzyme}): {ax} = {list(rng)} outside the sheet; "
                                 f"need 0 <= first <= last <= {m - 1}")


def enzyme_map(spec):
    """Enzyme name ('' for none) per node; later patches override earlier ones."""
    n_i, n_j = spec.nodes
    out = np.full((n_i, n_j), "", dtype=object)
    for p in spec.patches:
        out[p.i[0]:p.i[1] + 1, p.j[0]:p.j[1] + 1] = p.enzyme
    return out.ravel()


@dataclass(frozen=True)
class SheetLattice:
    """The sheet's numbers in lattice units (length dx, time dt, mass rho0 dx^3)."""

    b0: float
    r0: float              # node-node Morse r0
    r0_wall: float         # node-wall Morse r0: the rest height on the floor
    kappa_s: float
    kappa_b: float
    epsilon: float
    omega: float
    weight: float          # V (rho_s - rho0) g per node
    volume: float          # V per node (dx^3), for the displaced buoyancy
    origin: tuple          # position of node (0, 0)
    node_radius: float     # a / dx (0: no slip)
    area_per_node: float   # coated area per node, m^2 (chemistry stays in SI)
    to_conc: float         # mol/s at a node -> mol/m^3 per step in one cell: dt / dx^3

    def as_dict(self):
        return asdict(self)


def to_lattice(spec, units, shape, periodic=(False, False, False)):
    """Convert to lattice units for a box of `shape` cells; refuses a sheet that does not fit.  Along a
    periodic axis the sheet may cross the seam but not overlap itself: n nodes x spacing <= the period
    (its two edges there face each other across the seam, not bonded).  A sheet that spans the period
    exactly (n x spacing = the period) closes on itself: its extent along that axis, which sets its area
    (the enzyme per node, the weight per node), is the period, n x spacing, and not (n - 1) x spacing."""
    dx, dt, rho0 = units.dx, units.dt, units.rho0
    force = dt ** 2 / (rho0 * dx ** 4)       # N -> lattice force
    n_i, n_j = spec.nodes
    b0 = spec.spacing_dx
    r0 = spec.r0_dx
    r0w = wall_r0(spec)
    closed = [bool(periodic[q]) and abs(n * b0 - shape[q]) < 1e-9 for q, n in enumerate((n_i, n_j))]
    L = tuple((n if c else n - 1) * b0 * dx for n, c in zip((n_i, n_j), closed))
    area = L[0] * L[1]
    V = area * spec.thickness / (n_i * n_j)
    cx, cy = (spec.centre_xy if spec.centre_xy is not None else (0.5 * shape[0] * dx, 0.5 * shape[1] * dx))
    origin = (cx / dx - 0.5 * (n_i - 1) * b0, cy / dx - 0.5 * (n_j - 1) * b0, spec.initial_height_r0 * r0w)
    if any(periodic) and spec.reaction_offset_dx != 0.0:
        raise ValueError(f"[sheet] reaction_offset_dx = {spec.reaction_offset_dx} is not allowed with a periodic "
                         f"axis: it must be 0 (the face points are clipped into the box)")
    for q, (ax, o, ext, m) in enumerate((("x", origin[0], (n_i - 1) * b0, shape[0]),
                                         ("y", origin[1], (n_j - 1) * b0, shape[1]))):
        if periodic[q]:
            if ext + b0 > m * (1 + 1e-12):
                raise ValueError(f"[sheet] {spec.nodes[q]} nodes x spacing {b0:g} dx = {ext + b0:.4g} dx is "
                                 f"wider than the periodic {ax} axis ({m} cells): allowed <= {m}")
            continue
        if o <= 0 or o + ext >= m:
            raise ValueError(f"[sheet] the sheet spans {ax} = {o:.3g} .. {o + ext:.3g} dx, outside the box "
                             f"(0, {m}); make it smaller or move centre_xy")
    if origin[2] >= shape[2]:
        raise ValueError(f"[sheet] initial height {origin[2]:.3g} dx is outside the box height {shape[2]}")
    return SheetLattice(
        b0=b0, r0=r0, r0_wall=r0w,
        kappa_s=spec.kappa_s * force,
        kappa_b=spec.kappa_b * force / dx ** 2,
        epsilon=spec.epsilon * force / dx,
        omega=spec.omega * dx,
        weight=V * spec.excess_density * G * force,
        volume=V / dx ** 3,
        origin=origin,
        node_radius=spec.node_radius / dx,
        area_per_node=spec.coated_faces * area / (n_i * n_j),
        to_conc=dt / dx ** 3,
    )

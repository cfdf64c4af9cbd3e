"""Plate scenes: TOML files with ``kind = "plate"`` that configure one run of the 2D model.

    kind = "plate"
    name = "fig2b-2d"
    layout = "fig2b"            # a 3D scene (fullsim/scenes): its box, sheet and patches, read as 2D
    enzyme = "CAT"              # the enzyme whose reaction the model carries (default: the one whose
                                # substrate the 3D scene fills the chamber with)
    n = 64                      # cells per chamber length (the grid is fitted to the sheet)
    t_end = 0.012
    outputs = [0.004, 0.008, 0.012]
    # with inputs = "3d" the times may be given in minutes instead: t_end_minutes, outputs_minutes
    [model]                     # dimensionless numbers (lubrication.plate.PlateModel), and instead of
                                # a layout: width, sheet = [x0, x1, y0, y1], patches, masks = [[...], ...]
    [solver]                    # lubrication.options.SolverOptions (method "ida", linsolver "gmres")

A 3D layout is read in the units the 3D scenes use: the chamber length L is the box's nx dx, its
width ny / nx; the sheet spans (n - 1) b0 about its centre; node k of n owns the share
[k, k + 1] / n of the sheet's side (the 3D scenes' "12 of 16 nodes = 75 %").  Patches are painted in
their order: those of the model's enzyme become ``patches``, any other painted over them ``masks``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from .options import SolverOptions
from .plate import PlateModel, Rect
from .scene_common import SceneRuns

__all__ = ["PlateScene", "layout_from_3d", "plate_scene_from_config"]

TOP_KEYS = {"kind", "name", "description", "layout", "enzyme", "inputs", "time_scale", "n", "t_end", "outputs", "model",
            "solver", "t_end_minutes", "outputs_minutes"}
INPUTS = ("numbers", "3d")   # the [model] numbers as given, or converted from the layout's 3D scene
MODEL_KEYS = {f.name for f in fields(PlateModel)}
# inputs = "3d": the floor the 3D sheet rests on at h0 (wall_r0_dx), its repulsion from just below h~ = 1;
# tuned: the 3D sheet's weight presses it in by 0.2 % of h0 (docs/results/2026-12-22-twin.md)
CONTACT_3D = {"contact_strength": 1e-3, "contact_range": 0.95}
NUMBER_KEYS = ("Ra", "B", "D", "Q", "h0_over_H", "cini_over_C0", "KM_over_C0", "width", "sheet_buoyancy_over_C0",
               "contact_strength", "contact_range", "contact_width", "sheet_weight")


@dataclass(frozen=True)
class PlateScene(SceneRuns):
    name: str
    description: str
    n: int
    times: tuple[float, ...]
    solver: SolverOptions
    runs: tuple[tuple[str, PlateModel], ...]
    config: dict = field(default_factory=dict)
    flow: bool = False

    @property
    def n_chamber(self) -> int:
        """Cells per chamber length (the 1D scenes' name for it)."""
        return self.n

    @property
    def physical(self):
        """The physical inputs behind the numbers: the layout's 3D scene's (inputs = "3d"), else the Methods'
        list (Table 4's numbers, which the plate scenes run by default)."""
        from .params import PhysicalParameters
        return PhysicalParameters(**self.config.get("physical_from_3d", {}))


def _sheet_geometry(scene: str) -> dict:
    """The 3D sheet in the plate's units: the chamber's width, the sheet's Rect, its corner, side and nodes."""
    from fullsim.scene import load_scene

    cfg = load_scene(scene)
    nx, ny, _ = cfg["domain"]["shape"]
    dx = float(cfg["domain"]["dx"])
    sh = cfg["sheet"]
    n_i, n_j = sh["nodes"]
    b0 = float(sh.get("spacing_dx", 1.5))
    centre = sh.get("centre_xy") or (0.5 * nx * dx, 0.5 * ny * dx)
    side = ((n_i - 1) * b0 / nx, (n_j - 1) * b0 / nx)           # in L = nx dx
    x0, y0 = centre[0] / (nx * dx) - 0.5 * side[0], centre[1] / (nx * dx) - 0.5 * side[1]
    return dict(width=ny / nx, sheet=Rect(x0, x0 + side[0], y0, y0 + side[1]), x0=x0, y0=y0, side=side,
                nodes=(n_i, n_j), cfg=cfg)


def layout_from_3d(scene: str, enzyme: str | None = None) -> dict:
    """width, sheet, patches and masks (PlateModel keywords) of a 3D scene's sheet, and the enzyme."""
    from fullsim import chemistry

    g = _sheet_geometry(scene)
    cfg, (x0, y0), side, (n_i, n_j) = g["cfg"], (g["x0"], g["y0"]), g["side"], g["nodes"]
    sh = cfg["sheet"]
    patches = sh.get("patch", sh.get("patches", []))
    if enzyme is None:
        filled = {s for s, v in cfg.get("species", {}).items() if float(v.get("C_init", 0.0)) > 0}
        candidates = sorted({p["enzyme"] for p in patches
                             if chemistry.ALIASES.get(chemistry.enzyme(p["enzyme"]).substrate,
                                                      chemistry.enzyme(p["enzyme"]).substrate) in filled
                             or chemistry.enzyme(p["enzyme"]).substrate in filled})
        if len(candidates) != 1:
            raise ValueError(f"layout = {scene!r}: the sheet's enzymes that act on the chamber's reactants are "
                             f"{candidates}; name one with enzyme = ...")
        enzyme = candidates[0]

    def rect(p):
        (i0, i1), (j0, j1) = p["i"], p["j"]
        return Rect(x0 + side[0] * i0 / n_i, x0 + side[0] * (i1 + 1) / n_i,
                    y0 + side[1] * j0 / n_j, y0 + side[1] * (j1 + 1) / n_j)

    act, masks = [], []
    for p in patches:
        r = rect(p)
        overlaps = lambda a, b: a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1   # noqa: E731
        if p["enzyme"] == enzyme:
            if any(overlaps(r, m) for m in masks):
                raise ValueError(f"layout = {scene!r}: a {enzyme} patch is painted over another enzyme's; "
                                 f"write the plate's patches and masks by hand")
            act.append(r)
        elif any(overlaps(r, a) for a in act):
            masks.append(r)
    if not act:
        raise ValueError(f"layout = {scene!r} has no {enzyme} patch")
    return dict(width=g["width"], sheet=g["sheet"], patches=tuple(act), masks=tuple(masks), enzyme=enzyme)


def active_reactions(scene: str) -> tuple[list, list, list]:
    """The 3D scene's solutes and enzymes that act, as fullsim builds them (fullsim.scene._needed_species):
    (species names, the listed first and then the products of acting enzymes; sheet enzymes [(enzyme, r_m)]
    with a rate > 0; wall enzymes [(face, enzyme, r_max)]), an enzyme acting when its substrate is present."""
    from fullsim.scene import _needed_species, _sections, load_scene

    cfg = load_scene(scene)
    for sec in _sections(cfg):
        if sec.prepare:
            sec.prepare(cfg)        # declares the sheet's reactions, whose products are species
    names, acting = _needed_species(cfg)
    sheet = [(e, float(r)) for e, r in cfg.get("sheet", {}).get("rates", {}).items() if float(r) > 0 and e in acting]
    walls = [(f, w["enzyme"], float(w["r_max"])) for f, w in cfg.get("walls", {}).items()
             if w.get("enzyme") in acting]
    return names, sheet, walls


def several_species_from_3d(scene: str, time_scale: str = "Ra"):
    """(PlateModel keywords, PhysicalParameters) of a 3D scene with several acting enzymes or wall enzymes:
    every solute as a PlateSpecies (its D and beta where the scene sets them, else Table 1's; weight beta over
    the reference's), every acting enzyme as a PlateReaction (a sheet enzyme on its patches at Q = tau 2 r_m /
    (H C0), a wall enzyme on its wall at tau r_max / (C0 L)), K_M from Table 2.  The reference, whose numbers
    make Ra, C0 and tau, is lubrication.params.from_3d_scene's enzyme (the largest sheet rate, else the
    walls')."""
    from fullsim import chemistry
    from fullsim.scene import load_scene

    from .params import from_3d_scene
    from .plate import PlateReaction, PlateSpecies

    names, sheet, walls = active_reactions(scene)
    phys, _ = from_3d_scene(scene)
    tau, C0, L, H = phys.time_scale(time_scale), phys.concentration_scale, phys.L, phys.H
    cfg = load_scene(scene)
    listed = {chemistry.ALIASES.get(k, k): v for k, v in cfg.get("species", {}).items()}
    index = {n: k for k, n in enumerate(names)}
    species = []
    for n in names:
        v, ch = listed.get(n, {}), chemistry.chemical(n)
        D = float(v["D"]) if v.get("D") is not None else ch.diffusivity
        beta = float(v["beta"]) if v.get("beta") is not None else ch.beta_si
        species.append(PlateSpecies(n, D=tau * D / L**2, weight=beta / phys.beta,
                                    cini_over_C0=float(v.get("C_init", 0.0)) / C0))
    geometry = None
    reactions = []
    for e, r_m in sheet:
        lay = layout_from_3d(scene, e)
        geometry = geometry or {k: lay[k] for k in ("width", "sheet")}
        enz = chemistry.enzyme(e)
        reactions.append(PlateReaction(index[enz.substrate], Q=tau * 2 * r_m / (H * C0), KM_over_C0=enz.K_M_si / C0,
                                       products=tuple((index[p], y) for p, y in enz.product_yield().items()
                                                      if p in index),
                                       patches=lay["patches"], masks=lay["masks"], name=e))
    for face, e, r_max in walls:
        if face not in ("x_lo", "x_hi", "y_lo", "y_hi"):
            raise ValueError(f"layout = {scene!r}: the plate carries enzymes on the side walls only, not on {face}")
        enz = chemistry.enzyme(e)
        reactions.append(PlateReaction(index[enz.substrate], Q=tau * r_max / (C0 * L), KM_over_C0=enz.K_M_si / C0,
                                       products=tuple((index[p], y) for p, y in enz.product_yield().items()
                                                      if p in index),
                                       walls=(face,), name=f"{e} on {face}"))
    if geometry is None:
        geometry = {k: v for k, v in _sheet_geometry(scene).items() if k in ("width", "sheet")}
    return dict(species=tuple(species), reactions=tuple(reactions), **geometry), phys


def _number(name, v, lo=None, integer=False):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float)) and not isinstance(v, bool)
    if not ok or not math.isfinite(v) or (lo is not None and v < lo):
        kind = "an integer" if integer else "a finite number"
        raise ValueError(f"{name} = {v!r} is not allowed: it must be {kind}" + (f" >= {lo}" if lo is not None else ""))


def _rects(name, v):
    if not isinstance(v, (list, tuple)):
        raise ValueError(f"model.{name} = {v!r} is not allowed: give a list of [x0, x1, y0, y1]")
    out = []
    for r in v:
        if not (isinstance(r, (list, tuple)) and len(r) == 4):
            raise ValueError(f"model.{name} entry {r!r} is not allowed: each is [x0, x1, y0, y1] (units of L)")
        out.append(Rect(*(float(a) for a in r)))
    return tuple(out)


def apply_override(cfg: dict, key: str, value) -> None:
    """One --set KEY=VALUE: a top key, section.key (model, solver), or a bare model or solver key."""
    solver_keys = {f.name for f in fields(SolverOptions)}
    if "." in key:
        sec, sub = key.split(".", 1)
        if sec not in ("model", "solver"):
            raise ValueError(f"unknown plate scene key {key!r}: sections are model, solver")
        cfg.setdefault(sec, {})[sub] = value
    elif key in TOP_KEYS - {"model", "solver", "kind"}:
        cfg[key] = value
    elif key in MODEL_KEYS:
        cfg.setdefault("model", {})[key] = value
    elif key in solver_keys:
        cfg.setdefault("solver", {})[key] = value
    else:
        raise ValueError(f"unknown plate scene key {key!r}; allowed: "
                         f"{sorted((TOP_KEYS - {'model', 'solver', 'kind'}) | MODEL_KEYS | solver_keys)}")


def plate_scene_from_config(cfg: dict) -> PlateScene:
    unknown = set(cfg) - TOP_KEYS
    if unknown:
        raise ValueError(f"unknown key(s) {sorted(unknown)} in the plate scene; allowed: {sorted(TOP_KEYS)}")
    model_cfg = dict(cfg.get("model", {}))
    bad = set(model_cfg) - MODEL_KEYS
    if bad:
        raise ValueError(f"unknown key(s) {sorted(bad)} in model; allowed: {sorted(MODEL_KEYS)}")
    solver_cfg = {"method": "ida", "linsolver": "gmres", **cfg.get("solver", {})}
    solver = SolverOptions.from_dict(solver_cfg)
    n = cfg.get("n", 64)
    _number("n", n, 8, integer=True)
    kw = {}
    enzyme = cfg.get("enzyme")
    inputs = cfg.get("inputs", "numbers")
    if inputs not in INPUTS:
        raise ValueError(f"inputs = {inputs!r} is not allowed: it must be one of {INPUTS}")
    minutes = "t_end_minutes" in cfg or "outputs_minutes" in cfg
    if minutes and inputs != "3d":
        raise ValueError('t_end_minutes and outputs_minutes need inputs = "3d" (the 3D scene\'s physical time '
                         'scale); give t_end and outputs in t~ otherwise')
    if minutes and ("t_end" in cfg or "outputs" in cfg):
        raise ValueError("give the times either in t~ (t_end, outputs) or in minutes (t_end_minutes, "
                         "outputs_minutes), not both")
    t_key, o_key = ("t_end_minutes", "outputs_minutes") if minutes else ("t_end", "outputs")
    t_end = cfg.get(t_key)
    _number(t_key, t_end)
    if t_end <= 0:
        raise ValueError(f"{t_key} = {t_end} is not allowed: the final time must be after the start t = 0")
    outs = cfg.get(o_key, [t_end])
    for t in outs:
        _number(f"{o_key} entry", t)
    times = tuple(sorted({float(t) for t in outs if 0 < t < t_end} | {float(t_end)}))
    if inputs == "3d" and "layout" not in cfg:
        raise ValueError('inputs = "3d" needs layout = SCENE: the 3D scene whose box, sheet, rates and species '
                         'give the numbers')
    given = sorted(k for k in NUMBER_KEYS if k in model_cfg and k not in ("width", "sheet_buoyancy_over_C0",
               "contact_strength", "contact_range", "contact_width", "sheet_weight"))
    if inputs == "3d" and given:
        raise ValueError(f'inputs = "3d" takes the dimensionless numbers from the 3D scene {cfg["layout"]!r}; the '
                         f'scene also gives model.{given}: remove them, or use inputs = "numbers"')
    from .params import TIME_SCALES
    ts = cfg.get("time_scale", "Ra")
    if ts not in TIME_SCALES:
        raise ValueError(f"time_scale = {ts!r} is not allowed: it must be one of {TIME_SCALES}")
    several = None
    if "layout" in cfg:
        if inputs == "3d" and enzyme is None:   # several acting enzymes, or the walls': every solute and enzyme
            _, on_sheet, on_walls = active_reactions(cfg["layout"])
            if len(on_sheet) + len(on_walls) != 1 or on_walls:
                several, phys_several = several_species_from_3d(cfg["layout"], ts)
                kw.update(several, patches=())
        if several is None:
            lay = layout_from_3d(cfg["layout"], enzyme)
            enzyme = lay.pop("enzyme")
            kw.update(lay)
    extra = {}
    if inputs == "3d":   # the one conversion the 1D uses too (lubrication params --from-3d)
        from dataclasses import asdict

        from .params import from_3d_scene
        phys = phys_several if several is not None else from_3d_scene(cfg["layout"], (), enzyme)[0]
        numbers = phys.numbers(ts)
        numbers.pop("tau")
        kw.update(numbers)
        # the 3D sheet's weight: excess_density heavier than the solution, as a (negative) buoyancy over C0
        from fullsim.scene import load_scene as load_3d
        from fullsim.sheet.section import OUTPUT_KEYS
        from fullsim.sheet.spec import G as gravity
        from fullsim.sheet.spec import parse_sheet
        sheet = parse_sheet({k: v for k, v in load_3d(cfg["layout"])["sheet"].items() if k not in OUTPUT_KEYS})
        excess = float(sheet.excess_density)
        kw["sheet_buoyancy_over_C0"] = -excess / (phys.rho * phys.beta * phys.concentration_scale)
        # and its weight per area, excess g thickness, as a normal load over the pressure scale 12 mu L^2 / (tau h0^2)
        p_scale = 12 * phys.mu * phys.L**2 / (phys.time_scale(ts) * phys.h0**2)
        kw["sheet_weight"] = excess * gravity * sheet.thickness / p_scale
        kw.update(contact_strength=CONTACT_3D["contact_strength"], contact_range=CONTACT_3D["contact_range"])
        extra["physical_from_3d"] = asdict(phys)
        if minutes:   # on the run's time scale tau
            times = tuple(t * 60.0 / phys.time_scale(ts) for t in times)
    for k in NUMBER_KEYS:
        if k in model_cfg:
            _number(f"model.{k}", model_cfg[k])
            kw[k] = float(model_cfg[k])
    if "sheet" in model_cfg:
        kw["sheet"] = _rects("sheet", [model_cfg["sheet"]])[0]
    for k in ("patches", "masks"):
        if k in model_cfg:
            kw[k] = _rects(k, model_cfg[k])
    if "chamber" in model_cfg:   # PlateModel names the allowed values
        kw["chamber"] = model_cfg["chamber"]
    if "bending" in model_cfg:   # "plate" (the paper's eqn (11)) or "network" (the 3D sheet's rows and columns)
        kw["bending"] = model_cfg["bending"]
    model = PlateModel(**kw)
    return PlateScene(name=str(cfg.get("name", "plate")), description=str(cfg.get("description", "")), n=n,
                      times=times, solver=solver, runs=(("run", model),),
                      config={**cfg, **extra, **({"enzyme": enzyme} if enzyme else {})})

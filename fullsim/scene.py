"""Scene files (TOML, SI units) -> a built Simulation, plus the run loop.

A scene is a set of tables. Each table is handled by a `Section`:
  keys        allowed keys and defaults (REQUIRED marks a key without default);
              unknown keys are rejected before anything is built;
  named       True for tables of named subtables ([species.H2O2], [walls.x_lo]);
  prepare     prepare(cfg) may edit the resolved config before the build
              (e.g. derive fluid values, declare species or reactions);
  attach      attach(sim, table, ctx) after the build: add couplers to sim and trackers
              (chemomorph.trackers) to ctx.trackers; a tracker's finish() returns what it
              adds to meta.json.
setup_run builds, attaches and resumes (every tool that steps a scene calls it); run adds
the progress bar and the wall-clock limit, steps, and writes meta.json and checkpoint.npz.
Built-in tables: scene, domain, fluid, species, walls, output, cavity.
Extension point: a table [NAME] that is not built in is looked up as the
attribute SCENE_SECTION of the module fullsim.NAME (e.g. [sheet] ->
fullsim.sheet.SCENE_SECTION). Nothing is registered at import time.
"""
import importlib
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from chemomorph.config import dumps, parse_assignment
from chemomorph.io import savez_atomic, write_text_atomic
from chemomorph.trackers import (
    ProgressTracker,
    StopFileTracker,
    StopRun,
    Tracker,
    WallClockTracker,
    finish_all,
    start_all,
)

from . import checkpoint, chemistry
from . import units as U
from .adr import FACES
from .engine import BUOYANCY_REFERENCES, Simulation, SpeciesSpec, WallReaction
from .lbm import COLLISIONS, PRECISIONS
from .sections import REQUIRED, RunContext, Section
from .units import SetupError, Units

SCENE_DIR = Path(__file__).with_name("scenes")


# ---------------------------------------------------------------- built-in tables
SCENE_KEYS = {"name": "", "description": "", "steps": None, "duration": None, "threads": 1, "progress": True}
DOMAIN_KEYS = {"shape": REQUIRED, "dx": REQUIRED, "dt": REQUIRED, "periodic": [False, False, False],
               "species_every": 1}
FLUID_KEYS = {"nu": 1e-6, "rho0": 1000.0, "collision": "bgk", "magic": 3.0 / 16.0, "precision": "double",
              "gravity": 9.81, "u_char": 1e-5, "force": [0.0, 0.0, 0.0], "check_every": 500,
              "buoyancy_reference": "fixed"}
SPECIES_KEYS = {"D": None, "beta": None, "C_init": 0.0, "C_ref": None, "advection": "central", "fixed": {}}
WALL_KEYS = {"enzyme": REQUIRED, "r_max": REQUIRED, "K_M": None, "kinetics": "michaelis-menten"}
OUTPUT_KEYS = {"fields": [], "every": 0}
OUTPUT_FIELDS = ("rho", "u", "conc")
WALL_KINETICS = ("michaelis-menten", "first-order")


def builtin_sections():
    from . import cavity  # local import: keeps the scene module free of scene-specific code
    return {
        "scene": Section("scene", SCENE_KEYS),
        "domain": Section("domain", DOMAIN_KEYS),
        "fluid": Section("fluid", FLUID_KEYS),
        "species": Section("species", SPECIES_KEYS, named=True),
        "walls": Section("walls", WALL_KEYS, named=True),
        "output": Section("output", OUTPUT_KEYS, attach=_attach_output),
        "cavity": cavity.SCENE_SECTION,
    }


def section_for(name, builtins):
    if name in builtins:
        return builtins[name]
    try:
        mod = importlib.import_module(f"fullsim.{name}")
    except ModuleNotFoundError:
        mod = None
    sec = getattr(mod, "SCENE_SECTION", None)
    if sec is None:
        raise SetupError(f"unknown scene table [{name}]; known: {sorted(builtins)} "
                         f"(or a module fullsim.{name} with SCENE_SECTION)")
    return sec


# ---------------------------------------------------------------- loading
def resolve_path(scene):
    p = Path(scene)
    if p.suffix == ".toml" and p.exists():
        return p
    q = SCENE_DIR / f"{scene}.toml"
    if q.exists():
        return q
    known = sorted(s.stem for s in SCENE_DIR.glob("*.toml"))
    raise SetupError(f"scene {scene!r} is neither a .toml file nor a built-in scene; built-ins: {known}")


def key_parts(key):
    """A dotted --set key as TOML reads it: 'species."(NH2)2CO".C_init' -> ['species', '(NH2)2CO', 'C_init']."""
    try:
        d = tomllib.loads(f"{key} = 0")
    except tomllib.TOMLDecodeError:
        raise SetupError(f"--set {key}: not a TOML key (quote a name with dots or brackets: "
                         f'species."(NH2)2CO".C_init)') from None
    parts = []
    while isinstance(d, dict):
        (k, d), = d.items()
        parts.append(k)
    return parts


def apply_sets(cfg, sets):
    """--set KEY=VALUE: KEY is table.key (table.sub.key for named tables) or a bare key found in one table."""
    for item in sets or ():
        try:
            key, value = parse_assignment(item)
        except ValueError as e:
            raise SetupError(str(e)) from None
        parts = key_parts(key)
        if len(parts) == 1:
            owners = [t for t, tab in cfg.items() if isinstance(tab, dict) and parts[0] in tab]
            if len(owners) != 1:
                raise SetupError(f"--set {key}: bare key found in tables {owners}; write TABLE.{key}")
            parts = [owners[0], parts[0]]
        d = cfg
        for k, p in enumerate(parts[:-1]):
            d = d.setdefault(p, {})
            if not isinstance(d, dict):
                raise SetupError(f"--set {key}: {'.'.join(parts[:k + 1])} is a value, not a table")
        d[parts[-1]] = value
    return cfg


def load_scene(scene, sets=()):
    """Read a scene (built-in name or path), apply --set overrides, validate, fill defaults."""
    path = resolve_path(scene)
    try:
        with open(path, "rb") as fh:
            cfg = tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:   # its message carries the line and column
        raise SetupError(f"scene file {path} is not valid TOML: {e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SetupError(f"scene file {path} cannot be read: {e}") from None
    cfg.setdefault("scene", {}).setdefault("name", path.stem)
    apply_sets(cfg, sets)
    return validate(cfg)


def _fill(table, keys, where):
    if not isinstance(table, dict):
        raise SetupError(f"[{where}] must be a table")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise SetupError(f"[{where}]: unknown keys {unknown}; allowed {sorted(keys)}")
    out = {}
    for k, default in keys.items():
        if k in table:
            out[k] = table[k]
        elif default is REQUIRED:
            raise SetupError(f"[{where}]: missing required key {k!r}")
        else:
            out[k] = default
    return out


def validate(cfg):
    builtins = builtin_sections()
    out = {}
    for name in ("scene", "domain", "fluid"):
        cfg.setdefault(name, {})
    for name, table in cfg.items():
        sec = section_for(name, builtins)
        if sec.named:
            if not isinstance(table, dict):
                raise SetupError(f"[{name}] must be a table of named tables ([{name}.NAME])")
            out[name] = {sub: _fill(t, sec.keys, f"{name}.{sub}") for sub, t in table.items()}
        else:
            out[name] = _fill(table, sec.keys, name)
    _check_values(out)
    return out


def _integers(lo):
    return lambda v: U.is_number(v) and np.isfinite(v) and float(v).is_integer() and v >= lo


def _finite(v):
    return U.is_number(v) and np.isfinite(v)


def _check_values(cfg):
    """Types and ranges of the built-in tables, so that a bad value is refused with its key and range
    before anything is built.  Stability and accuracy limits follow in build_simulation."""
    num, choice = U.check_number, U.check_choice
    sc = cfg["scene"]
    for k in ("name", "description"):
        if not isinstance(sc[k], str):
            U.refuse("scene", k, sc[k], "a string")
    num("scene", "steps", sc["steps"], lo=0, integer=True, optional=True)
    num("scene", "duration", sc["duration"], lo=0, unit="s", optional=True)
    num("scene", "threads", sc["threads"], lo=1, integer=True)
    U.check_bool("scene", "progress", sc["progress"])
    d = cfg["domain"]
    U.check_list("domain", "shape", d["shape"], 3, "integers >= 2", _integers(2))
    num("domain", "dx", d["dx"], lo=0, lo_open=True, unit="m")
    num("domain", "dt", d["dt"], lo=0, lo_open=True, unit="s")
    U.check_list("domain", "periodic", d["periodic"], 3, "booleans", lambda v: isinstance(v, bool))
    num("domain", "species_every", d["species_every"], lo=1, integer=True,
        unit="fluid steps per species update (1: every step)")
    f = cfg["fluid"]
    num("fluid", "nu", f["nu"], lo=0, lo_open=True, unit="m^2/s")
    num("fluid", "rho0", f["rho0"], lo=0, lo_open=True, unit="kg/m^3")
    choice("fluid", "collision", f["collision"], COLLISIONS)
    num("fluid", "magic", f["magic"], lo=0, lo_open=True)
    choice("fluid", "precision", f["precision"], tuple(PRECISIONS))
    num("fluid", "gravity", f["gravity"], lo=0, unit="m/s^2, along -z; 0 switches buoyancy off")
    num("fluid", "u_char", f["u_char"], lo=0, unit="m/s")
    U.check_list("fluid", "force", f["force"], 3, "finite numbers (N/m^3)", _finite)
    num("fluid", "check_every", f["check_every"], lo=0, integer=True, unit="steps; 0 switches the checks off")
    choice("fluid", "buoyancy_reference", f["buoyancy_reference"], BUOYANCY_REFERENCES)
    for n, t in cfg.get("species", {}).items():
        w = f"species.{n}"
        num(w, "D", t["D"], lo=0, unit="m^2/s", optional=True)
        num(w, "beta", t["beta"], unit="m^3/mol", optional=True)   # < 0: the solute lightens the fluid
        num(w, "C_init", t["C_init"], lo=0, unit="mol/m^3")
        num(w, "C_ref", t["C_ref"], lo=0, unit="mol/m^3", optional=True)
        choice(w, "advection", t["advection"], U.ADVECTIONS)
        if not isinstance(t["fixed"], dict):
            U.refuse(w, "fixed", t["fixed"], "a table {face = mol/m^3} with faces " + ", ".join(FACES))
        for face, v in t["fixed"].items():
            if face not in FACES:
                U.refuse(w, "fixed", t["fixed"], "a table {face = mol/m^3} with faces " + ", ".join(FACES))
            num(w, f"fixed.{face}", v, lo=0, unit="mol/m^3")
    for face, t in cfg.get("walls", {}).items():
        w = f"walls.{face}"
        if face not in FACES:
            raise SetupError(f"[{w}] is not allowed: the wall must be one of " + ", ".join(FACES))
        choice(w, "enzyme", t["enzyme"], tuple(chemistry.ENZYMES))
        num(w, "r_max", t["r_max"], lo=0, unit="mol m^-2 s^-1")
        num(w, "K_M", t["K_M"], lo=0, lo_open=True, unit="mol/m^3", optional=True)
        choice(w, "kinetics", t["kinetics"], WALL_KINETICS)
    if "output" in cfg:
        o = cfg["output"]
        if not (isinstance(o["fields"], list) and all(v in OUTPUT_FIELDS for v in o["fields"])):
            U.refuse("output", "fields", o["fields"], "a list of names from " + ", ".join(OUTPUT_FIELDS))
        num("output", "every", o["every"], lo=0, integer=True, unit="steps; 0 writes the fields at the end only")


# ---------------------------------------------------------------- building
def declare_reaction(cfg, enzyme_name):
    """For sections with off-lattice reactions (the sheet): make substrate and products candidates."""
    cfg.setdefault("_reactions", []).append(enzyme_name)


def _needed_species(cfg):
    """Closure: species given an initial value or a fixed wall value, plus the products of every
    reaction whose substrate can be present. Explicitly listed species are always kept."""
    listed = cfg.get("species", {})
    present = {chemistry.ALIASES.get(n, n) for n in listed}
    enzymes = [w["enzyme"] for w in cfg.get("walls", {}).values()] + cfg.get("_reactions", [])
    active = set()
    changed = True
    while changed:
        changed = False
        for e in enzymes:
            enz = chemistry.enzyme(e)
            if enz.substrate in present and e not in active:
                active.add(e)
                for p, _ in enz.products:
                    present.add(p)
                changed = True
    order = [chemistry.ALIASES.get(n, n) for n in listed] + sorted(present - set(listed))
    return list(dict.fromkeys(order)), active


def build_units(cfg):
    d, f = cfg["domain"], cfg["fluid"]
    return Units(dx=float(d["dx"]), dt=float(d["dt"]), rho0=float(f["rho0"]))


def build_simulation(cfg):
    """Validated config -> Simulation; every stability / accuracy check runs here, before any step."""
    for sec in _sections(cfg):
        if sec.prepare:
            sec.prepare(cfg)
    d, f = cfg["domain"], cfg["fluid"]
    shape = tuple(int(n) for n in d["shape"])
    if len(shape) != 3 or min(shape) < 2:
        raise SetupError(f"domain.shape = {d['shape']}; need three integers >= 2")
    un = build_units(cfg)
    if un.dx <= 0 or un.dt <= 0:
        raise SetupError(f"domain.dx = {un.dx}, domain.dt = {un.dt}; both must be > 0")
    nu_lu = un.viscosity(float(f["nu"]))
    tau = U.tau_from_viscosity(nu_lu)
    U.check_tau(tau, f["collision"])
    u_char = un.velocity(float(f["u_char"]))
    U.check_mach(u_char, "characteristic velocity fluid.u_char")
    names, active = _needed_species(cfg)
    listed = {chemistry.ALIASES.get(n, n): t for n, t in cfg.get("species", {}).items()}
    specs = []
    for n in names:
        t = listed.get(n, dict(SPECIES_KEYS))
        chem = chemistry.CHEMICALS.get(n)
        D = t["D"] if t["D"] is not None else (chem.diffusivity if chem else None)
        beta = t["beta"] if t["beta"] is not None else (chem.beta_si if chem else None)
        if D is None or beta is None:
            raise SetupError(f"species {n!r}: give D (m^2/s) and beta (m^3/mol); not in the paper's Table 1")
        D_lu = un.diffusivity(float(D))
        U.check_species(n, D_lu, u_char, t["advection"], every=int(d["species_every"]))
        for face in t["fixed"]:
            if face not in FACES:
                raise SetupError(f"species {n!r}: fixed wall {face!r}; allowed {FACES}")
        C0 = float(t["C_init"])
        specs.append(SpeciesSpec(n, D_lu, float(beta), C0, float(t["C_ref"]) if t["C_ref"] is not None else C0,
                                 t["advection"], {k: float(v) for k, v in t["fixed"].items()}))
    reactions = []
    for face, w in cfg.get("walls", {}).items():
        if face not in FACES:
            raise SetupError(f"[walls.{face}]: unknown face; allowed {FACES}")
        if w["enzyme"] not in active:
            continue  # substrate never present: no wall kernel
        enz = chemistry.enzyme(w["enzyme"])
        U.check_choice(f"walls.{face}", "kinetics", w["kinetics"], WALL_KINETICS)
        K_M = float(w["K_M"]) if w["K_M"] is not None else enz.K_M_si
        reactions.append(WallReaction(face, enz.name, enz.substrate, enz.product_yield(),
                                      un.areal_rate(float(w["r_max"])), K_M, w["kinetics"] == "first-order"))
    sim = Simulation(shape, un, tau, collision=f["collision"], precision=f["precision"],
                     periodic=tuple(d["periodic"]), gravity_lu=un.acceleration(float(f["gravity"])),
                     external_force=[un.force_density(float(x)) for x in f["force"]], species=specs,
                     wall_reactions=reactions, magic=float(f["magic"]), check_every=int(f["check_every"]),
                     buoyancy_reference=f["buoyancy_reference"], species_every=int(d["species_every"]))
    if "conc" in cfg.get("output", {}).get("fields", ()) and sim.conc is None:
        # refused here, not only when the output is attached: the run has not made its directory yet
        raise SetupError("[output] fields = ['conc'] is not allowed: the scene has no species")
    sim.set_equilibrium()
    return sim


def _sections(cfg):
    b = builtin_sections()
    return [section_for(n, b) for n in cfg if not n.startswith("_")]


def lattice_summary(sim):
    s = {"shape": list(sim.shape), "tau": sim.tau, "omega_plus": sim.omega_plus, "omega_minus": sim.omega_minus,
         "collision": sim.collision, "precision": sim.precision, "gravity_lu": sim.gravity_lu,
         "species": {sp.name: {"D_lu": sp.D_lu, "beta": sp.beta, "C_init": sp.C_init} for sp in sim.species_specs},
         "wall_reactions": [{"face": w.face, "enzyme": w.enzyme, "r_max_lu": w.r_max_lu} for w in sim.wall_reactions]}
    return s


# ---------------------------------------------------------------- output section
class FieldWriter(Tracker):
    """[output]: the requested fields every `every` steps (fields_<step>.npz) and at the end (fields.npz)."""

    def __init__(self, fields, every, outdir):
        self.fields, self.outdir = list(fields), Path(outdir)
        self.interval = every if every > 0 else 0

    def _write(self, sim, name):
        savez_atomic(self.outdir / name, compressed=True, time_step=sim.time_step,
                     **{k: getattr(sim, k) for k in self.fields})

    def handle(self, sim, step):
        self._write(sim, f"fields_{step:09d}.npz")

    def finish(self, sim, step):
        self._write(sim, "fields.npz")
        return {"fields_file": "fields.npz"}


def _attach_output(sim, table, ctx):
    bad = sorted(set(table["fields"]) - set(OUTPUT_FIELDS))
    if bad:
        raise SetupError(f"[output] fields {bad} unknown; allowed {OUTPUT_FIELDS}")
    if "conc" in table["fields"] and sim.conc is None:
        raise SetupError("[output] asks for conc, but the scene has no species")
    if table["fields"] and ctx.outdir is not None:
        ctx.trackers.append(FieldWriter(table["fields"], int(table["every"]), ctx.outdir))


# ---------------------------------------------------------------- running
def total_steps(cfg, units):
    sc = cfg["scene"]
    if sc["steps"] is not None:
        n = int(sc["steps"])
    elif sc["duration"] is not None:
        n = int(math.ceil(float(sc["duration"]) / units.dt))
    else:
        raise SetupError("[scene]: give steps or duration (s)")
    if n < 0:
        raise SetupError(f"[scene] steps = {n}; must be >= 0")
    return n


PROGRESS_STRIDE = 1000   # steps between progress-bar updates and until-deadline checks
STOP_FILE = "STOP"       # a run stops (checkpointed, resumable) when OUTDIR/STOP appears


def steps_to_next_event(step, intervals, stride=None):
    """Steps from `step` to the next multiple of any tracker interval, at most the progress stride.

    The run loop advances by this many steps and then calls the trackers whose interval divides
    the step count, so every tracker runs at every multiple of its interval (an interval above
    the stride, e.g. 10 s of samples at a small dt, is reached in several strides).
    """
    stride = PROGRESS_STRIDE if stride is None else stride
    return min([stride] + [e - step % e for e in intervals if e > 0])


def set_threads(cfg):
    """numba's thread count from scene.threads (numba's own default, every core, makes two runs
    side by side fight over the cores)."""
    import numba
    numba.set_num_threads(max(1, min(int(cfg["scene"]["threads"]), numba.config.NUMBA_NUM_THREADS)))


def setup_run(cfg, outdir=None, resume=None):
    """The one way to set up a 3D run: build the simulation (every check runs here), set the
    thread count, attach every table's couplers and trackers, and load --resume's checkpoint
    (refused if another configuration made it). Writes nothing. Returns (sim, ctx)."""
    sim = build_simulation(cfg)
    set_threads(cfg)
    ctx = RunContext(Path(outdir) if outdir is not None else None, config=cfg)
    for name in cfg:
        if name.startswith("_"):
            continue
        sec = section_for(name, builtin_sections())
        if sec.attach:
            sec.attach(sim, cfg[name], ctx)
    if resume is not None:
        sim.load_state(checkpoint.load(resume, cfg))
    return sim, ctx


def advance(sim, trackers, n_total):
    """Step sim to n_total, calling each tracker's handle at every multiple of its interval.
    Returns why it stopped: 'steps', or the reason of a tracker's StopRun."""
    intervals = [int(tr.interval) for tr in trackers]
    while sim.time_step < n_total:
        sim.step(min(steps_to_next_event(sim.time_step, intervals), n_total - sim.time_step))
        try:
            for tr, e in zip(trackers, intervals):
                if e > 0 and sim.time_step % e == 0:
                    tr.handle(sim, sim.time_step)
        except StopRun as stop:
            return stop.reason
    return "steps"


def run(cfg, outdir=None, until_minutes=None, resume=None, progress=None):
    """Set up (setup_run), step to the scene's end or until a tracker stops the run (the
    wall-clock limit `until_minutes` is one), and write meta.json and checkpoint.npz into outdir."""
    t0 = time.perf_counter()
    code = code_info()   # the source as this run starts (an edit or commit during a long run is not it)
    sim, ctx = setup_run(cfg, outdir, resume)
    n_total = total_steps(cfg, sim.units)
    ctx.prior_wall_s = _prior_wall_seconds(Path(resume)) if resume is not None else 0.0
    ctx.t_start = t0
    if ctx.outdir is not None:
        ctx.outdir.mkdir(parents=True, exist_ok=True)
    t_build = time.perf_counter() - t0
    trackers = list(ctx.trackers)
    if cfg["scene"]["progress"] if progress is None else progress:
        trackers.append(ProgressTracker(n_total, PROGRESS_STRIDE, unit="step", postfix=lambda s, t: (
            f"sim {s.units.time_si(t) / 60.0:.2f} min")))
    if until_minutes is not None:
        trackers.append(WallClockTracker(until_minutes, PROGRESS_STRIDE))
    if ctx.outdir is not None:   # `touch OUTDIR/STOP` stops the run with its checkpoint
        trackers.append(StopFileTracker(ctx.outdir / STOP_FILE, PROGRESS_STRIDE))
    start_all(trackers, sim, sim.time_step)
    t1 = time.perf_counter()
    # the first step compiles / loads the cached kernels: timed apart
    if cfg["scene"]["progress"] if progress is None else progress:
        print("compiling the 3D step (the first run on a machine: about a minute; later runs load it from the "
              "cache) ...", file=sys.stderr, flush=True)
    stopped_by = advance(sim, trackers, min(n_total, sim.time_step + 1))
    t_first = time.perf_counter() - t1
    t2 = time.perf_counter()
    s_start = sim.time_step
    if stopped_by == "steps":
        stopped_by = advance(sim, trackers, n_total)
    t_run = time.perf_counter() - t2
    meta = {"scene": cfg["scene"]["name"], "config": {k: v for k, v in cfg.items() if not k.startswith("_")},
            "units": sim.units.as_dict(), "lattice": lattice_summary(sim), "time_step": sim.time_step,
            "time_s": sim.units.time_si(sim.time_step), "stopped_by": stopped_by,
            "timing": {"build_s": t_build, "first_step_s": t_first, "run_s": t_run,
                       "mlups": np.prod(sim.shape) * (sim.time_step - s_start) / max(t_run, 1e-12) / 1e6}}
    meta.update(finish_all(trackers, sim, sim.time_step))
    meta["code"] = code
    if ctx.outdir is not None:
        checkpoint.write(sim, ctx.outdir, cfg, wall_s=ctx.wall_s())
        meta["checkpoint"] = checkpoint.FILENAME
    # wall time of the whole run, over every --resume (the README's "wall" column)
    meta["timing"]["wall_total_s"] = ctx.wall_s()
    if ctx.outdir is not None:
        write_text_atomic(ctx.outdir / "meta.json", dumps(meta))
    return sim, meta


def code_info() -> dict:
    """What computed the run: package versions, the git commit of the checkout (with '-dirty' for
    uncommitted changes) and the SHA-256 of the fullsim package's source (fullsim._cache)."""
    from chemomorph.provenance import git_describe, versions

    from ._cache import PACKAGE, package_hash
    return {"versions": versions(("numpy", "numba", "scipy", "chemomorph")), "git": git_describe(PACKAGE),
            "fullsim_source_sha256": package_hash()}


def _prior_wall_seconds(resume_dir):
    """Wall seconds spent before this resume: stored in the checkpoint it resumes from (a run
    killed between checkpoints leaves no meta.json, and a meta.json may be older than the
    checkpoint); for checkpoints without it, from the earlier run's meta.json (0 if none)."""
    stored = checkpoint.wall_seconds(resume_dir)
    if stored is not None:
        return stored
    try:
        timing = json.loads((resume_dir / "meta.json").read_text())["timing"]
    except (OSError, KeyError, ValueError):
        return 0.0
    if "wall_total_s" in timing:
        return float(timing["wall_total_s"])
    return float(timing.get("build_s", 0.0) + timing.get("first_step_s", 0.0) + timing.get("run_s", 0.0))

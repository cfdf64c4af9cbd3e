"""ParaView output of a run directory: ``python -m fullsim export RUN --vtk`` writes RUN/vtk/.

Files (all in SI units; time step n is written with nine digits):

* ``fluid_NNNNNNNNN.vti``: vtkImageData of the fluid.  The grid's points are the lattice
  cell centres: cell (i, j, k) is the point at ((i + 0.5) dx, (j + 0.5) dx, (k + 0.5) dx),
  so the image has origin (dx/2, dx/2, dx/2), spacing (dx, dx, dx) and dimensions
  (nx, ny, nz), and the walls (at 0 and nx dx, ...) lie half a cell outside its bounds.
  Point data (not cell data) because ParaView's contour, stream-tracer and glyph filters
  work on point data directly.  Arrays: ``density`` (kg/m^3), ``velocity`` (3 components,
  m/s), and one array per species named as in the scene (mol/m^3).
* ``sheet_NNNNNNNNN.vtp``: vtkPolyData of the sheet.  Points: the n_i x n_j nodes in metres
  (node k = i n_j + j, the engine's numbering), polygons: the (n_i - 1)(n_j - 1) quads
  (i, j), (i+1, j), (i+1, j+1), (i, j+1), counter-clockwise seen from +z in the flat sheet.
  Point arrays: ``gaussian_curvature`` (1/m^2), ``mean_curvature`` (1/m, > 0 where the
  sheet bulges upward), ``height`` (m above the bottom wall), ``enzyme`` (integer code:
  0 no enzyme, k the k-th name of the field-data string array ``enzyme_names``), and
  ``stretching_energy``, ``bending_energy`` (J per node) where the snapshot has them.
  Diagnostics as in fullsim.sheet.diagnostics (edge values only indicative).
* ``run.pvd``: the time collection of both (part 0 fluid, part 1 sheet, time in seconds),
  which ParaView opens in one step; ``fluid.pvd`` and ``sheet.pvd`` hold each alone.
  Every dataset also carries the field-data array ``TimeValue`` (s).

Sources in RUN, matched by time step: the sheet snapshots ``snapshot_*.npz``
(SheetCoupler.snapshot(): node positions and per-node diagnostics, lattice units), the
fluid snapshots ``fluid_*.npz`` written beside them by :func:`write_fluid_snapshot`
(SI units), the ``[output]`` files ``fields*.npz`` (lattice units), and
``checkpoint.npz`` (the engine state: fluid, and the sheet's node positions, whose
diagnostics are then computed here).  A time with no fluid file gives only the sheet;
a time with no sheet only the fluid.  Lattice -> SI with fullsim.units.Units(dx, dt,
rho0) from RUN/meta.json, or, for a run that has not finished (no meta.json yet), from
the scene configuration saved in its checkpoint.npz; ``--scene NAME [--set KEY=VALUE ...]``
names the configuration when the run directory has neither.

Writer: VTK's own Python package ``vtk`` (9.x wheels on PyPI).  It writes the XML formats
with ParaView's own code (appended raw binary, zlib-compressed), and the same package
gives the real readers (vtkXMLImageDataReader, vtkXMLPolyDataReader) to test against.
pyevtk writes only through its own code and has no readers; meshio has no vtkImageData.
"""
import json
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from chemomorph.io import savez_atomic

from .units import SetupError, Units

SNAPSHOT_PREFIX, FLUID_PREFIX, SECTIONS_PREFIX = "snapshot_", "fluid_", "sections_"
_FIELDS_RE = re.compile(r"^fields(_\d+)?\.npz$")


# ---------------------------------------------------------------- writing during a run
def _beside(snapshot_path, prefix):
    p = Path(snapshot_path)
    if not p.name.startswith(SNAPSHOT_PREFIX):
        raise ValueError(f"{p.name}: a sheet snapshot is named {SNAPSHOT_PREFIX}*.npz")
    return p.with_name(prefix + p.name[len(SNAPSHOT_PREFIX):])


def fluid_path(snapshot_path):
    """The fluid file that belongs to a sheet snapshot: snapshot_X.npz -> fluid_X.npz, same folder."""
    return _beside(snapshot_path, FLUID_PREFIX)


def write_fluid_snapshot(sim, path):
    """Write the fluid of `sim` now, in SI units, beside the sheet snapshot `path`.

    path: the sheet snapshot's path (``DIR/snapshot_MMMMM.MMmin.npz`` or
    ``DIR/snapshot_final.npz``); the file written is ``DIR/fluid_MMMMM.MMmin.npz``
    (``fluid_final.npz``) and its path is returned.  Keys: time_s, time_step, dx, dt, rho0,
    density (kg/m^3, nx x ny x nz), velocity (m/s, 3 x nx x ny x nz), species (names, in the
    order of sim.species), conc (mol/m^3, n_species x nx x ny x nz; absent without species).
    """
    out = fluid_path(path)
    un = sim.units
    arrays = {"time_s": un.time_si(sim.time_step), "time_step": sim.time_step, "dx": un.dx, "dt": un.dt,
              "rho0": un.rho0, "density": sim.rho * un.rho0, "velocity": un.velocity_si(sim.u)}
    if sim.conc is not None and sim.species:
        names = sorted(sim.species, key=sim.species.get)
        arrays["species"] = np.array(names)
        arrays["conc"] = sim.conc[[sim.species[n] for n in names]]
    return savez_atomic(out, compressed=True, **arrays)


def sections_path(snapshot_path):
    """The mid-plane file that belongs to a sheet snapshot: snapshot_X.npz -> sections_X.npz."""
    return _beside(snapshot_path, SECTIONS_PREFIX)


def mid_plane(a, axis):
    """a (..., nx, ny, nz) on the plane through the middle of the box along `axis` (0 = x, 1 = y of
    the last three): the middle cell for an odd count, else the mean of the two cells either side
    (cell centres at (i + 1/2) dx, so that mean is the linear interpolation at L / 2)."""
    a = np.asarray(a)
    ax = a.ndim - 3 + axis
    n = a.shape[ax]
    if n % 2:
        return np.take(a, n // 2, axis=ax)
    return 0.5 * (np.take(a, n // 2 - 1, axis=ax) + np.take(a, n // 2, axis=ax))


def write_sections(sim, path):
    """Write the flow and the species on the two vertical mid-planes now, in SI and float32, beside
    the sheet snapshot `path`: DIR/sections_MMMMM.MMmin.npz, what the paper's 3D panels draw (the
    arrows on the planes x = L/2 and y = L/2, the reactant in colour) at about 1/40 of the whole
    fluid's bytes on the paper's box.  Keys: time_s, time_step, dx, shape (nx, ny, nz);
    y_mid_velocity (3, nx, nz) on y = L_y/2 and x_mid_velocity (3, ny, nz) on x = L_x/2 (m/s);
    species (names, in the order of sim.species) with y_mid_conc (n, nx, nz) and x_mid_conc
    (n, ny, nz) in mol/m^3, absent without species."""
    out = sections_path(path)
    un = sim.units
    u = un.velocity_si(sim.u)
    arrays = {"time_s": un.time_si(sim.time_step), "time_step": sim.time_step, "dx": un.dx,
              "shape": np.array(sim.rho.shape),
              "y_mid_velocity": mid_plane(u, 1).astype(np.float32),
              "x_mid_velocity": mid_plane(u, 0).astype(np.float32)}
    if sim.conc is not None and sim.species:
        names = sorted(sim.species, key=sim.species.get)
        conc = sim.conc[[sim.species[n] for n in names]]
        arrays["species"] = np.array(names)
        arrays["y_mid_conc"] = mid_plane(conc, 1).astype(np.float32)
        arrays["x_mid_conc"] = mid_plane(conc, 0).astype(np.float32)
    return savez_atomic(out, compressed=True, **arrays)


# ---------------------------------------------------------------- what a run holds
@dataclass
class RunInfo:
    units: Units
    nodes: tuple | None           # (n_i, n_j), None without a sheet
    species: list                 # lattice species, in the engine's order
    enzymes: np.ndarray | None    # enzyme name per node ('' for none)
    shape: tuple | None = None    # the box in cells (nx, ny, nz), where the run says it


@dataclass
class Frame:
    time_step: int
    time_s: float
    sheet: dict | None = None     # SI arrays of the sheet (sheet_arrays)
    fluid: dict | None = None     # SI arrays of the fluid (density, velocity, species name -> conc)
    sources: list = field(default_factory=list)


def run_info(run_dir, scene=None, sets=()):
    """Units, sheet size, species and enzymes of a run.

    From `scene` (+ --set values) when given, else RUN/meta.json, else the scene configuration
    saved in RUN/checkpoint.npz.
    """
    run_dir = Path(run_dir)
    if scene is not None:
        from .scene import load_scene
        return _info_from_config(load_scene(scene, sets))
    meta_path = run_dir / "meta.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        u = meta["units"]
        sheet = meta.get("sheet") or meta.get("config", {}).get("sheet")
        shape = meta.get("config", {}).get("domain", {}).get("shape")
        return RunInfo(Units(float(u["dx"]), float(u["dt"]), float(u["rho0"])),
                       tuple(sheet["nodes"]) if sheet else None, list(meta.get("lattice", {}).get("species", {})),
                       _enzymes(sheet) if sheet else None, tuple(int(n) for n in shape) if shape else None)
    ck = run_dir / "checkpoint.npz"
    if ck.exists():
        from . import checkpoint
        with np.load(ck) as z:
            saved = str(z[checkpoint.CONFIG_KEY]) if checkpoint.CONFIG_KEY in z.files else None
        if saved is not None:
            from .scene import validate
            return _info_from_config(validate(json.loads(saved)))
    raise SetupError(f"{run_dir} has no meta.json (a run writes it when it ends) and no checkpoint.npz with "
                     "its scene configuration; give the scene it was run with: --scene NAME [--set KEY=VALUE ...]")


def _info_from_config(cfg):
    from .scene import _needed_species, _sections, build_units
    for sec in _sections(cfg):
        if sec.prepare:
            sec.prepare(cfg)        # declares the sheet's reactions, whose products are species
    sheet = cfg.get("sheet")
    shape = cfg.get("domain", {}).get("shape")
    return RunInfo(build_units(cfg), tuple(sheet["nodes"]) if sheet else None, _needed_species(cfg)[0],
                   _enzymes(sheet) if sheet else None, tuple(int(n) for n in shape) if shape else None)


def _enzymes(sheet):
    """Enzyme per node from a [sheet] table or SheetSpec.as_dict() (key patch or patches); later ones win."""
    n_i, n_j = sheet["nodes"]
    out = np.full((n_i, n_j), "", dtype=object)
    for p in sheet.get("patches", sheet.get("patch", [])):
        out[p["i"][0]:p["i"][1] + 1, p["j"][0]:p["j"][1] + 1] = p["enzyme"]
    return out.ravel()


def sheet_arrays(snap, units):
    """SheetCoupler.snapshot() (lattice units) -> SI arrays for the .vtp."""
    dx = units.dx
    pos = np.asarray(snap["positions"], float)
    out = {"points": pos * dx, "gaussian_curvature": np.asarray(snap["gaussian_curvature"]) / dx**2,
           "mean_curvature": np.asarray(snap["mean_curvature"]) / dx, "height": pos[:, 2] * dx}
    energy = units.rho0 * dx**5 / units.dt**2      # J per lattice energy unit
    for k in ("stretching_energy", "bending_energy"):
        if k in snap and np.shape(snap[k]) == (len(pos),):
            out[k] = np.asarray(snap[k], float) * energy
    return out


def _lattice_fluid(d, units, species):
    out = {}
    if "rho" in d:
        out["density"] = np.asarray(d["rho"]) * units.rho0
    if "u" in d:
        out["velocity"] = units.velocity_si(np.asarray(d["u"]))
    if "conc" in d:
        conc = np.asarray(d["conc"])
        if len(species) != conc.shape[0]:
            raise SetupError(f"{conc.shape[0]} concentration fields but species {species}")
        out.update({n: conc[k] for k, n in enumerate(species)})
    return out


def _si_fluid(d):
    out = {"density": d["density"], "velocity": d["velocity"]}
    if "conc" in d:
        out.update({str(n): d["conc"][k] for k, n in enumerate(d["species"])})
    return out


def _checkpoint_sheet(d, info):
    """Sheet arrays (lattice units) from a checkpoint's coupler state: the node positions."""
    if info.nodes is None:
        return None
    n = info.nodes[0] * info.nodes[1]
    for key in sorted(d):
        if key.endswith(".positions") and d[key].shape == (n, 3):
            from .sheet import diagnostics
            pos = np.asarray(d[key], float)
            return {"positions": pos, "gaussian_curvature": diagnostics.gaussian_curvature(pos, *info.nodes),
                    "mean_curvature": diagnostics.mean_curvature(pos, *info.nodes)}
    return None


def collect_frames(run_dir, info):
    """Every time found in RUN, sorted: sheet snapshots, fluid snapshots, [output] fields, the checkpoint."""
    run_dir = Path(run_dir)
    frames = {}

    def frame(step):
        step = int(step)
        return frames.setdefault(step, Frame(step, info.units.time_si(step)))

    for p in sorted(run_dir.glob(f"{SNAPSHOT_PREFIX}*.npz")):
        with np.load(p) as z:
            f = frame(z["time_step"])
            if f.sheet is None:             # snapshot_final repeats a timed snapshot at the same step
                f.sheet = sheet_arrays({k: z[k] for k in z.files}, info.units)
                f.sources.append(p.name)
    for p in sorted(run_dir.glob(f"{FLUID_PREFIX}*.npz")):
        with np.load(p) as z:
            f = frame(z["time_step"])
            if f.fluid is None:
                f.fluid = _si_fluid({k: z[k] for k in z.files})
                f.sources.append(p.name)
    for p in sorted(q for q in run_dir.glob("fields*.npz") if _FIELDS_RE.match(q.name)):
        with np.load(p) as z:
            f = frame(z["time_step"])
            if f.fluid is None:
                f.fluid = _lattice_fluid(z, info.units, info.species)
                f.sources.append(p.name)
    ck = run_dir / "checkpoint.npz"
    if ck.exists():
        with np.load(ck) as z:
            d = {k: z[k] for k in z.files if k not in ("f", "scene_config_json")}   # no populations
        f = frame(d["time_step"])
        if f.fluid is None:
            f.fluid = _lattice_fluid(d, info.units, info.species)
            f.sources.append(ck.name)
        if f.sheet is None:
            snap = _checkpoint_sheet(d, info)
            if snap is not None:
                f.sheet = sheet_arrays(snap, info.units)
                f.sources.append(ck.name + " (sheet)")
    return [frames[k] for k in sorted(frames)]


# ---------------------------------------------------------------- VTK objects
def _vtk_array(name, a):
    from vtkmodules.util import numpy_support
    arr = numpy_support.numpy_to_vtk(np.ascontiguousarray(a), deep=True)
    arr.SetName(name)
    return arr


def _time_value(obj, t):
    obj.GetFieldData().AddArray(_vtk_array("TimeValue", np.array([t], float)))


def fluid_image(fluid, dx, time_s=None):
    """vtkImageData, one point per cell centre: origin dx/2, spacing dx, x fastest (VTK's order)."""
    from vtkmodules.vtkCommonDataModel import vtkImageData
    shape = next(np.shape(v)[-3:] for v in fluid.values())
    img = vtkImageData()
    img.SetDimensions(*shape)
    img.SetOrigin(0.5 * dx, 0.5 * dx, 0.5 * dx)
    img.SetSpacing(dx, dx, dx)
    pd = img.GetPointData()
    for name, a in fluid.items():
        a = np.asarray(a)
        if a.ndim == 4:          # vector (3, nx, ny, nz) -> (n, 3)
            v = np.stack([a[c].ravel(order="F") for c in range(a.shape[0])], axis=1)
        else:
            v = a.ravel(order="F")
        pd.AddArray(_vtk_array(name, v))
    if "density" in fluid:
        pd.SetActiveScalars("density")
    if "velocity" in fluid:
        pd.SetActiveVectors("velocity")
    if time_s is not None:
        _time_value(img, time_s)
    return img


def quads(n_i, n_j):
    """(n_i - 1)(n_j - 1) x 4 node indices (node k = i n_j + j), counter-clockwise seen from +z."""
    idx = np.arange(n_i * n_j).reshape(n_i, n_j)
    return np.stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()], 1)


def sheet_polydata(sheet, nodes, enzymes=None, time_s=None):
    from vtkmodules.util import numpy_support
    from vtkmodules.vtkCommonCore import vtkPoints, vtkStringArray
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    pts = vtkPoints()
    pts.SetData(_vtk_array("points", np.asarray(sheet["points"], float)))
    q = quads(*nodes)
    cells = vtkCellArray()
    cells.SetData(numpy_support.numpy_to_vtkIdTypeArray(np.arange(0, 4 * len(q) + 1, 4), deep=True),
                  numpy_support.numpy_to_vtkIdTypeArray(q.ravel().astype(np.int64), deep=True))
    poly = vtkPolyData()
    poly.SetPoints(pts)
    poly.SetPolys(cells)
    pd = poly.GetPointData()
    for name, a in sheet.items():
        if name != "points":
            pd.AddArray(_vtk_array(name, np.asarray(a, float)))
    pd.SetActiveScalars("gaussian_curvature")
    if enzymes is not None:
        names = ["none"] + sorted({e for e in enzymes if e})
        code = np.array([names.index(e) if e else 0 for e in enzymes], np.int32)
        pd.AddArray(_vtk_array("enzyme", code))
        s = vtkStringArray()
        s.SetName("enzyme_names")
        for n in names:
            s.InsertNextValue(n)
        poly.GetFieldData().AddArray(s)
    if time_s is not None:
        _time_value(poly, time_s)
    return poly


def _write(obj, path):
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter, vtkXMLPolyDataWriter
    w = vtkXMLImageDataWriter() if isinstance(obj, vtkImageData) else vtkXMLPolyDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(obj)
    w.SetDataModeToAppended()
    w.EncodeAppendedDataOff()
    w.SetCompressorTypeToZLib()
    if not w.Write():
        raise OSError(f"VTK could not write {path}")


def write_pvd(path, entries):
    """entries: (time_s, part, file name, block name); written sorted by time then part."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, part, fname, name in sorted(entries):
        ET.SubElement(coll, "DataSet", timestep=f"{float(t):.12g}", group="", part=str(part), file=fname, name=name)
    ET.indent(root)
    ET.ElementTree(root).write(path, xml_declaration=True, encoding="utf-8")


def export_vtk(run_dir, out=None, scene=None, sets=()):
    """Convert every time found in RUN (see the module docstring) into RUN/vtk (or `out`).

    Returns {"dir": out, "frames": [(time_s, vti name or None, vtp name or None, sources)]}.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise SetupError(f"run directory {run_dir} not found")
    info = run_info(run_dir, scene, sets)
    frames = collect_frames(run_dir, info)
    if not frames:
        raise SetupError(f"{run_dir}: no snapshot_*.npz, fluid_*.npz, fields*.npz or checkpoint.npz to export")
    out = Path(out) if out is not None else run_dir / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    entries, listing = [], []
    for f in frames:
        vti = vtp = None
        if f.fluid:
            vti = f"fluid_{f.time_step:09d}.vti"
            _write(fluid_image(f.fluid, info.units.dx, f.time_s), out / vti)
            entries.append((f.time_s, 0, vti, "fluid"))
        if f.sheet is not None:
            if info.nodes is None:
                raise SetupError(f"{run_dir}: sheet snapshots but no [sheet] nodes in the run's configuration")
            vtp = f"sheet_{f.time_step:09d}.vtp"
            _write(sheet_polydata(f.sheet, info.nodes, info.enzymes, f.time_s), out / vtp)
            entries.append((f.time_s, 1, vtp, "sheet"))
        listing.append((f.time_s, vti, vtp, f.sources))
    write_pvd(out / "run.pvd", entries)
    for part, name in ((0, "fluid"), (1, "sheet")):
        sel = [(t, 0, fn, nm) for t, p, fn, nm in entries if p == part]
        if sel:
            write_pvd(out / f"{name}.pvd", sel)
    return {"dir": out, "frames": listing}


def read_pvd(path):
    """[(time_s, part, file)] of a .pvd, in file order."""
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), int(d.get("part", 0)), d.get("file")) for d in root.iter("DataSet")]

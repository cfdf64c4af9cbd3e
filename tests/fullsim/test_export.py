"""ParaView export: files read back with VTK's own readers equal the run's arrays in SI units."""
import shutil

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader

from fullsim import export
from fullsim.cli import main
from fullsim.scene import load_scene, run
from fullsim.sheet import diagnostics, section
from fullsim.units import SetupError

SMALL = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 5]", "sheet.sample_every=0.1", "domain.dt=1.67e-2",
         'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 3]}]', "sheet.snapshots=[0.01, 0.02]",
         "species.T.D=1e-9", "species.T.beta=0.0", "species.T.C_init=3.0", "scene.steps=80",
         'output.fields=["u", "conc"]', "output.every=40"]


def _read(path):
    r = vtkXMLImageDataReader() if str(path).endswith(".vti") else vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def _point_array(obj, name):
    a = obj.GetPointData().GetArray(name)
    assert a is not None, name
    return vtk_to_numpy(a)


def _grid(a, shape):
    """VTK point order (x fastest) -> numpy (nx, ny, nz[, c])."""
    nx, ny, nz = shape
    if a.ndim == 2:
        return a.reshape(nz, ny, nx, a.shape[1]).transpose(3, 2, 1, 0)
    return a.reshape(nz, ny, nx).transpose(2, 1, 0)


def _by_step(d, prefix, step):
    """The first file prefix*.npz in d written at this time step (snapshot_final repeats the last one)."""
    return next(z for z in (np.load(p) for p in sorted(d.glob(prefix + "*.npz"))) if z["time_step"] == step)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A 16 x 16 x 10 fig1c run of 80 steps: sheet and fluid snapshots at steps 36, 72 and 80, and
    [output] fields (u, conc; lattice units) at 40 and 80."""
    d = tmp_path_factory.mktemp("run")
    mp = pytest.MonkeyPatch()
    plain = section.SheetRecorder.write_snapshot

    def with_fluid(self, sim, path):          # what the recorder does with [sheet] snapshot_fields = true
        plain(self, sim, path)
        export.write_fluid_snapshot(sim, path)

    mp.setattr(section.SheetRecorder, "write_snapshot", with_fluid)
    try:
        sim, meta = run(load_scene("fig1c", SMALL), d, progress=False)
    finally:
        mp.undo()
    return d, sim, meta


def test_write_fluid_snapshot_is_si(small_run, tmp_path):
    _, sim, meta = small_run
    p = export.write_fluid_snapshot(sim, tmp_path / "snapshot_00001.50min.npz")
    assert p == tmp_path / "fluid_00001.50min.npz"
    z = np.load(p)
    un = sim.units
    assert z["time_step"] == 80 and z["time_s"] == pytest.approx(80 * un.dt)
    assert np.array_equal(z["density"], sim.rho * 1000.0)
    assert np.array_equal(z["velocity"], sim.u * un.dx / un.dt)
    names = list(z["species"])
    assert sorted(names) == sorted(sim.species) and set(names) == {"H2O2", "T"}
    for k, n in enumerate(names):
        assert np.array_equal(z["conc"][k], sim.conc[sim.species[n]])
    with pytest.raises(ValueError, match="snapshot_"):
        export.write_fluid_snapshot(sim, tmp_path / "other.npz")


@pytest.mark.parametrize("n", [7, 8])
def test_mid_plane_is_the_value_at_half_the_side(n):
    # a field linear in x, y at the cell centres (i + 1/2): its value at L / 2 is n / 2 exactly
    i = np.arange(n) + 0.5
    a = np.broadcast_to(3.0 * i[:, None, None] + 5.0 * i[None, :, None] + np.zeros((1, 1, 4)), (n, n, 4))
    v = np.stack([a, 2 * a])
    assert export.mid_plane(v, 0).shape == (2, n, 4)
    assert np.allclose(export.mid_plane(v, 0)[0], 3.0 * n / 2 + 5.0 * i[:, None])
    assert np.allclose(export.mid_plane(v, 1)[1], 2 * (3.0 * i[:, None] + 5.0 * n / 2))


def test_write_sections_holds_the_mid_planes(small_run, tmp_path):
    _, sim, _ = small_run
    p = export.write_sections(sim, tmp_path / "snapshot_00001.50min.npz")
    assert p == tmp_path / "sections_00001.50min.npz"
    z = np.load(p)
    un = sim.units
    u = sim.u * un.dx / un.dt
    assert z["y_mid_velocity"].dtype == np.float32 and z["y_mid_velocity"].shape == (3, 16, 10)
    assert np.allclose(z["y_mid_velocity"], 0.5 * (u[:, :, 7, :] + u[:, :, 8, :]), rtol=1e-6, atol=0)
    assert np.allclose(z["x_mid_velocity"], 0.5 * (u[:, 7, :, :] + u[:, 8, :, :]), rtol=1e-6, atol=0)
    names = list(z["species"])
    k = names.index("T")
    C = sim.conc[sim.species["T"]]
    assert np.allclose(z["x_mid_conc"][k], 0.5 * (C[7] + C[8]), rtol=1e-6, atol=0)
    assert tuple(z["shape"]) == (16, 16, 10) and z["time_step"] == sim.time_step
    assert p.stat().st_size < 0.2 * (4 * 16 * 16 * 10 * 8)     # far less than the whole fluid


def test_export_reads_back_with_vtk(small_run, tmp_path):
    d, sim, meta = small_run
    assert sorted(p.name for p in d.glob("fluid_*.npz")) == ["fluid_00000.01min.npz", "fluid_00000.02min.npz",
                                                             "fluid_final.npz"]
    res = export.export_vtk(d, tmp_path / "vtk")
    dx, dt = meta["units"]["dx"], meta["units"]["dt"]
    assert [round(f[0] / dt) for f in res["frames"]] == [36, 40, 72, 80]
    assert [f[2] is not None for f in res["frames"]] == [True, False, True, True]   # no sheet at 40
    out = tmp_path / "vtk"
    species = list(meta["lattice"]["species"])
    for step in (36, 72, 80):
        src = _by_step(d, "fluid_", step)
        img = _read(out / f"fluid_{step:09d}.vti")
        assert img.GetDimensions() == (16, 16, 10)
        assert img.GetSpacing() == pytest.approx((dx, dx, dx), rel=1e-15)
        assert img.GetOrigin() == pytest.approx((dx / 2, dx / 2, dx / 2), rel=1e-15)
        assert img.GetNumberOfPoints() == 16 * 16 * 10
        assert np.array_equal(_grid(_point_array(img, "velocity"), (16, 16, 10)), src["velocity"])
        assert np.array_equal(_grid(_point_array(img, "density"), (16, 16, 10)), src["density"])
        for n in species:
            k = list(src["species"]).index(n)
            assert np.array_equal(_grid(_point_array(img, n), (16, 16, 10)), src["conc"][k])
        assert vtk_to_numpy(img.GetFieldData().GetArray("TimeValue"))[0] == pytest.approx(step * dt)
        snap = _by_step(d, "snapshot_", step)
        poly = _read(out / f"sheet_{step:09d}.vtp")
        assert poly.GetNumberOfPoints() == 30 and poly.GetNumberOfPolys() == 5 * 4
        assert np.allclose(vtk_to_numpy(poly.GetPoints().GetData()), snap["positions"] * dx, rtol=1e-15, atol=0)
        assert np.allclose(_point_array(poly, "gaussian_curvature"), snap["gaussian_curvature"] / dx**2, rtol=1e-15)
        assert np.allclose(_point_array(poly, "mean_curvature"), snap["mean_curvature"] / dx, rtol=1e-15)
        assert np.allclose(_point_array(poly, "height"), snap["positions"][:, 2] * dx, rtol=1e-15)
    # the final fluid is the engine state: the checkpoint converted by hand gives the same numbers
    ck = np.load(d / "checkpoint.npz")
    img = _read(out / "fluid_000000080.vti")
    assert np.allclose(_grid(_point_array(img, "velocity"), (16, 16, 10)), ck["u"] * dx / dt, rtol=1e-15, atol=0)
    assert np.allclose(_grid(_point_array(img, "density"), (16, 16, 10)), ck["rho"] * 1000.0, rtol=1e-15)
    # step 40: only the [output] file, lattice units converted here (no density: not requested)
    fl = np.load(d / "fields_000000040.npz")
    img = _read(out / "fluid_000000040.vti")
    assert img.GetPointData().GetArray("density") is None
    assert np.allclose(_grid(_point_array(img, "velocity"), (16, 16, 10)), fl["u"] * dx / dt, rtol=1e-15, atol=0)
    for k, n in enumerate(species):
        assert np.array_equal(_grid(_point_array(img, n), (16, 16, 10)), fl["conc"][k])
    # quads: node k = i n_j + j, cell (i, j) -> (i, j), (i+1, j), (i+1, j+1), (i, j+1)
    conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 4)
    assert conn[0].tolist() == [0, 5, 6, 1] and conn[-1].tolist() == [23, 28, 29, 24]
    names = poly.GetFieldData().GetAbstractArray("enzyme_names")
    names = [names.GetValue(k) for k in range(names.GetNumberOfValues())]
    code = _point_array(poly, "enzyme").reshape(6, 5)
    cat = np.zeros((6, 5), bool)
    cat[1:5, 1:4] = True
    assert names == ["none", "CAT"] and np.array_equal(code == 1, cat) and np.all(code[~cat] == 0)
    # the collection: every frame with its fluid (part 0) and its sheet (part 1), time in seconds
    entries = export.read_pvd(out / "run.pvd")
    assert [(round(t / dt), p) for t, p, _ in entries] == [(36, 0), (36, 1), (40, 0), (72, 0), (72, 1), (80, 0),
                                                           (80, 1)]
    assert all((out / f).exists() for _, _, f in entries)
    assert [f for _, _, f in export.read_pvd(out / "sheet.pvd")] == [f"sheet_{s:09d}.vtp" for s in (36, 72, 80)]


def test_image_order_and_origin_on_a_known_field(tmp_path):
    """Cell (i, j, k) holds i + 10 j + 100 k: the .vti point at ((i+1/2) dx, ...) must read that value."""
    dx = 2.5e-4
    i, j, k = np.meshgrid(np.arange(4), np.arange(3), np.arange(2), indexing="ij")
    f = (i + 10 * j + 100 * k).astype(float)
    vel = np.stack([f, -f, 2 * f])
    export._write(export.fluid_image({"density": f, "velocity": vel, "A": 3 * f}, dx), tmp_path / "a.vti")
    img = _read(tmp_path / "a.vti")
    rho, v = _point_array(img, "density"), _point_array(img, "velocity")
    for pid in range(img.GetNumberOfPoints()):
        x, y, z = img.GetPoint(pid)
        ci, cj, ck = (round(c / dx - 0.5) for c in (x, y, z))
        assert (x, y, z) == pytest.approx(((ci + 0.5) * dx, (cj + 0.5) * dx, (ck + 0.5) * dx), rel=1e-12)
        assert rho[pid] == ci + 10 * cj + 100 * ck
        assert v[pid].tolist() == [rho[pid], -rho[pid], 2 * rho[pid]]


def test_checkpoint_alone_gives_fluid_and_sheet(small_run, tmp_path):
    d, sim, meta = small_run
    r = tmp_path / "r"
    r.mkdir()
    for name in ("meta.json", "checkpoint.npz"):
        shutil.copy(d / name, r / name)
    res = export.export_vtk(r)
    assert len(res["frames"]) == 1 and res["frames"][0][1:3] == ("fluid_000000080.vti", "sheet_000000080.vtp")
    poly = _read(r / "vtk" / "sheet_000000080.vtp")
    pos = np.load(d / "checkpoint.npz")["coupler0.positions"]
    dx = meta["units"]["dx"]
    assert np.allclose(_point_array(poly, "gaussian_curvature"),
                       diagnostics.gaussian_curvature(pos, 6, 5) / dx**2, rtol=1e-12)
    snap = np.load(d / "snapshot_final.npz")   # the same state as the final snapshot
    assert np.allclose(_point_array(poly, "mean_curvature"), snap["mean_curvature"] / dx, rtol=1e-12)


def test_without_meta_json_the_checkpoint_or_the_scene_gives_the_units(small_run, tmp_path):
    d, sim, meta = small_run
    r = tmp_path / "r"
    shutil.copytree(d, r)
    (r / "meta.json").unlink()
    info = export.run_info(r)                        # from the configuration saved in the checkpoint
    assert info.units.as_dict() == meta["units"] and info.nodes == (6, 5)
    assert info.species == list(meta["lattice"]["species"])
    assert list(info.enzymes).count("CAT") == 12
    with np.load(r / "checkpoint.npz") as z:
        state = {k: z[k] for k in z.files if k != "scene_config_json"}
    np.savez(r / "checkpoint.npz", **state)          # a checkpoint without its configuration
    with pytest.raises(SetupError, match="--scene"):
        export.export_vtk(r)
    assert main(["export", str(r), "--vtk"]) == 2
    assert main(["export", str(r), "--vtk", "--scene", "fig1c"] + sum((["--set", s] for s in SMALL), [])) == 0
    assert len(export.read_pvd(r / "vtk" / "run.pvd")) == 7
    again = export.run_info(r, "fig1c", SMALL)
    assert (again.units, again.nodes, again.species) == (info.units, info.nodes, info.species)
    assert again.enzymes.tolist() == info.enzymes.tolist()


def test_cli_needs_a_format(small_run, tmp_path):
    d, _, _ = small_run
    assert main(["export", str(d), "--vtk", "--out", str(tmp_path / "v")]) == 0
    assert len(export.read_pvd(tmp_path / "v" / "run.pvd")) == 7
    assert main(["export", str(d)]) == 2

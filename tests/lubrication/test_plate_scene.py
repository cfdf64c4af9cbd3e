"""Plate scenes: the 3D layouts read as 2D (areas against the node counts), the CLI's outputs, bad keys."""
import json

import numpy as np
import pytest

from lubrication.cli import main
from lubrication.plate_discretisation import PlateDiscretisation
from lubrication.plate_scene import layout_from_3d
from lubrication.scene import load_scene

SIDE = 15 * 1.5 / 40   # the 16-node sheet's side in L: 15 b0 = 22.5 dx of the 40-cell box


@pytest.mark.parametrize("scene, share", [("fig2b-2d", (12 / 16) ** 2), ("fig2c-2d", 1 - (12 / 16) ** 2),
                                          ("fig3b-2d", 2 * (6 / 16) ** 2), ("fig3c-2d", 1 - 4 * (6 / 16) ** 2)])
def test_3d_layouts_cover_their_node_share(scene, share):
    """The active enzyme's area on the 2D grid is its share of the 16 x 16 nodes (rim, centre, corners,
    cross), though the patch edges cut the cells: the covered fractions are exact."""
    model = load_scene(scene).runs[0][1]
    assert model.sheet.x1 - model.sheet.x0 == pytest.approx(SIDE)
    d = PlateDiscretisation(model, 64)
    assert d.patch_fraction.sum() * d.dx**2 == pytest.approx(share * SIDE**2, rel=1e-12)


def test_layout_names_the_enzyme_it_carries():
    assert layout_from_3d("fig2b")["enzyme"] == "CAT"      # under H2O2
    assert layout_from_3d("fig2c")["enzyme"] == "AP"       # under PNPP
    with pytest.raises(ValueError, match="no UR patch"):
        layout_from_3d("fig2b", enzyme="UR")


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_cli_runs_a_plate_scene_and_writes_its_fields(tmp_path):
    out = tmp_path / "p"
    rc = main(["run", "fig2b-2d", "--set", "n=32", "--set", "t_end=0.002", "--set", "outputs=[0.001]",
               "--out", str(out), "--format", "netcdf", "--no-progress"])
    assert rc == 0
    with np.load(out / "solution.npz") as z:
        assert z["h"].shape == (3, 18, 18) and z["c"].shape == (3, 32, 32)
        assert np.abs(z["h"][-1] - 1).max() > 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["kind"] == "plate" and meta["status"] == "completed"
    assert list(meta["shape_3d_words"]) == ["0", "0.001", "0.002"] and meta["shape_3d_words"]["0"] == "flat"
    import xarray as xr
    with xr.open_dataset(out / "solution.nc", engine="scipy") as ds:
        assert ds["h"].dims == ("t", "x", "y") and ds["c"].dims == ("t", "xc", "yc")
    assert (out / "maps.png").stat().st_size > 0


def test_bad_plate_keys_are_refused_by_name(capsys):
    with pytest.raises(ValueError, match="bogus"):
        load_scene("fig2b-2d", ["bogus=1"])
    with pytest.raises(ValueError, match="n = 7"):
        load_scene("fig2b-2d", ["n=7"])
    assert main(["run", "fig2b-2d", "--set", "n=9"]) == 2      # the sheet's 0.5625 L would be 5 cells
    assert "gives the sheet 5 x 5 cells" in capsys.readouterr().err


@pytest.mark.parametrize("scene", ["fig2b", "fig3c"])
@pytest.mark.parametrize("which", ["Ra", "B", "D"])
def test_the_physical_conversion_goes_back(scene, which):
    """numbers() and from_numbers() are inverses: a 3D scene's inputs -> the seven numbers -> the inputs."""
    from dataclasses import asdict

    from lubrication.params import from_3d_scene
    p, _ = from_3d_scene(scene)
    numbers = p.numbers(which)
    numbers.pop("tau")
    back = p.from_numbers(numbers, which)
    for k, v in asdict(p).items():
        if v is not None:
            assert getattr(back, k) == pytest.approx(v, rel=1e-12), k
    again = back.numbers(which)
    assert all(again[k] == pytest.approx(v, rel=1e-12) for k, v in numbers.items())
    with pytest.raises(ValueError, match="Q = .* and D = .* differ"):
        p.from_numbers({**numbers, "Q": 2 * numbers["Q"]}, which)


def test_a_plate_scene_takes_its_numbers_from_its_3d_scene(tmp_path):
    """inputs = "3d": the plate runs the numbers of the one conversion the 1D uses (params --from-3d), and its
    physical units are the 3D scene's; numbers given beside it are refused by name."""
    from lubrication.params import from_3d_scene
    f = tmp_path / "twin.toml"
    f.write_text('kind = "plate"\nlayout = "fig2b"\ninputs = "3d"\nn = 64\nt_end = 0.01\n')
    sc = load_scene(str(f))
    phys, _ = from_3d_scene("fig2b", (), sc.config["enzyme"])
    want = phys.numbers("Ra")
    for k in ("Ra", "B", "D", "Q", "h0_over_H", "cini_over_C0", "KM_over_C0"):
        assert getattr(sc.model, k) == pytest.approx(want[k], rel=1e-12), k
    assert sc.physical == phys and sc.physical.time_scale("Ra") == pytest.approx(want["tau"])
    from fullsim.scene import load_scene as load_3d
    excess = load_3d("fig2b")["sheet"]["excess_density"]           # the 3D sheet's weight, as a buoyancy
    assert sc.model.sheet_buoyancy_over_C0 == pytest.approx(-excess / (phys.rho * phys.beta * phys.concentration_scale))
    assert sc.model.sheet_buoyancy_over_C0 < 0 < sc.model.cini_over_C0
    assert load_scene("fig2b-2d").model.B == 2.1e-7            # Table 4's numbers stay the default
    with pytest.raises(ValueError, match=r"takes the dimensionless numbers from the 3D scene 'fig2b'.*'B'"):
        load_scene("fig2b-2d", ["inputs=3d"])
    with pytest.raises(ValueError, match="inputs = 'xyz' is not allowed"):
        load_scene("fig2b-2d", ["inputs=xyz"])


def _plate_solution(h_of):
    """A PlateSolution of the fig2b layout's sheet at n = 64 with h~ = h_of(x, y) (x, y in L) at one output."""
    from lubrication.plate_solver import PlateSolution
    lay = layout_from_3d("fig2b")
    sheet, n = lay["sheet"], 64
    x = (np.arange(round(sheet.x0 * n), round(sheet.x1 * n)) + 0.5) / n
    y = (np.arange(round(sheet.y0 * n), round(sheet.y1 * n)) + 0.5) / n
    X, Y = np.meshgrid(x, y, indexing="ij")
    xc = (np.arange(n) + 0.5) / n
    h = h_of(X, Y)[None]
    return PlateSolution(t=np.array([0.01]), x=x, y=y, h=h, xc=xc, yc=xc, c=np.zeros((1, n, n)), P=np.zeros_like(h),
                         status="completed", message="", stats={}), sheet


@pytest.mark.parametrize("word, h_of", [
    ("flat", lambda X, Y: np.ones_like(X)),
    ("dome", lambda X, Y: 1.0 + 2.0 * np.clip(1 - ((X - 0.5) ** 2 + (Y - 0.5) ** 2) / 0.06, 0, None) ** 2),
    ("bowl", lambda X, Y: 1.0 + 2.0 * np.clip(((X - 0.5) ** 2 + (Y - 0.5) ** 2) / 0.06 - 0.3, 0, None)),
])
def test_the_plate_sheet_is_named_in_the_3d_words(word, h_of):
    """h~ on the 3D sheet's 16 x 16 nodes, named by fullsim.sheet.shape: a flat sheet, a raised centre over
    corners at rest, raised corners over a centre at rest."""
    from lubrication.plate_shape import node_positions, shape_of
    sol, sheet = _plate_solution(h_of)
    pos, nodes, r0, b0 = node_positions(sol, "fig2b")
    assert nodes == (16, 16) and b0 == 1.5 and r0 == pytest.approx(3.6)
    # the nodes span the 2D sheet (in dx: L = 40 dx)
    assert pos[:, 0].min() == pytest.approx(sheet.x0 * 40) and pos[:, 0].max() == pytest.approx(sheet.x1 * 40)
    assert shape_of(sol, "fig2b")["label"] == word


@pytest.mark.parametrize("scene", ["fig2b", "fig2d", "fig3b", "fig3d", "fig4b"])
def test_the_twin_scenes_are_the_twins_validation_runs(scene):
    """lubrication/scenes/SCENE-twin.toml is validation.twin's plate scene of SCENE: the same model and the
    caption times T - 60 and T, which its t_end_minutes and outputs_minutes give on the 3D inputs' tau_Ra."""
    from fullsim.sheet.captions import CAPTIONS
    from lubrication.plate_scene import plate_scene_from_config
    from validation.twin import twin_config
    built_in, twin = load_scene(f"{scene}-twin"), plate_scene_from_config(twin_config(scene))
    assert built_in.model == twin.model and built_in.times == twin.times
    tau = built_in.physical.time_scale("Ra")
    T = CAPTIONS[scene].minutes
    assert np.allclose(np.array(built_in.times) * tau, [(T - 60) * 60, T * 60], rtol=1e-12)


def test_times_in_minutes_need_the_3d_inputs():
    with pytest.raises(ValueError, match='t_end_minutes and outputs_minutes need inputs = "3d"'):
        load_scene("fig2b-2d", ["t_end_minutes=10"])
    with pytest.raises(ValueError, match="either in t~ .* or in minutes"):
        load_scene("fig2b-twin", ["t_end=0.5"])

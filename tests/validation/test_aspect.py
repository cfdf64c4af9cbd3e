"""The H/L study's set-up: both models get the same chamber, sheet and catalase."""
from pathlib import Path

import numpy as np
import pytest

from validation import aspect


@pytest.mark.parametrize("nx", aspect.LENGTHS)
def test_the_strip_keeps_the_fig6_layout(nx):
    g = aspect.strip_geometry(nx)
    n, m = g["nodes"]
    lay = aspect.LAYOUTS["fig6"]
    (s0, s1), ((p0, p1),), ((i0, i1),) = g["sheet_x"], g["patch_x"], g["patch_i"]
    assert m * aspect.SPACING == aspect.NY                       # the strip spans its period
    assert (s1 - s0) / nx == pytest.approx(lay.sheet_fraction, abs=1.0 / nx)
    assert 0.5 * (s0 + s1) == pytest.approx(0.5 * nx) and 0.5 * (p0 + p1) == pytest.approx(0.5 * nx)
    assert i0 == n - 1 - i1                                     # symmetric patch
    assert (i1 - i0 + 1) / n == pytest.approx(lay.patch_fraction, abs=1.0 / n)
    assert s0 < p0 < p1 < s1


def test_the_fig8_stripes_are_fig4bs():
    """At the paper's 100-cell box the stripes are the node ranges of the fig4b scene file."""
    from fullsim.scene import load_scene

    g = aspect.strip_geometry(100, "fig8")
    cfg = load_scene("fig4b")
    assert g["nodes"][0] == cfg["sheet"]["nodes"][0]
    cat = [tuple(p["i"]) for p in cfg["sheet"]["patch"] if p["enzyme"] == "CAT"]
    assert g["patch_i"] == cat


@pytest.mark.parametrize("layout, nx", [("fig6", 80), ("fig8", 50), (aspect.stripe_layout(5), 100)])
def test_both_models_get_the_same_catalase_per_unit_width(tmp_path, layout, nx):
    """The lubrication source 2 r_m / H over its patch of length l, times H, per unit width, is
    2 r_m l; the 3D one is the patch nodes' coated area (fullsim.sheet.spec.to_lattice) x r_m over
    the periodic width.  Equal, and the box, heights and rates are the 3D scene's."""
    from fullsim.scene import load_scene
    from fullsim.sheet.section import OUTPUT_KEYS
    from fullsim.sheet.spec import parse_sheet, to_lattice
    from fullsim.units import Units
    from lubrication.scene import scene_from_config

    path = tmp_path / "strip.toml"
    path.write_text(aspect.strip_scene_text(nx, layout=layout))
    cfg = load_scene(str(path))
    lcfg = aspect.lubrication_config(path, nx, layout=layout)
    phys = lcfg["physical"]
    dx = cfg["domain"]["dx"]
    assert (phys["L"], phys["H"]) == pytest.approx((nx * dx, aspect.H_CELLS * dx))
    spec = parse_sheet({k: v for k, v in cfg["sheet"].items() if k not in OUTPUT_KEYS})
    units = Units(dx=dx, dt=cfg["domain"]["dt"], rho0=cfg["fluid"]["rho0"])
    lat = to_lattice(spec, units, tuple(cfg["domain"]["shape"]), tuple(cfg["domain"]["periodic"]))
    n_patch = sum(b - a + 1 for a, b in aspect.strip_geometry(nx, layout)["patch_i"]) * spec.nodes[1]
    r_m = cfg["sheet"]["rates"]["CAT"]
    per_width_3d = n_patch * lat.area_per_node * r_m / (aspect.NY * dx)
    per_width_lub = sum(phys["r"] * phys["H"] * (p1 - p0) * phys["L"] for p0, p1 in lcfg["model"]["patches"])
    assert per_width_lub == pytest.approx(per_width_3d, rel=1e-12)
    scene = scene_from_config(lcfg)                              # a valid lubrication scene
    model = scene.runs[0][1]
    assert model.Ra == pytest.approx(1.0, rel=0.05)              # tau_Ra: Ra = 1 by construction
    assert all(model.sheet_start < p0 < p1 < model.sheet_end for p0, p1 in lcfg["model"]["patches"])


def test_fit_slope_recovers_a_power_law():
    hl = np.array([0.375, 0.1875, 0.09375])
    f = aspect.fit_slope(hl, 1.0 - 0.4 * hl ** 2)
    assert f["slope"] == pytest.approx(2.0, abs=1e-12) and f["points"] == 3
    assert aspect.fit_slope(hl, [1.0, 1.0, 0.9])["slope"] is None
    assert aspect.fit_slope(hl, [0.9, 1.01, 1.02]) == {"slope": None, "points": 3, "note": "the ratio crosses 1"}


@pytest.mark.parametrize("nx", [8, 40.5, "40"])
def test_a_bad_length_is_refused(nx):
    with pytest.raises(ValueError, match="nx = .*integer >= 16"):
        aspect.strip_geometry(nx)


@pytest.mark.parametrize("layout", sorted(aspect.LAYOUTS))
def test_every_length_of_a_layout_makes_a_lubrication_grid(tmp_path, layout):
    """The sheet's ends fall on the lubrication's cell faces at every length of the study (else the
    discretisation refuses it, after the 3D runs of the lengths before)."""
    from lubrication.discretisation import Discretisation
    from lubrication.scene import scene_from_config

    for nx in aspect.LAYOUTS[layout].lengths:
        path = tmp_path / f"strip_{nx}.toml"
        path.write_text(aspect.strip_scene_text(nx, layout=layout))
        scene = scene_from_config(aspect.lubrication_config(path, nx, layout=layout))
        Discretisation(scene.runs[0][1], scene.n_chamber)


def test_nine_stripes_are_the_fig8_layout():
    nine = aspect.strip_geometry(100, aspect.stripe_layout(9))
    assert nine["patch_i"] == aspect.strip_geometry(100, "fig8")["patch_i"]


@pytest.mark.parametrize("stripes", aspect.STRIPE_COUNTS)
def test_the_stripe_wavenumber_is_the_catalase_period(tmp_path, stripes):
    """k H from the sheet's length against the spacing of the catalase stripes' centres (one wavelength
    apart, to within a node's share of the length), and every count makes a lubrication grid."""
    from lubrication.discretisation import Discretisation
    from lubrication.scene import scene_from_config

    lay = aspect.stripe_layout(stripes)
    g = aspect.strip_geometry(100, lay)
    centres = [0.5 * (a + b) for a, b in g["patch_x"]]
    assert len(centres) == (stripes - 1) // 2
    wavelength = 2.0 * np.pi * aspect.H_CELLS / aspect.stripe_wavenumber(100, lay)
    if len(centres) > 1:
        assert np.diff(centres) == pytest.approx(wavelength, abs=aspect.SPACING)
    path = tmp_path / "strip.toml"
    path.write_text(aspect.strip_scene_text(100, layout=lay))
    scene = scene_from_config(aspect.lubrication_config(path, 100, layout=lay))
    Discretisation(scene.runs[0][1], scene.n_chamber)


@pytest.mark.parametrize("stripes", [1, 4, 8, 9.0])
def test_a_bad_stripe_count_is_refused(stripes):
    with pytest.raises(ValueError, match="stripes = .*odd count >= 3"):
        aspect.stripe_layout(stripes)


@pytest.mark.parametrize("wall_r0", [1.3, 3.0])
def test_the_lubrication_gap_follows_the_rest_height(tmp_path, wall_r0):
    """h0 of the lubrication model is the 3D sheet's rest height over the floor."""
    from fullsim.scene import load_scene

    path = tmp_path / "strip.toml"
    path.write_text(aspect.strip_scene_text(100, layout=aspect.stripe_layout(9), wall_r0_dx=wall_r0))
    cfg = load_scene(str(path))
    h0 = aspect.lubrication_config(path, 100, layout=aspect.stripe_layout(9))["physical"]["h0"]
    assert cfg["sheet"]["wall_r0_dx"] == wall_r0
    assert h0 == pytest.approx(wall_r0 * cfg["sheet"].get("initial_height_r0", 1.0) * cfg["domain"]["dx"])


def test_rms_ratio_of_scaled_shapes():
    x = np.linspace(0.0, 1.0, 201)
    a = np.cos(6 * np.pi * x) + 0.2 * np.exp(-((x - 0.3) / 0.01) ** 2)
    assert aspect._rms_ratio((x, a, 2.5 * a + 7.0)) == pytest.approx(2.5, rel=1e-12)
    assert aspect._rms_ratio((x, np.zeros_like(x), a)) is None


def test_the_3d_sheets_buoyancy_in_the_lubrication_model(tmp_path):
    """"3d": the h_x term gets the 3D sheet's weight in the initial solution, -excess / (rho0 beta C0);
    "paper" leaves eqn (23)'s c_ini/C0."""
    from fullsim.scene import load_scene
    from lubrication.params import PhysicalParameters
    from lubrication.scene import scene_from_config

    path = tmp_path / "strip.toml"
    path.write_text(aspect.strip_scene_text(100, layout="fig8"))
    excess = load_scene(str(path))["sheet"]["excess_density"]
    paper = aspect.lubrication_config(path, 100, layout="fig8")
    sheet = aspect.lubrication_config(path, 100, layout="fig8", sheet_buoyancy="3d")
    phys = PhysicalParameters(**sheet["physical"])
    assert "sheet_buoyancy_over_C0" not in paper["model"]
    b = sheet["model"]["sheet_buoyancy_over_C0"]
    assert b == pytest.approx(-excess / (phys.rho * phys.beta * phys.concentration_scale), rel=1e-12) and b < 0
    m_paper, m_sheet = (scene_from_config(c).runs[0][1] for c in (paper, sheet))
    assert m_paper.buoyancy_over_C0 == pytest.approx(phys.c_ini / phys.concentration_scale)
    assert m_sheet.buoyancy_over_C0 == b
    with pytest.raises(ValueError, match="sheet_buoyancy = 'solid'"):
        aspect.lubrication_config(path, 100, layout="fig8", sheet_buoyancy="solid")


STUDY = Path(__file__).parents[2] / "docs" / "results" / "validation" / "aspect"


@pytest.mark.skipif(not (STUDY / "aspect_fig8.json").exists(), reason="the stored fig8 study is not in this checkout")
def test_recompare_reproduces_the_stored_study():
    """The lubrication run again on a stored study's scene file, against its stored 3D curves, gives the
    study's own numbers: the stored curves are what the study compared."""
    import json

    pair = next(p for p in json.loads((STUDY / "aspect_fig8.json").read_text())["pairs"] if p["nx"] == 50)
    rows = aspect.recompare(STUDY / "curves_fig8_L50.npz", STUDY / "strip_fig8_L50.toml", 50, "fig8")
    for new, old in zip(rows, pair["rows"], strict=True):
        for q in ("c_ratio", "chem_ratio", "chem_l2", "chem_r"):
            assert new[q] == pytest.approx(old[q], rel=1e-6), q

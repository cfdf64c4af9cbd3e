"""`python -m fullsim run` refuses bad input before any step: exit code 2, one stderr line that
names the key and what it allows, no traceback, and no output directory."""
import json

import pytest

from fullsim import cli

WALLS = "urease_walls"    # species, coated walls and [output]
SHEET = "fig1c"           # the [sheet] table


def _refused(capsys, tmp_path, argv, *words):
    out = tmp_path / "out"
    rc = cli.main(["run", *argv, "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()
    return lines[0]


def _sets(*items):
    return [a for s in items for a in ("--set", s)]


@pytest.mark.parametrize("sets, words", [
    # concentrations, rates, transport coefficients
    (["species.urea.C_init=-5"], ["[species.urea]", "C_init = -5", ">= 0", "mol/m^3"]),
    (["species.urea.C_init=nan"], ["C_init = nan", "finite"]),
    (["species.urea.C_ref=-1"], ["C_ref", ">= 0"]),
    (["species.urea.D=-1e-9"], ["[species.urea]", "D = -1e-09", ">= 0", "m^2/s"]),
    (["species.urea.beta=inf"], ["beta = inf", "finite"]),
    (["species.urea.fixed={x_lo = -1.0}"], ["fixed.x_lo", ">= 0"]),
    (["species.urea.fixed={q_lo = 1.0}"], ["fixed", "x_lo"]),
    (["walls.x_lo.r_max=-1"], ["[walls.x_lo]", "r_max = -1", ">= 0", "mol m^-2 s^-1"]),
    (["walls.x_lo.r_max=nan"], ["r_max = nan"]),
    (["walls.x_lo.K_M=0"], ["K_M = 0", "> 0"]),
    (["walls.x_lo.K_M=-3"], ["K_M = -3", "> 0"]),
    (["walls.x_lo.enzyme=GOX"], ["enzyme = 'GOX'", "CAT", "UR"]),
    (["walls.q_lo.enzyme=UR", "walls.q_lo.r_max=1e-6"], ["walls.q_lo", "x_lo", "z_hi"]),
    # fluid and lattice
    (["fluid.nu=nan"], ["[fluid]", "nu = nan", "> 0"]),
    (["fluid.nu=inf"], ["nu = inf"]),
    (["fluid.nu=abc"], ["nu = 'abc'", "finite number"]),
    (["fluid.nu=true"], ["nu = True", "finite number"]),
    (["fluid.rho0=0"], ["rho0 = 0", "> 0"]),
    (["fluid.gravity=nan"], ["gravity = nan"]),
    (["fluid.u_char=-1e-5"], ["u_char", ">= 0"]),
    (["fluid.magic=0"], ["magic = 0", "> 0"]),
    (["fluid.force=[0, 0, nan]"], ["force", "3 finite numbers"]),
    (["fluid.check_every=1.5"], ["check_every = 1.5", "integer"]),
    (["fluid.collision=xyz"], ["collision = 'xyz'", "bgk", "trt"]),
    (["fluid.precision=quad"], ["precision = 'quad'", "double", "single"]),
    (["fluid.buoyancy_reference=xyz"], ["buoyancy_reference = 'xyz'", "fixed", "plane_mean"]),
    (["species.urea.advection=xyz"], ["advection = 'xyz'", "central", "upwind", "minmod"]),
    (["domain.dx=-1e-4"], ["[domain]", "dx = -0.0001", "> 0", "(m)"]),
    (["domain.dt=nan"], ["dt = nan"]),
    (["domain.shape=[8, 8]"], ["shape", "3 integers >= 2"]),
    (["domain.shape=[8, 8, 1]"], ["shape", "3 integers >= 2"]),
    (["domain.periodic=[1, 0, 0]"], ["periodic", "booleans"]),
    # run length and outputs
    (["scene.steps=-1"], ["[scene]", "steps = -1", "integer >= 0"]),
    (["scene.duration=nan"], ["duration = nan"]),
    (["scene.threads=0"], ["threads = 0", ">= 1"]),
    (["output.fields=['p']"], ["[output]", "fields", "rho", "conc"]),
    (["output.every=-1"], ["every = -1"]),
    (["fluid.nu.x=1"], ["fluid.nu", "not a table"]),
])
def test_bad_values_refused(sets, words, capsys, tmp_path):
    # a small box first: a case that sets domain.shape overrides it
    _refused(capsys, tmp_path, [WALLS, *_sets("domain.shape=[8, 8, 6]", *sets)], *words)


@pytest.mark.parametrize("sets, words", [
    (["sheet.excess_density=nan"], ["[sheet]", "excess_density = nan", "finite", "kg/m^3"]),
    (["sheet.excess_density=inf"], ["excess_density = inf"]),
    (["sheet.kappa_b=0"], ["kappa_b = 0", "> 0", "N m^2"]),
    (["sheet.kappa_s=-1"], ["kappa_s = -1", "> 0"]),
    (["sheet.thickness=inf"], ["thickness = inf"]),
    (["sheet.epsilon=x"], ["epsilon = 'x'", "finite number"]),
    (["sheet.omega=nan"], ["omega = nan"]),
    (["sheet.node_radius=-1e-4"], ["node_radius", ">= 0"]),
    (["sheet.reaction_offset_dx=3"], ["reaction_offset_dx = 3", "[0, 2]"]),
    (["sheet.coated_faces=3"], ["coated_faces = 3", "1 or 2"]),
    (["sheet.shear_bonds=1"], ["shear_bonds", "true or false"]),
    (["sheet.nodes=[2, 16]"], ["nodes", "two integers >= 3"]),
    (["sheet.nodes=16"], ["nodes = 16", "two integers"]),
    (["sheet.centre_xy=[nan, 1e-3]"], ["centre_xy", "two finite numbers"]),
    (["sheet.rates.CAT=-1e-6"], ["[sheet.rates]", "CAT = -1e-06", ">= 0"]),
    (["sheet.rates.CAT=nan"], ["CAT = nan"]),
    (["sheet.rates.GOX=1e-6"], ["GOX", "AP", "CAT", "UR"]),
    (["sheet.rates=5"], ["rates = 5", "table"]),
    (["sheet.patch=[{enzyme = 'CAT', i = [0, 1.5], j = [0, 15]}]"], ["i = [0, 1.5]", "integers"]),
    (["sheet.patch=[5]"], ["sheet.patch", "table"]),
    (["sheet.sample_every=nan"], ["sample_every = nan", "> 0"]),
    (["sheet.checkpoint_every=0"], ["checkpoint_every = 0", "> 0"]),
    (["sheet.snapshots=[-1]"], ["snapshots", ">= 0"]),
    (["sheet.snapshot_fields=1"], ["snapshot_fields = 1", '"sections"']),
    (['sheet.snapshot_fields="planes"'], ["snapshot_fields = 'planes'", '"sections"']),
    (["sheet.incompressible_advection=yes"], ["incompressible_advection", "true or false"]),
    (["domain.shape=[20, 42, 17]"], ["outside the box"]),     # found from the config, before the run
    (["sheet.node_radius=1e-9"], ["node_radius", "slip step"]),
])
def test_bad_sheet_values_refused(sets, words, capsys, tmp_path):
    _refused(capsys, tmp_path, [SHEET, *_sets(*sets)], *words)


def test_malformed_toml_names_the_file_and_line(capsys, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[domain]\nshape = [8, 8, 6]\ndx = = 1e-4\n")
    line = _refused(capsys, tmp_path, [str(bad)], "broken.toml", "not valid TOML", "line 3")
    assert "column" in line


@pytest.mark.parametrize("until", ["-3", "0", "nan", "inf"])
def test_until_must_be_positive(until, capsys, tmp_path):
    _refused(capsys, tmp_path, [WALLS, "--until", until], "--until", "> 0", "minutes")


def test_lighter_sheet_is_allowed():
    # rho_s < rho0 is physical (the sheet rises to the lid, whose Morse wall holds it)
    from fullsim.scene import build_simulation, load_scene
    cfg = load_scene(SHEET, ["sheet.excess_density=-0.001", "domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]",
                             'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]'])
    assert build_simulation(cfg).shape == (16, 16, 10)


def test_valid_tiny_scene_still_runs(capsys, tmp_path):
    out = tmp_path / "out"
    rc = cli.main(["run", WALLS, "--out", str(out), "--no-progress", "--until", "5",
                   *_sets("domain.shape=[8, 8, 6]", "scene.steps=5")])
    assert rc == 0, capsys.readouterr().err
    assert json.loads((out / "meta.json").read_text())["time_step"] == 5


def test_cavity_without_gravity_is_refused(capsys, tmp_path):
    _refused(capsys, tmp_path, ["cavity", *_sets("fluid.gravity=0")], "gravity = 0", "> 0")

"""Benchmark record format and the cavity scene's Nusselt output (quick); converged cavity (slow)."""
import json

import numpy as np
import pytest

from fullsim import cli
from fullsim.cavity import REFERENCE
from fullsim.tools import bench


def test_bench_case_record():
    rec, extra = bench.bench_case((10, 8, 6), "double", 1, reps=2)
    assert set(rec) == {"nx", "ny", "nz", "precision", "threads", "mlups", "roofline_mlups", "ratio"}
    assert rec["mlups"] > 0 and rec["roofline_mlups"] > 0
    assert np.isclose(rec["ratio"], rec["mlups"] / rec["roofline_mlups"])
    assert np.isclose(rec["roofline_mlups"], extra["bandwidth_GBs"] * 1e9 / 360 / 1e6)


def test_cavity_cli_writes_nusselt(tmp_path, capsys):
    rc = cli.main(["run", "cavity", "--set", "Ra=1e3", "--set", "domain.shape=[10,10,10]",
                   "--set", "scene.steps=300", "--out", str(tmp_path), "--no-progress"])
    assert rc == 0
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert "mean Nusselt number on the hot wall" in capsys.readouterr().out
    assert meta["nusselt_hot"] > 1.0 and meta["Ra"] == 1e3
    assert meta["lattice"]["species"]["T"]["beta"] < 0  # hot fluid is lighter


@pytest.mark.slow
@pytest.mark.parametrize("Ra, n", [(1e3, 32), (1e4, 32)])
def test_cavity_nusselt_against_tric2000(tmp_path, Ra, n):
    rc = cli.main(["run", "cavity", "--set", f"Ra={Ra}", "--set", f"domain.shape=[{n},{n},{n}]",
                   "--out", str(tmp_path), "--no-progress"])
    assert rc == 0
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["stopped_by"] == "converged"
    # steady: the same heat through both walls
    assert abs(meta["nusselt_hot"] - meta["nusselt_cold"]) < 1e-3 * meta["nusselt_hot"]
    assert abs(meta["nusselt_hot"] / REFERENCE["tric2000"][Ra] - 1) < 0.01


def test_cavity_size_follows_the_cell_peclet_limit():
    from fullsim.scene import build_simulation, load_scene
    from fullsim.units import SetupError
    assert build_simulation(load_scene("cavity", ["Ra=1e4"])).shape == (32, 32, 32)
    assert build_simulation(load_scene("cavity", ["Ra=1e5"])).shape == (48, 48, 48)
    with pytest.raises(SetupError, match="cell Peclet number u dx/D = 2.5"):
        build_simulation(load_scene("cavity", ["Ra=1e5", "cavity.n=32"]))

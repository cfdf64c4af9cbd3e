"""Scenes, overrides, bad input, and the CLI's outputs."""
import json
import re

import numpy as np
import pytest
from scipy.signal import find_peaks

from lubrication.cli import main
from lubrication.discretisation import Discretisation
from lubrication.model import Patch, SheetModel
from lubrication.scene import builtin_scenes, load_scene


def test_builtin_scenes():
    assert {"fig6", "fig7", "fig8", "figS5"} <= set(builtin_scenes())
    assert load_scene("fig6").times == (0.004, 0.008, 0.012)
    assert len(load_scene("figS5").runs) == 5


def test_overrides_reach_the_model_solver_and_times():
    s = load_scene("fig6", ["Ra=2", "B=1e-7", "D=0.3", "Q=0.4", "h0_over_H=0.2",
                            "cini_over_C0=3", "KM_over_C0=1e-6", "t_end=0.006",
                            "rtol=1e-8", "n_chamber=128"])
    m = s.runs[0][1]
    assert (m.Ra, m.B, m.D, m.Q, m.h0_over_H, m.cini_over_C0, m.KM_over_C0) == \
        (2, 1e-7, 0.3, 0.4, 0.2, 3, 1e-6)
    assert s.times == (0.004, 0.006) and s.solver.rtol == 1e-8 and s.n_chamber == 128


@pytest.mark.parametrize("override, words", [
    (["Ra=-1"], "Ra"), (["B=inf"], "B"), (["D=nan"], "D"),
    (["h0_over_H=1.0"], "h0_over_H"), (["h0_over_H=0"], "(0, 1)"),
    (["t_end=0"], "after the start"), (["t_end=-1"], "t_end"),
    (["sheet_end=1.2"], "fit in the chamber"),
    (["patches=[[0.1, 0.5]]"], "inside the sheet"),
    (["colour=3"], "unknown scene key"), (["solver.banana=1"], "unknown"),
    (["n_chamber=4"], "n_chamber"), (["n_chamber=100"], "chamber faces"),
    (["method=euler"], "method"),
])
def test_bad_input_is_rejected_with_the_parameter_named(override, words):
    def build():
        s = load_scene("fig6", override)
        for _, m in s.runs:
            Discretisation(m, s.n_chamber)

    with pytest.raises(ValueError, match=re.escape(words)):
        build()


def test_grid_too_coarse_for_a_patch():
    with pytest.raises(ValueError, match="too coarse"):
        Discretisation(SheetModel(patches=(Patch(0.5, 0.505),)), 256)


def test_cli_reports_bad_input_before_work(capsys):
    assert main(["run", "fig6", "--set", "Ra=-2", "--no-progress"]) == 2
    assert "Ra" in capsys.readouterr().err


def test_cli_fig8_writes_solution_and_shows_four_peaks(tmp_path):
    assert main(["run", "fig8", "--out", str(tmp_path), "--no-progress"]) == 0
    data = np.load(tmp_path / "solution.npz")
    for key in ("t", "x", "h", "xc", "c"):
        assert key in data
    assert data["h"].shape == (data["t"].size, data["x"].size)
    assert data["c"].shape == (data["t"].size, data["xc"].size)
    h = data["h"][-1]
    peaks, _ = find_peaks(h, prominence=0.2 * (h.max() - h.min()))
    assert len(peaks) == 4
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["status"] == "completed" and meta["solve_seconds"] > 0
    assert meta["model"]["B"] == 6e-8 and "numpy" in meta["versions"]
    assert (tmp_path / "profiles.png").stat().st_size > 0 and (tmp_path / "flow.png").exists()

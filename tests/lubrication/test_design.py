"""Inverse design in 1D (lubrication.design): twin tests (a hidden layout recovered from its own sheet) and
the target's checks."""
import json

import numpy as np
import pytest

import lubrication
from lubrication.cli import main
from lubrication.design import Design1D, load_target
from lubrication.discretisation import Discretisation
from lubrication.model import Patch

N = 64


def _scene():
    return lubrication.load_scene("fig6", {"n_chamber": N})


def _hidden(layout):
    sc = _scene()
    m = sc.model.replace(patches=tuple(Patch(a, b) for a, b in layout))
    s = lubrication.solve(m, N, [sc.times[-1]])
    return sc, s.h[-1], s.x


@pytest.mark.slow   # 0.5-2 min each; the one-patch command test below runs in the default suite
@pytest.mark.parametrize("layout", [[(0.30, 0.42), (0.55, 0.70)], [(0.25, 0.33), (0.45, 0.52), (0.62, 0.74)]],
                         ids=["2-patches", "3-patches"])
def test_a_hidden_layout_is_recovered_from_its_own_sheet(layout):
    """The sheet of a hidden layout at t_end as the target: the search finds a layout whose sheet matches it to
    1 % of the signal (the layout itself need not be unique; the sheet is what is asked)."""
    sc, h, _ = _hidden(layout)
    d = Design1D(sc.model, N, sc.times[-1], h, n_patches=len(layout), options=sc.solver)
    res = d.run(seed=1, maxiter=80, goal=1e-3)
    assert res.rms <= 0.01
    got = lubrication.solve(d.model_for_result(res), N, [sc.times[-1]]).h[-1]
    assert np.sqrt(np.mean((got - h) ** 2)) <= 0.01 * np.sqrt(np.mean((h - 1) ** 2))


def _write(path, **arrays):
    np.savez(path, **arrays)
    return path


def test_bad_targets_are_refused_by_name_before_any_solve(tmp_path):
    sc, h, x = _hidden([(0.3, 0.7)])
    ceiling = 1 / sc.model.h0_over_H
    xs = Discretisation(sc.model, N).x
    cases = {
        "no such file": tmp_path / "missing.npz",
        "it has no ['x']": _write(tmp_path / "a.npz", h=h),
        "not the scene's sheet grid": _write(tmp_path / "b.npz", h=h[:-1], x=x[:-1]),
        "non-finite": _write(tmp_path / "c.npz", h=np.where(np.arange(h.size) == 3, np.nan, h), x=x),
        "outside the chamber": _write(tmp_path / "d.npz", h=h + ceiling, x=x),
        "flat": _write(tmp_path / "e.npz", h=np.ones_like(h), x=x),
    }
    for words, path in cases.items():
        with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
            load_target(path, xs, ceiling)


def test_design_command_writes_a_runnable_scene(tmp_path):
    """One patch, hidden at [0.35, 0.6]: the command's design.toml runs as a scene and gives the target's sheet."""
    sc, h, x = _hidden([(0.35, 0.6)])
    target = _write(tmp_path / "t.npz", h=h, x=x)
    out = tmp_path / "d"
    assert main(["design", "fig6", "--set", f"n_chamber={N}", "--target", str(target), "--out", str(out),
                 "--maxiter", "40"]) == 0
    res = json.loads((out / "design.json").read_text())
    assert res["rms"] <= 0.01 and len(res["patches"]) == 1 and (out / "design.png").is_file()
    (label, sol), = lubrication.run_scene(str(out / "design.toml"))
    assert np.sqrt(np.mean((sol.h[-1] - h) ** 2)) <= 0.01 * np.sqrt(np.mean((h - 1) ** 2))


def test_free_keys_are_checked_against_the_models_range(tmp_path, capsys):
    sc, h, x = _hidden([(0.35, 0.6)])
    target = _write(tmp_path / "t.npz", h=h, x=x)
    assert main(["design", "fig6", "--set", f"n_chamber={N}", "--target", str(target), "--out",
                 str(tmp_path / "d"), "--free", "Ra=-1:2"]) == 2
    assert "Ra" in capsys.readouterr().err
    assert main(["design", "fig6", "--set", f"n_chamber={N}", "--target", str(target), "--out",
                 str(tmp_path / "d"), "--patches", "0"]) == 2

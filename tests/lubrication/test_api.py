"""The Python entry points: one solve for both geometries, options and overrides in the forms a script
gives them, physical units beside the dimensionless ones, plots, and a sweep from a plain script."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import lubrication as lub
from lubrication.params import PhysicalParameters


def test_the_quickstart_runs_and_its_options_may_be_a_dict():
    scene = lub.load_scene("fig6")
    a = lub.solve(scene.model, 64, [0.004], {"rtol": 1e-7})
    b = lub.solve(scene.model, 64, [0.004], lub.SolverOptions(rtol=1e-7))
    assert a.status == "completed" and np.array_equal(a.h, b.h)
    with pytest.raises(ValueError, match=r"unknown solver option\(s\) \['rtl'\]; allowed: .*'rtol'"):
        lub.solve(scene.model, 64, [0.004], {"rtl": 1e-7})
    with pytest.raises(TypeError, match="SolverOptions, a dict"):
        lub.solve(scene.model, 64, [0.004], "cvode")


def test_overrides_as_a_list_a_dict_or_one_string():
    """load_scene('fig6', 'Ra=2') once took the string for a list of characters ("--set 'R'")."""
    for sets in (["Ra=2.5"], {"Ra": 2.5}, "Ra=2.5"):
        assert lub.load_scene("fig6", sets).model.Ra == 2.5
    assert lub.load_scene("fig6", {"patches": [[0.3, 0.5]]}).model.patches[0].start == 0.3
    with pytest.raises(TypeError, match="KEY=VALUE"):
        lub.load_scene("fig6", [("Ra", 2.5)])


def test_one_solve_for_the_plate_with_the_same_signature():
    scene = lub.load_scene("fig2b-2d", {"n": 32})
    sol = lub.solve(scene.model, scene.n, [0.0005])
    assert isinstance(sol, lub.PlateSolution) and sol.status == "completed"
    assert sol.h.shape[1:] == (sol.x.size, sol.y.size)
    fig = sol.plot()
    assert len(fig.axes) >= 2


def test_physical_time_and_lengths_follow_the_time_scale():
    """time_s = t~ tau_Ra with tau_Ra = 24 mu L^2 / (rho g beta C0 h0^2 H) (Table 3), x_m = x L, h_m = h h0."""
    scene = lub.load_scene("fig6")
    sol = lub.solve(scene.model, 64, [0.004, 0.008])
    ds = sol.to_xarray(physical=scene.physical, time_scale=scene.time_scale)
    p = PhysicalParameters()
    C0 = p.r * p.L**2 / p.D
    tau = 24 * p.mu * p.L**2 / (p.rho * p.g * p.beta * C0 * p.h0**2 * p.H)
    np.testing.assert_allclose(ds["time_s"].values, sol.t * tau, rtol=1e-12)
    np.testing.assert_allclose(ds["x_m"].values, sol.x * p.L, rtol=1e-12)
    np.testing.assert_allclose(ds["h_m"].values, sol.h * p.h0, rtol=1e-12)
    assert ds["time_s"].attrs["units"] == "s" and "time_s" not in sol.to_xarray()


def test_the_profiles_plot_has_both_panels():
    sol = lub.solve(lub.load_scene("fig6").model, 64, [0.004, 0.008])
    fig = sol.plot()
    assert [a.get_ylabel() for a in fig.axes] == ["depletion c~", "sheet height h~"]
    assert len(fig.axes[1].lines) == sol.t.size - 1


def test_a_sweep_from_a_plain_script_returns_a_table(tmp_path):
    """No `if __name__ == "__main__":` guard: the sweep runs on threads in the script's own process."""
    script = tmp_path / "study.py"
    script.write_text(textwrap.dedent(f"""
        import lubrication as lub
        df = lub.sweep("fig6", {{"Ra": [0.5, 1.0]}}, sets={{"n_chamber": 64, "t_end": 0.002}},
                       out={str(tmp_path / "sw")!r}, workers=1)
        print(type(df).__name__, len(df), sorted(df["Ra"]))
    """))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip().splitlines()[-1] == "DataFrame 2 [0.5, 1.0]"
    assert (tmp_path / "sw" / "results.csv").is_file()

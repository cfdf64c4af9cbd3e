"""The perf tool times the coupled step and its parts on a small scene."""
from fullsim.tools import perf


def test_perf_measures_the_coupled_step_and_its_parts():
    sets = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", 'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
            "scene.threads=1"]
    r = perf.measure("fig1c", 4, sets, repeats=1, python_step=True)
    assert r["jitted"] and r["ms_per_step"] > 0 and r["python_ms_per_step"] > 0
    assert set(r["parts_ms_per_step"]) == {"lbm", "adr", "ibm", "chemistry"}
    assert r["coupled_mlups"] > 0 and r["projected_wall_min_per_390_sim_min"] > 0
    assert "breakdown" in perf.report(r)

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


def test_caption_table_projects_each_scene_over_its_own_duration(capsys):
    sets = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", 'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
            "scene.threads=1"]
    args = ["fig1d,fig3d", "--caption-table", "--steps", "4", "--repeats", "1"]
    assert perf.main(args + [a for s in sets for a in ("--set", s)]) == 0
    rows = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| fig")]
    got = {ln.split("|")[1].strip(): ln.split("|") for ln in rows}
    # fig1d's caption is at 320 min, fig3d's at 236 min (the scene files' durations), dt = 1.67e-2 s
    assert got["fig1d"][4].strip() == "320" and got["fig3d"][4].strip() == "236"
    for cells in got.values():
        steps, ms, wall = int(cells[5]), float(cells[6]), float(cells[7])
        # the table rounds wall to 0.1 min and ms to 0.001: the projection holds to those two roundings
        assert abs(wall - steps * ms / 6e4) <= 0.05 + steps * 0.0005 / 6e4 + 1e-9


def test_versus_alternates_two_runs_that_differ_only_by_the_extra_settings():
    sets = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]", 'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]',
            "scene.threads=1"]
    r = perf.versus("fig2b", 3, sets, ["domain.species_every=4"], repeats=3)
    assert len(r["a_runs"]) == len(r["b_runs"]) == 3 and r["speedup_paired"] > 0
    assert "species_every=4" in perf.versus_report(r)

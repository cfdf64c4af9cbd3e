"""The figure script: every lubrication figure and Table 4; Figs 1-4 and the 3D columns of
Figs 6, 8 only from results on disk, with what is missing reported, never drawn."""
import json
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from paper_figs import three_d
from paper_figs.make import main

NODES = {"fig1c": (16, 16), "fig1d": (16, 16), "fig2b": (16, 16), "fig2c": (16, 16), "fig2d": (16, 16)}


def _synthetic_snapshot(path, nodes, minutes, with_nodes=True, with_K=True):
    """A dome on the node grid (lattice units), written as fullsim's snapshot files are."""
    n_i, n_j = nodes
    i, j = np.meshgrid(np.arange(n_i), np.arange(n_j), indexing="ij")
    x, y = 6.0 + 1.5 * i, 6.0 + 1.5 * j
    z = 1.56 + 3.0 * np.exp(-((x - x.mean()) ** 2 + (y - y.mean()) ** 2) / 50.0)
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    arrays = {"positions": pos, "time_s": np.array(60.0 * minutes)}
    if with_nodes:
        arrays["nodes"] = np.array(nodes)
    if with_K:
        from fullsim.sheet.diagnostics import gaussian_curvature
        arrays["gaussian_curvature"] = gaussian_curvature(pos, n_i, n_j)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays)


def _synthetic_profiles(path):
    """A profiles file as --rerun-3d writes it, with made-up curves (this test's tmp dir only)."""
    x = np.linspace(0.01, 0.99, 42)
    xs = np.linspace(0.3, 0.7, 16)
    curves = [{"t": t, "tri_c": (x, t * np.exp(-((x - 0.5) / 0.15) ** 2)),
               "tri_h": (xs, -t * np.cos(6 * xs)), "tri_dh": (xs, t * np.sin(6 * xs))}
              for t in (0.004, 0.008, 0.012)]
    info = {"pair": "fig6", "scene_3d": "fig2b", "tau_s": 2073.0, "C0": 55.9, "dt_3d_s": 0.0167,
            "sets_3d": ["a=1"], "times": [{"time_s_3d": 2073.0 * cv["t"]} for cv in curves]}
    return three_d.save_profiles(path, info, curves)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """One run of the whole default command on results holding Figs 1, 2 and the fig6
    profiles, not Figs 3, 4 or the fig8 profiles."""
    import contextlib
    import io

    root = tmp_path_factory.mktemp("pf")
    results, out = root / "results", root / "out"
    for fig in ("fig1", "fig2"):
        for _, scene, minutes in three_d.FIGS_3D[fig]:
            # fig1d: no node grid and no curvature in the file: from the scene and the positions
            full = scene != "fig1d"
            _synthetic_snapshot(results / scene / three_d.snapshot_name(minutes), NODES[scene], minutes,
                                with_nodes=full, with_K=full)
    _synthetic_profiles(three_d.profiles_path(results, "fig6"))
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["--out", str(out), "--results", str(results)])
    return rc, out, results, buf.getvalue()


def test_lubrication_figures_and_table4(made):
    rc, out, _, _ = made
    assert rc == 4     # Figs 3, 4 and the fig8 column are missing: drawn what it could, and said so
    assert "tau_Ra" in (out / "table4.txt").read_text()
    md = (out / "table4.md").read_text()
    assert "| tau_Ra |" in md and "2.14e-07 (2.1e-07)" in md
    for name in ("fig6", "fig7", "fig8", "figS5"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    for name in ("fig6", "fig7", "fig8"):
        assert (out / name / "profiles.png").exists()
        assert np.load(out / name / "solution.npz")["h"].ndim == 2
    assert (out / "fig7" / "flow.png").exists()
    assert (out / "figS5" / "sweep.png").exists()
    assert len(list((out / "figS5").glob("h0=*/solution.npz"))) == 5


def test_3d_figures_drawn_from_results_and_missing_ones_reported(made):
    rc, out, results, log = made
    assert rc == 4
    assert (out / "fig1.png").exists() and (out / "fig2.png").exists()
    assert not (out / "fig3.png").exists() and not (out / "fig4.png").exists()
    for _, scene, minutes in three_d.FIGS_3D["fig3"] + three_d.FIGS_3D["fig4"]:
        line = next(ln for ln in log.splitlines() if scene + "/" + three_d.snapshot_name(minutes) in ln)
        assert "skipped" in line and f"--rerun-3d {scene}" in line and f"fullsim run {scene}" in line
    assert "skipped (3D results missing" in log and "fig3.png, fig4.png" in log
    # the fig8 profiles are missing: named, and its figure keeps the lubrication column only
    assert str(three_d.profiles_path(results, "fig8")) in log
    assert str(three_d.profiles_path(results, "fig6")) not in log


def _fig7_solution():
    from lubrication.scene import load_scene
    from lubrication.solvers import solve

    scene = load_scene("fig7")
    model = scene.runs[0][1]
    return scene, model, solve(model, scene.n_chamber, scene.times, scene.solver)


def _panels(fig):
    """The lettered panels (not colour bars or twin axes)."""
    return [ax for ax in fig.axes if ax.get_title(loc="left")[:1] == "("]


def test_fig7_has_the_six_panels_and_streamlines_not_psi_contours():
    from matplotlib.collections import LineCollection
    from matplotlib.contour import ContourSet

    from paper_figs.lubrication_figs import fig7

    fig = fig7(*_fig7_solution())
    panels = _panels(fig)
    assert [ax.get_title(loc="left")[:3] for ax in panels] == ["(a)", "(b)", "(c)", "(d)", "(e)", "(f)"]
    assert "Ra = 1" in fig.get_suptitle() and "B = 2.1e-07" in fig.get_suptitle()
    above, below = panels[2], panels[4]
    for ax in (above, below):
        # the line at x/L = 0.5 and the bump were the psi = 0 level of a contour plot of psi
        assert not any(isinstance(a, ContourSet) for a in ax.get_children())
        assert any(isinstance(a, LineCollection) and len(a.get_segments()) > 50 for a in ax.collections)
    assert below.get_ylim()[1] < 0.2      # the gap's height stretched: z/H up to about h0/H


def _grid(symmetrise):
    from lubrication.discretisation import Discretisation
    from lubrication.flow import reconstruct_flow
    from lubrication.plotting import flow_on_grid

    scene, model, sol = _fig7_solution()
    h, c = sol.h[-1], sol.c[-1]
    if symmetrise:   # exactly mirror-symmetric input: the drawing pipeline must keep it to round-off
        h, c = 0.5 * (h + h[::-1]), 0.5 * (c + c[::-1])
    flow = reconstruct_flow(Discretisation(model, scene.n_chamber), h, c)
    return flow, flow_on_grid(flow, model.h0_over_H)


# symmetric input: round-off only, ~1e-7 of max|w| after the eps/dx^5 of the h_xxxxx difference in
# eqn (18) and one more 1/dx for w = -psi_x; the solver's h~ and c~ are symmetric to its rtol 1e-6
@pytest.mark.parametrize("symmetrise, tol", [(True, 1e-6), (False, 1e-5)])
def test_gridded_flow_is_mirror_symmetric_about_the_middle(symmetrise, tol):
    _, g = _grid(symmetrise)
    np.testing.assert_allclose(g.x + g.x[::-1], 1.0, atol=1e-14)
    for key, sign in (("u_above", -1), ("w_above", 1), ("u_below", -1), ("w_below", 1)):
        a = getattr(g, key)
        mask = a.mask | a.mask[:, ::-1]
        if symmetrise:
            assert np.array_equal(a.mask, a.mask[:, ::-1]), key
        d = np.where(mask, 0.0, a.data)
        # u(x) = -u(1 - x), w(x) = w(1 - x)
        assert np.abs(d - sign * d[:, ::-1]).max() <= tol * np.abs(d).max(), key


def test_gridded_flow_is_continuous_across_the_middle_and_matches_the_columns():
    flow, g = _grid(False)
    mid = g.x.size // 2                 # columns mid - 1 and mid straddle x/L = 0.5
    for key in ("u_above", "w_above", "u_below", "w_below"):
        d = getattr(g, key).filled(np.nan)
        jump = np.abs(d[:, mid] - d[:, mid - 1])
        neighbours = np.maximum(np.abs(d[:, mid - 1] - d[:, mid - 2]), np.abs(d[:, mid + 1] - d[:, mid]))
        ok = np.isfinite(jump) & np.isfinite(neighbours)
        assert np.all(jump[ok] <= 1.5 * neighbours[ok] + 1e-12 * np.nanmax(np.abs(d))), key
    # the resampling reproduces the reconstruction's own columns to round-off (exact degree in z)
    from lubrication.plotting import _resample

    e = g.e
    for key, z in (("u_above", flow.z_above), ("w_above", flow.z_above),
                   ("u_below", flow.z_below), ("w_below", flow.z_below)):
        lo, hi = e * z[:, 0], e * z[:, -1]
        for i in (0, 3, mid, g.x.size - 1):
            col = _resample(flow, key, lo, hi, e * z[i])[:, i]
            ref = getattr(flow, key)[i]
            np.testing.assert_allclose(col, ref, rtol=0, atol=1e-9 * np.abs(getattr(flow, key)).max(), err_msg=key)


def test_fig6_draws_the_3d_column_from_a_profiles_file(tmp_path):
    from lubrication.scene import load_scene
    from lubrication.solvers import solve
    from paper_figs.lubrication_figs import fig6_or_8

    scene = load_scene("fig6", ["solver.rtol=1e-4"])
    model = scene.runs[0][1]
    sol = solve(model, scene.n_chamber, scene.times, scene.solver)
    tri, desc = three_d.load_profiles(_synthetic_profiles(tmp_path / "p.npz"))
    assert tri["c_tilde"].shape == (3, 42) and tri["h_chem"].shape == (3, 16)
    assert "fig2b" in desc and "2073" in desc
    two = _panels(fig6_or_8("fig6", scene, model, sol, 2073.0, tri, desc))
    one = _panels(fig6_or_8("fig6", scene, model, sol, 2073.0, None, missing="X"))
    assert len(two) == 6 and sum("3D" in ax.get_title(loc="left") for ax in two) == 3
    assert len(one) == 3 and not any("3D" in ax.get_title(loc="left") for ax in one)


def test_snapshot_lookup_and_bad_snapshots(tmp_path):
    assert three_d.snapshot_name(390) == "snapshot_00390.00min.npz"
    assert three_d.find_snapshot(tmp_path, "fig1c", 390.0) is None
    _synthetic_snapshot(tmp_path / "fig1c" / "snapshot_00389.98min.npz", (16, 16), 389.98)
    assert three_d.find_snapshot(tmp_path, "fig1c", 390.0).name == "snapshot_00389.98min.npz"
    assert three_d.find_snapshot(tmp_path, "fig1c", 320.0) is None
    bad = tmp_path / "fig2b" / three_d.snapshot_name(390)
    _synthetic_snapshot(bad, (8, 8), 390.0, with_nodes=False)
    with pytest.raises(ValueError, match="16 x 16 nodes"):
        three_d.load_snapshot(bad, {"sheet": {"nodes": [16, 16]}})


def test_caption_times_are_the_scenes_durations():
    from fullsim.scene import load_scene
    from paper_figs.make import SCENES_3D

    panels = [p for ps in three_d.FIGS_3D.values() for p in ps]
    assert sorted(s for _, s, _ in panels) == sorted(SCENES_3D)
    for _, scene, minutes in panels:
        cfg = load_scene(scene)
        assert cfg["scene"]["duration"] == 60.0 * minutes
        assert minutes in cfg["sheet"]["snapshots"]


def test_rerun_3d_runs_scenes_and_pairs(tmp_path, monkeypatch):
    import validation.compare

    calls, pairs = [], []

    class FakeRun:                       # a run that ends at once with status 0
        returncode = 0

        def __init__(self, cmd):
            calls.append(cmd)

        def poll(self):
            return 0

    monkeypatch.setattr(three_d.subprocess, "Popen", FakeRun)

    def fake_pair(pair, sets=(), passive=True):
        pairs.append(pair)
        assert list(sets) == ["domain.dt=0.00167"]   # the profiles are made at the paper's dt
        x = np.linspace(0, 1, 5)
        flow = {"x": x, "z": x[:3], "ux": np.ones((5, 3)), "uz": np.zeros((5, 3)), "depletion": np.ones((5, 3))}
        return ({"pair": pair, "times": [{"time_s_3d": 8.0}], "C0": 2.0, "h0_3d_lu": 1.5},
                [{"t": 0.004, "tri_c": (x, x), "tri_h": (x, x)}], (SimpleNamespace(flow=flow), None))

    monkeypatch.setattr(validation.compare, "compare_pair", fake_pair)
    assert three_d.rerun_3d(tmp_path, ["fig2b", "fig8"]) == 0
    (cmd,) = calls
    assert cmd[cmd.index("run") + 1] == "fig2b" and cmd[cmd.index("--out") + 1] == str(tmp_path / "fig2b")
    assert "--set" not in cmd                    # the scene's own duration: its caption time
    assert pairs == ["fig8"]
    tri, _ = three_d.load_profiles(three_d.profiles_path(tmp_path, "fig8"))
    assert "h_chem" not in tri and tri["time_s"].tolist() == [8.0]
    # the flow plane of the last time, and what (c) of Figs 6 / 8 needs to draw it
    assert tri["flow_ux"].shape == (5, 3) and float(tri["C0"]) == 2.0 and float(tri["h0_over_H"]) == 0.5
    assert json.loads(str(np.load(three_d.profiles_path(tmp_path, "fig8"))["meta"]))["pair"] == "fig8"
    assert main(["--rerun-3d", "nonsense", "--out", str(tmp_path)]) == 2


def test_bad_3d_budget_is_refused(capsys):
    assert main(["--with-3d", "-1"]) == 2
    assert "--with-3d" in capsys.readouterr().err


def test_3d_minutes_are_simulated_minutes(tmp_path, monkeypatch):
    # --with-3d MINUTES is simulated time: it becomes scene.duration in seconds, not the
    # wall-clock --until of `python -m fullsim run`
    from paper_figs import make
    calls = []
    monkeypatch.setattr(make.subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    assert make.make_3d(tmp_path, 2.5, scenes=("fig2b",)) == 0
    (cmd,) = calls
    assert "--until" not in cmd and cmd[cmd.index("--set") + 1] == "scene.duration=150.0"


def test_rerun_3d_resumes_an_unfinished_run_and_reruns_a_finished_one(tmp_path):
    cut = tmp_path / "fig2c"              # cut off after a checkpoint: no meta.json
    cut.mkdir()
    (cut / "checkpoint.npz").write_bytes(b"")
    until = tmp_path / "fig2d"            # stopped by --until
    until.mkdir()
    (until / "checkpoint.npz").write_bytes(b"")
    (until / "meta.json").write_text(json.dumps({"stopped_by": "until"}))
    done = tmp_path / "fig2b"             # reached its end
    done.mkdir()
    (done / "checkpoint.npz").write_bytes(b"")
    (done / "meta.json").write_text(json.dumps({"stopped_by": "steps"}))
    for d in (cut, until):
        cmd = three_d.scene_command(tmp_path, d.name)
        assert cmd[cmd.index("--resume") + 1] == str(d)
    assert "--resume" not in three_d.scene_command(tmp_path, "fig2b")
    assert "--resume" not in three_d.scene_command(tmp_path, "fig3b")      # nothing there yet
    cmd = three_d.scene_command(tmp_path, "fig2c", until=45.0)
    assert cmd[cmd.index("--until") + 1] == "45" and "--resume" in cmd
    assert "--until" not in three_d.scene_command(tmp_path, "fig2c")


def test_run_all_keeps_jobs_running_and_returns_the_worst_code(monkeypatch):
    cmds = [[sys.executable, "-c", f"import sys, time; time.sleep(0.2); sys.exit({rc})"] for rc in (0, 3, 0)]
    assert three_d.run_all(cmds, jobs=2) == 3
    with pytest.raises(ValueError, match="jobs"):
        three_d.run_all(cmds, jobs=0)
    alive, most = [], []

    class Run:                           # ends on its third poll
        def __init__(self, cmd):
            self.polls, self.returncode = 0, None
            alive.append(self)
            most.append(len(alive))

        def poll(self):
            self.polls += 1
            if self.polls >= 3:
                self.returncode = 0
                if self in alive:
                    alive.remove(self)
            return self.returncode

    monkeypatch.setattr(three_d.subprocess, "Popen", Run)
    monkeypatch.setattr(three_d.time, "sleep", lambda s: None)
    for jobs in (1, 2, 3):
        most.clear()
        assert three_d.run_all([["x"]] * 5, jobs=jobs) == 0
        assert max(most) == jobs and len(most) == 5      # never more than `jobs` at once, all five run


def test_a_movie_per_scene_with_the_flow_where_recorded(tmp_path):
    from fullsim.sheet.diagnostics import gaussian_curvature

    results, gifs = tmp_path / "results", tmp_path / "gifs"
    d = results / "fig2b"
    d.mkdir(parents=True)
    n, nx, nz = 8, 24, 10
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    for k, minutes in enumerate((30.0, 60.0, 90.0)):
        x, y = 6.0 + 1.5 * i, 6.0 + 1.5 * j
        z = 3.0 + k * np.exp(-((x - x.mean()) ** 2 + (y - y.mean()) ** 2) / 20.0)
        pos = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
        name = three_d.snapshot_name(minutes)
        np.savez(d / name, positions=pos, time_s=60.0 * minutes, time_step=1000 * (k + 1),
                 gaussian_curvature=gaussian_curvature(pos, n, n))
        if k > 0:        # the first snapshot without its mid-planes
            rng = np.random.default_rng(k)
            np.savez(d / name.replace("snapshot_", "sections_"), shape=np.array([nx, nx, nz]),
                     y_mid_velocity=1e-6 * rng.standard_normal((3, nx, nz)),
                     x_mid_velocity=1e-6 * rng.standard_normal((3, nx, nz)), species=np.array(["H2O2"]),
                     y_mid_conc=rng.uniform(90, 94, (1, nx, nz)), x_mid_conc=rng.uniform(90, 94, (1, nx, nz)))
    meta = {"units": {"dx": 1e-4, "dt": 0.0167, "rho0": 1000.0},
            "config": {"sheet": {"nodes": [n, n]}, "domain": {"shape": [nx, nx, nz], "dx": 1e-4}},
            "sheet": {"nodes": [n, n], "patches": []}, "lattice": {"species": {}}}
    (d / "meta.json").write_text(json.dumps(meta))
    done = dict(three_d.make_movies(results, gifs, scenes=["fig2b", "fig2c"]))
    assert "3 frames (2 with the flow)" in done["fig2b"] and "no snapshots" in done["fig2c"]
    import imageio.v3 as iio
    g = iio.imread(gifs / "fig2b.gif", index=None)
    assert g.shape == (3, 240, 320, 3)
    assert (d / "movie.mp4").stat().st_size > 1000


def test_without_a_results_folder_it_stops_before_any_work_and_names_results(tmp_path, capsys):
    """From outside a checkout (no docs/results there) the command once drew the 1D figures, skipped Figs
    1-4 and exited 0, suggesting --rerun-3d (hours a scene) rather than --results."""
    assert main(["--out", str(tmp_path / "o"), "--results", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "--results" in err and "docs/results" in err
    assert not (tmp_path / "o").exists()

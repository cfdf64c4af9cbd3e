"""Bad input to the command lines: a clear error, exit code 2, and nothing run or written."""
import subprocess
import sys

import pytest

from lubrication.cli import main as lub_main


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=300, cwd=cwd)


@pytest.mark.parametrize("cmd", [["lubrication", "run", "fig6"], ["lubrication", "sweep", "fig6", "--grid", "Ra=1,2"],
                                 ["fullsim", "run", "fig2b"], ["lubrication", "bench", "--quick"]])
def test_out_naming_a_file_is_refused_before_any_work(tmp_path, cmd):
    f = tmp_path / "taken.txt"
    f.write_text("mine")
    r = _run(*cmd, "--out", str(f), cwd=tmp_path)
    assert r.returncode == 2, r.stderr[-1500:]
    assert "is a file: give a folder" in r.stderr and "Traceback" not in r.stderr
    assert f.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["taken.txt"]


def test_params_names_the_unknown_key_and_the_allowed_ones(capsys):
    assert lub_main(["params", "--set", "hzero=1"]) == 2
    err = capsys.readouterr().err
    assert "['hzero']: not a physical parameter" in err and "'h0'" in err and "unexpected keyword" not in err


def test_workers_zero_is_refused(tmp_path):
    r = _run("lubrication", "sweep", "fig6", "--grid", "Ra=1,2", "--workers", "0", "--out", str(tmp_path / "s"),
             cwd=tmp_path)
    assert r.returncode == 2 and "--workers 0 is not allowed: it must be an integer >= 1" in r.stderr
    assert not (tmp_path / "s").exists()


def test_run_help_lists_the_scenes_and_the_set_keys(capsys):
    with pytest.raises(SystemExit):
        lub_main(["run", "--help"])
    out = capsys.readouterr().out
    assert "fig6" in out and "fig2b-2d" in out and "cini_over_C0" in out and "rtol" in out
    from fullsim.cli import main as fs_main
    with pytest.raises(SystemExit):
        fs_main(["run", "--help"])
    out = capsys.readouterr().out
    assert "fig4d" in out and "species.H2O2.C_init" in out


def test_the_first_3d_step_says_it_is_compiling(tmp_path, capfd):
    """The first run on a machine sits a minute in the first step: a line says why before it."""
    import fullsim
    cfg = fullsim.load_scene("lift", {"domain.shape": [12, 12, 8], "sheet.nodes": [4, 4], "sheet.snapshots": [],
                                      "scene.steps": 3, "scene.threads": 1})
    fullsim.run(cfg, progress=True)
    assert "compiling the 3D step (the first run on a machine" in capfd.readouterr().err


def test_shape_help_gives_the_scenes_rest_height(capsys):
    from fullsim.sheet import shape
    with pytest.raises(SystemExit):
        shape.main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "3.0 for the built-in scenes" in out and "--json" in out

"""The figure script writes every lubrication figure and Table 4."""
import numpy as np

from paper_figs.make import main


def test_lubrication_figures_and_table4(tmp_path):
    assert main(["--out", str(tmp_path)]) == 0
    assert "tau_Ra" in (tmp_path / "table4.txt").read_text()
    for name in ("fig6", "fig7", "fig8"):
        assert (tmp_path / name / "profiles.png").exists()
        assert np.load(tmp_path / name / "solution.npz")["h"].ndim == 2
    assert (tmp_path / "fig7" / "flow.png").exists()
    assert (tmp_path / "figS5" / "sweep.png").exists()
    assert len(list((tmp_path / "figS5").glob("h0=*/solution.npz"))) == 5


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

"""Smoke test of the whole comparison on a tiny budget (t~ = 2e-5: a few 3D steps)."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from validation.cli import main
from validation.compare import PAIRS, compare_pair, write_report


def test_compare_pair_tiny_budget(tmp_path):
    info, curves, (tri, pas) = compare_pair("fig6", [2e-5])
    row = info["times"][0]
    assert row["step_3d"] == tri.steps[0] == 2        # 2e-5 * tau_Ra / dt = 2.5 -> 2 steps
    assert info["tau_s"] == pytest.approx(2.07e3, rel=5e-3)
    assert info["c_ini_3d"] == 55.6                           # pinned by the pair, not the scene file
    assert info["sets_3d"][:len(PAIRS["fig6"].sets_3d)] == list(PAIRS["fig6"].sets_3d)
    c = row["c_tilde"]
    assert c["amplitude_a"] > 0 and c["amplitude_b"] > 0      # both models deplete H2O2 on the patch
    assert 0.3 < c["integral_ratio_b_over_a"] < 3.0           # same reaction rates within the layout differences
    assert pas.c[0].max() == pytest.approx(0.0, abs=1e-9)      # passive control: no reaction
    assert np.isfinite(tri.h[0]).all()
    report = {"quick": True, "pairs": {"fig6": info}, "dt_study": {}, "total_wall_s": 0.0}
    write_report(report, tmp_path)
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert data["pairs"]["fig6"]["times"][0]["t_tilde"] == 2e-5
    assert "| c~ |" in (tmp_path / "comparison.md").read_text()


def test_bad_pair_and_times_refused():
    with pytest.raises(ValueError, match="pair"):
        compare_pair("fig99", [0.004])
    with pytest.raises(ValueError, match="t_tilde"):
        compare_pair("fig6", [-1.0])


def test_cli_refuses_unknown_pair(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--pairs", "fig5"])
    assert "fig5" in capsys.readouterr().err


def test_pairs_are_the_papers():
    assert PAIRS["fig6"].three_d == "fig2b" and PAIRS["fig6"].t_tilde == (0.004, 0.008, 0.012)
    assert PAIRS["fig8"].three_d == "fig4b" and PAIRS["fig8"].t_tilde == (0.004,)


@pytest.mark.slow
def test_quick_comparison_runs(tmp_path):
    assert main(["compare", "--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert set(data["pairs"]) == {"fig6", "fig8"}
    assert (tmp_path / "compare_fig8.png").stat().st_size < 300_000


def test_the_reference_runs_at_the_papers_dt_and_quick_says_it_does_not(tmp_path, monkeypatch):
    from validation import compare

    seen = {"pair": [], "study": []}

    def fake_pair(pair, ts, sets=(), threads=1, passive=True):
        seen["pair"].append(list(sets))
        return {}, [], (SimpleNamespace(flow={}), None)

    monkeypatch.setattr(compare, "compare_pair", fake_pair)
    monkeypatch.setattr(compare, "plot_pair", lambda *a: None)
    monkeypatch.setattr(compare, "dt_study", lambda pair, ts, f, ref, threads=1: seen["study"].append(f) or {})
    monkeypatch.setattr(compare, "write_report", lambda report, out: None)
    monkeypatch.setattr(compare, "save_profiles", lambda path, info, curves, flow: path)
    full = compare.run_comparison(tmp_path, pairs=("fig6",))
    assert seen["pair"] == [["domain.dt=0.00167"]] and seen["study"] == [10.0, 0.5]
    assert "paper's" in full["reference_dt"]
    quick = compare.run_comparison(tmp_path, quick=True, pairs=("fig6",))
    assert seen["pair"][-1] == [] and seen["study"] == [10.0, 0.5]
    assert "--quick" in quick["reference_dt"]

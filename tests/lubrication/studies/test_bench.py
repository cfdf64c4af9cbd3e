"""The work-precision bookkeeping (timings themselves are measured, not tested)."""
from pathlib import Path

from lubrication.model import SheetModel
from lubrication.options import SolverOptions
from lubrication.solvers import solve
from lubrication.studies.bench import _errors, _fastest, _write


def test_error_measure_is_zero_against_itself_and_positive_for_a_looser_run():
    ref = solve(SheetModel(), 128, [0.006, 0.012], SolverOptions(rtol=1e-10, atol=1e-14))
    loose = solve(SheetModel(), 128, [0.006, 0.012], SolverOptions(rtol=1e-4, atol=1e-7))
    assert _errors(ref, ref) == (0.0, 0.0)
    eh, ec = _errors(loose, ref)
    assert 1e-8 < eh < 1 and 1e-10 < ec < 1


def test_fastest_picks_the_cheapest_run_within_the_error_level(tmp_path: Path):
    pts = [dict(case="a", method="m1", err=1e-3, seconds=1.0, status="completed"),
           dict(case="a", method="m1", err=1e-5, seconds=3.0, status="completed"),
           dict(case="a", method="m2", err=1e-4, seconds=2.0, status="completed"),
           dict(case="a", method="m3", err=1e-6, seconds=0.5, status="failed")]
    assert _fastest(pts, "a", 1e-3) == {"m1": 1.0, "m2": 2.0}
    assert _fastest(pts, "a", 1e-5) == {"m1": 3.0}
    full = [dict(p, method=m, n_chamber=64, rtol=1e-6, err_h=p["err"], err_c=p["err"],
                 seconds_min=p["seconds"], seconds_max=p["seconds"], repeats=5, nfev=1,
                 njev=1, steps=1) for p, m in zip(pts, ["cvode-band", "cvode-band", "scipy-bdf",
                                                        "ida-band"])]
    _write(tmp_path, full, [], 0.1)
    text = (tmp_path / "summary.md").read_text()
    assert "| 1e-03 | cvode-band | 1.0000 | cvode-band | 2.0 |" in text
    assert (tmp_path / "points.csv").exists() and (tmp_path / "work_precision.png").exists()


def test_the_quick_bench_is_a_small_study_with_every_output(tmp_path: Path):
    """bench --quick (once still running after 150 s): two cases, our three solvers and scipy's BDF, two
    tolerances, and the same outputs as the full study; the spatial order comes from three grids."""
    from lubrication.studies import bench
    res = bench.run_bench(tmp_path, quick=True, log=lambda s: None)
    pts = res["points"]
    assert {p["case"] for p in pts} == {"fig6", "fig8"}
    assert {p["method"] for p in pts} == {"cvode-band", "cvode-sparse", "ida-band", "scipy-bdf"}
    assert {p["rtol"] for p in pts} == {1e-4, 1e-7} and len(pts) <= 16
    assert all(p["repeats"] <= 2 for p in pts)
    assert {r["case"] for r in res["spatial"]} <= {"fig6", "fig8"} and len(res["spatial"]) <= 4
    assert all(p["err"] < 1e-2 for p in pts if p["rtol"] == 1e-7)
    assert any(tmp_path.glob("*.md")) and any(tmp_path.glob("*.png"))

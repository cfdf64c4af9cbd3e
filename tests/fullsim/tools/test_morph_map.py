"""The morphing map: labels at T - 60 and T from a sweep's snapshots, held, table and picture."""
import csv
import json

import numpy as np
import pytest

from fullsim.tools import morph_map
from tests.fullsim.sheet.test_shape import square


def _sweep(tmp_path, points):
    """A sweep folder as `python -m fullsim sweep` leaves it, with analytic sheets as snapshots."""
    d = tmp_path / "map"
    (d / "runs").mkdir(parents=True)
    (d / "sweep.json").write_text(json.dumps({"kind": "fullsim", "scene": "fig2b", "sets": ["domain.dt=3.34e-2"]}))
    with open(d / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["id", "sheet.excess_density", "status", "wall_seconds"])
        for pid, rho, status, shapes in points:
            w.writerow([pid, rho, status, 600.0])
            run = d / "runs" / pid
            run.mkdir()
            t_end = max(shapes)
            (run / "meta.json").write_text(json.dumps({"time_s": 60.0 * t_end}))
            for m, kind in shapes.items():   # written without a label: the map classifies them
                np.savez(run / f"snapshot_{m:08.2f}min.npz", positions=square(kind), nodes=np.array([16, 16]))
    return d


def test_labels_held_and_files(tmp_path):
    d = _sweep(tmp_path, [("a", "0.004", "completed", {330.0: "dome", 390.0: "dome"}),
                          ("b", "0.011", "completed", {330.0: "bowl", 390.0: "dome"}),
                          ("c", "0.03", "completed", {330.0: "lifted", 390.0: "lifted"})])
    spec, keys, pts = morph_map.read_sweep(d)
    assert keys == ["sheet.excess_density"]
    got = {p["id"]: (p["label_before"], p["label_end"], p["held"]) for p in pts}
    assert got == {"a": ("dome", "dome", True), "b": ("bowl", "dome", False), "c": ("lifted", "lifted", False)}
    assert morph_map.main([str(d)]) == 0
    md = (d / "map_map.md").read_text()
    assert "| 0.004 | completed | dome | dome | yes | 390.0 | 10.0 |  |" in md
    assert (d / "map_map.png").stat().st_size > 0


def test_a_transient_shape_before_the_window_is_named(tmp_path):
    d = _sweep(tmp_path, [("a", "0.008", "completed", {60.0: "roll", 120.0: "lifted", 330.0: "lifted",
                                                       390.0: "lifted"})])
    _, _, pts = morph_map.read_sweep(d)
    assert morph_map.earlier_shape(pts[0]) == (60.0, "roll")
    assert morph_map.main([str(d)]) == 0
    md = (d / "map_map.md").read_text()
    assert "| 0.008 | completed | lifted | lifted | no | 390.0 | 10.0 | roll at 60 min |" in md


def test_unfinished_point_is_not_called_held(tmp_path):
    d = _sweep(tmp_path, [("a", "0.004", "unfinished", {120.0: "flat", 180.0: "flat"})])
    _, _, pts = morph_map.read_sweep(d, window=60.0)
    assert pts[0]["held"] is None and pts[0]["label_end"] == "flat"


def _sweep_named(tmp_path, name, key, sets, points):
    d = tmp_path / name
    (d / "runs").mkdir(parents=True)
    (d / "sweep.json").write_text(json.dumps({"kind": "fullsim", "scene": "fig2b", "sets": sets}))
    with open(d / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["id", key, "status", "wall_seconds"])
        for pid, v, shapes in points:
            w.writerow([pid, v, "completed", 600.0])
            run = d / "runs" / pid
            run.mkdir()
            (run / "meta.json").write_text(json.dumps({"time_s": 60.0 * max(shapes)}))
            for m, kind in shapes.items():
                np.savez(run / f"snapshot_{m:08.2f}min.npz", positions=square(kind), nodes=np.array([16, 16]))
    return d


def test_merge_takes_unswept_keys_from_set_then_scene(tmp_path):
    a = _sweep_named(tmp_path, "a", "sheet.excess_density", ["domain.dt=3.34e-2", "sheet.snapshots=[330,390]"],
                     [("p1", "0.004", {330.0: "dome", 390.0: "dome"})])
    b = _sweep_named(tmp_path, "b", "species.H2O2.C_init", ["domain.dt=3.34e-2", "sheet.excess_density=0.0095"],
                     [("p2", "500", {330.0: "flat", 390.0: "flat"})])
    spec, keys, pts = morph_map.merge([a, b])
    assert keys == ["sheet.excess_density", "species.H2O2.C_init"]
    assert spec["sets"] == ["domain.dt=3.34e-2"]
    vals = {p["id"]: p["values"] for p in pts}
    assert vals["p2"] == {"sheet.excess_density": "0.0095", "species.H2O2.C_init": "500"}
    from fullsim.scene import load_scene
    assert float(vals["p1"]["species.H2O2.C_init"]) == load_scene("fig2b")["species"]["H2O2"]["C_init"]
    assert morph_map.main([str(a), str(b), "--merge", "fig2b", "--out", str(tmp_path / "m")]) == 0
    assert (tmp_path / "m" / "fig2b_map.png").stat().st_size > 0


def test_merge_refuses_sweeps_run_with_other_physics(tmp_path):
    a = _sweep_named(tmp_path, "a", "sheet.excess_density", ["domain.dt=3.34e-2"],
                     [("p1", "0.004", {330.0: "dome", 390.0: "dome"})])
    b = _sweep_named(tmp_path, "b", "sheet.excess_density", ["domain.dt=1.67e-2"],
                     [("p2", "0.006", {330.0: "dome", 390.0: "dome"})])
    with pytest.raises(ValueError, match="domain.dt"):
        morph_map.merge([a, b])

"""The plate twin of the caption scenes (validation.twin)."""
import json

import pytest

from validation.cli import main
from validation.twin import BRANCHES, twin_config, twin_scene


def test_a_twin_runs_to_the_3d_caption_time_in_the_3d_words(tmp_path):
    """fig2c's twin runs to its caption time, 390 min (the run completes there, the floor's contact holding the
    weighted sheet), names both times in the classifier's words, keeps the sheet inside the chamber, and reads
    the 3D words from the committed caption run."""
    r = twin_scene("fig2c", n=32)
    assert r["status"] == "completed"
    assert r["t_reached_min"] == pytest.approx(390.0, rel=1e-9)
    assert r["label_2d_T"] is not None and r["label_2d_T60"] is not None
    assert r["label_3d_T"] is not None
    assert 0 < r["h_range_T"][0] <= r["h_range_T"][1] < r["ceiling"]


def test_a_scene_the_plate_cannot_carry_is_listed_with_its_reason(monkeypatch):
    import validation.twin as twin
    monkeypatch.setattr(twin, "twin_config", lambda scene, n: {**twin_config(scene, n), "n": 7})
    r = twin.twin_scene("fig3d", n=7)
    assert r["status"] == "not representable" and "n = 7" in r["message"] and r["wall_s"] is None


def test_the_several_species_twins_run_their_chemistry():
    """fig2d (urease on the two x-walls under urea) and fig3d (CAT, AP and UR under three reactants) are plate
    models of every acting solute: fig2d's urea is used up at the walls first and its denser product made
    there; fig3d's six species all change."""
    from lubrication.plate_discretisation import PlateDiscretisation
    from lubrication.plate_scene import plate_scene_from_config
    from lubrication.plate_steady import chamber_field
    sc = plate_scene_from_config(twin_config("fig2d", 32))
    m = sc.model
    assert [s.name for s in m.species] == ["(NH2)2CO", "NH4HCO3"] and {r.walls for r in m.reactions} == {
        ("x_lo",), ("x_hi",)}
    d = PlateDiscretisation(m, 32)
    c = chamber_field(d, 0.2 * sc.times[-1]).reshape(2, d.Nx, d.Ny)
    urea, product = c[0].mean(axis=1), c[1].mean(axis=1)          # depletion along x
    assert urea[0] > urea[d.Nx // 2] > 0 and product[0] < product[d.Nx // 2] < 0
    sc3 = plate_scene_from_config(twin_config("fig3d", 32))
    assert len(sc3.model.species) == 6 and [r.name for r in sc3.model.reactions] == ["CAT", "AP", "UR"]


def test_twin_refuses_unknown_scenes_by_name(capsys):
    with pytest.raises(SystemExit):
        main(["twin", "--scenes", "fig9z"])
    assert "--scenes ['fig9z']" in capsys.readouterr().err


def test_twin_writes_its_json(tmp_path):
    """twin.json: the scenes asked for, each 3D branch's committed points and its window, the 2D branches
    continued over their whole range (n = 32 here) and the contrast branch."""
    main(["twin", "--scenes", "fig2d", "--out", str(tmp_path), "--n", "32"])
    data = json.loads((tmp_path / "twin.json").read_text())
    assert set(data) == {"n", "scenes", "branches", "reactant", "load", "contrast"} and set(data["scenes"]) == {"fig2d"}
    for b in data["branches"].values():
        assert b["points"]          # the committed 3D branch's points are read
    assert data["branches"]["fig2b-catalase-rate"]["window_3d"] == [3.6e-6, 3.6e-6]
    for name in ("fig2b-catalase-rate", "fig2b-excess-density"):
        b = data["branches"][name]
        assert b["status_2d"] == "completed", b["message_2d"]
        values = [p["value"] for p in b["points_2d"]]
        start, end = BRANCHES[name]["range_2d"]
        assert values[0] == start and (values[-1] - end) * (end - start) >= 0     # from its start to past its end
    k = data["contrast"]
    assert k["status_2d"] == "completed" and k["points_2d"][0]["value"] == 1.0
    # the lift: its three committed 3D legs read, its hysteresis bracketed, and a 2D dome
    lift = data["branches"]["lift"]
    assert {p["direction"] for p in lift["points"]} == {"up", "down"}
    assert lift["folds_3d"] == [[1.2, 1.4], [0.7, 1.0]] and lift["window_3d"] == [1.0, 1.2]
    assert lift["window_2d"] is not None
    # the load: at a steady sheet the fluid and the floor carry its whole weight, in 3D and in 2D
    ld = data["load"]
    assert ld["load_3d"]["mean"] + ld["floor_share_3d"] == pytest.approx(1.0, abs=2e-3)
    assert ld["load_2d"]["mean"] + ld["floor_share_2d"] == pytest.approx(1.0, abs=2e-3)


def test_the_3d_transitions_are_bracketed_in_each_legs_own_order():
    from validation.twin import _folds_3d
    up = [{"direction": "up", "value": v, "label": w} for v, w in ((0.04, "flat"), (0.02, "flat"), (0.014, "dome"))]
    down = [{"direction": "down", "value": v, "label": w} for v, w in ((1.4, "dome"), (1.0, "dome"), (0.7, "flat"))]
    assert _folds_3d(up) == [[0.014, 0.02]]          # a leg that steps its parameter down
    assert _folds_3d(down) == [[0.7, 1.0]]
    assert _folds_3d(up[:2]) == []

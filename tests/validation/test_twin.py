"""The plate twin of the caption scenes (validation.twin)."""
import json

import pytest

from validation.cli import main
from validation.twin import twin_scene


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


def test_a_scene_the_plate_cannot_carry_is_listed_with_its_reason():
    r = twin_scene("fig3d", n=32)
    assert r["status"] == "not representable" and "enzyme" in r["message"] and r["wall_s"] is None


def test_twin_refuses_unknown_scenes_by_name(capsys):
    with pytest.raises(SystemExit):
        main(["twin", "--scenes", "fig9z"])
    assert "--scenes ['fig9z']" in capsys.readouterr().err


def test_twin_writes_its_json(tmp_path):
    main(["twin", "--scenes", "fig2d", "--out", str(tmp_path)])
    data = json.loads((tmp_path / "twin.json").read_text())
    assert set(data) == {"n", "scenes", "branches"} and set(data["scenes"]) == {"fig2d"}
    for b in data["branches"].values():
        assert b["points"]          # the committed 3D branch's points are read

"""fullsim's Python entry points: overrides in a script's forms, the built-in scenes, the shape of a run."""
import numpy as np
import pytest

import fullsim
from fullsim.sheet import shape

SMALL = {"domain.shape": [16, 16, 10], "sheet.nodes": [6, 6], "scene.threads": 1, "sheet.snapshots": []}


def test_overrides_as_a_dict_a_list_or_one_string():
    for sets in ({"scene.duration": 60.0}, ["scene.duration=60.0"], "scene.duration=60.0"):
        assert fullsim.load_scene("fig2b", sets)["scene"]["duration"] == 60.0
    assert {"fig2b", "fig4d", "cavity"} <= set(fullsim.builtin_scenes())


def test_shape_of_a_run_is_the_classifier_on_its_sheet():
    """A flat sheet at its rest height is 'flat'; the same nodes lifted into a cap are what classify says."""
    sim, _ = fullsim.setup_run(fullsim.load_scene("lift", SMALL))
    sheet = sim.couplers[0]
    assert fullsim.shape_of(sim)["label"] == "flat"
    P = sheet.positions.reshape(6, 6, 3)
    r = np.hypot(P[..., 0] - P[..., 0].mean(), P[..., 1] - P[..., 1].mean())
    P[..., 2] += 3.0 * np.clip(1 - (r / r.max()) ** 2, 0, None)
    direct = shape.classify(sheet.positions, (6, 6), r0=sheet.lat.r0_wall, b0=sheet.lat.b0)
    assert fullsim.shape_of(sim) == direct and direct["label"] != "flat"


def test_no_sheet_no_shape():
    sim, _ = fullsim.setup_run(fullsim.load_scene("cavity", {"domain.shape": [8, 8, 8]}))
    with pytest.raises(ValueError, match="no sheet"):
        fullsim.shape_of(sim)

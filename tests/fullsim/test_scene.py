import numpy as np
import pytest

from fullsim import scene
from fullsim.scene import load_scene, run, steps_to_next_event


@pytest.mark.parametrize("intervals", [(1198,), (7, 1000), (1500, 2500, 3), (5988,), ()])
def test_run_loop_stops_at_every_monitor_multiple(intervals):
    # the loop advances by steps_to_next_event and calls a monitor when its interval divides the
    # step: every multiple of every interval must be a stop, and no stride may exceed 1000
    n_total, step, stops = 30000, 0, set()
    while step < n_total:
        k = min(steps_to_next_event(step, intervals, stride=1000), n_total - step)
        assert 1 <= k <= 1000
        step += k
        stops.add(step)
    for e in intervals:
        assert set(range(e, n_total + 1, e)) <= stops


def test_sheet_samples_survive_a_stride_that_the_interval_does_not_divide(tmp_path, monkeypatch):
    # sample_every = 0.1 s = 6 steps; with a progress stride of 4 the old gcd-chunk loop reached
    # only every 12th step.  The series must be the same as with the default stride.
    small = ["domain.shape=[16, 16, 10]", "sheet.nodes=[6, 6]",
             'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [1, 4]}]', "sheet.sample_every=0.1",
             "scene.steps=60", "domain.dt=1.67e-2"]
    run(load_scene("fig1c", small), tmp_path / "a", progress=False)
    monkeypatch.setattr(scene, "PROGRESS_STRIDE", 4)
    run(load_scene("fig1c", small), tmp_path / "b", progress=False)
    sa, sb = np.load(tmp_path / "a" / "series.npz"), np.load(tmp_path / "b" / "series.npz")
    assert len(sb["time_step"]) == len(sa["time_step"]) == 11
    assert np.array_equal(sa["time_step"], sb["time_step"])
    assert np.array_equal(sa["centre_height"], sb["centre_height"])


def test_a_quoted_species_name_in_a_set_key_reaches_that_species():
    """species."(NH2)2CO".C_init is TOML's dotted key with a quoted part: it sets the urea of fig4d (it once
    made a second species named with the quotes, which the run then refused for want of its D and beta)."""
    cfg = load_scene("fig4d", ['species."(NH2)2CO".C_init=1.3'])
    assert list(cfg["species"]) == ["(NH2)2CO"] and cfg["species"]["(NH2)2CO"]["C_init"] == 1.3
    assert scene.key_parts('species."(NH2)2CO".C_init') == ["species", "(NH2)2CO", "C_init"]
    with pytest.raises(scene.SetupError, match="not a TOML key"):
        scene.key_parts("species.(NH2)2CO.C_init")

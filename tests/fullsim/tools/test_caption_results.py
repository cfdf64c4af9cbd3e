"""The caption-results table: the paper's word against our labels at T - 60 and T."""
import json

import numpy as np
import pytest

from fullsim.sheet import shape
from fullsim.sheet.captions import CAPTIONS, matches
from fullsim.tools import caption_results
from tests.fullsim.sheet.test_shape import square, strip


def _result(results, scene, shapes, nodes=(16, 16), dt=1.67e-2, wall_s=1800.0):
    """RESULTS/<scene>/ as `python -m fullsim run` leaves it, with analytic sheets as snapshots."""
    d = results / scene
    d.mkdir(parents=True)
    (d / "meta.json").write_text(json.dumps({"config": {"domain": {"dt": dt}, "sheet": {"nodes": list(nodes)}},
                                             "timing": {"wall_total_s": wall_s}}))
    for m, pos in shapes.items():
        np.savez(d / f"snapshot_{m:08.2f}min.npz", positions=pos, nodes=np.array(nodes))


def test_every_caption_word_is_a_classifier_label():
    assert set(CAPTIONS) == {"fig1c", "fig1d", "fig2b", "fig2c", "fig2d", "fig3b", "fig3c", "fig3d",
                             "fig4b", "fig4c", "fig4d"}
    assert all(c.label in shape.LABELS for c in CAPTIONS.values())


@pytest.mark.parametrize("scene, pos, nodes, want", [
    ("fig2b", square("dome"), (16, 16), True),
    ("fig2b", square("bowl"), (16, 16), False),
    ("fig2d", square("roll"), (16, 16), True),
    ("fig4b", strip(2), (60, 8), True),
    ("fig4b", strip(4), (60, 8), False),          # a wave, but not the two peaks of the caption
    ("fig4d", strip(1, rolled=True), (60, 8), True),
    ("fig4d", strip(1), (60, 8), False),          # the central dome without the rolled ends
])
def test_matches_reads_label_peaks_and_rolled_ends(scene, pos, nodes, want):
    assert matches(shape.classify(pos, nodes), CAPTIONS[scene]) is want


def test_rows_held_not_held_and_missing(tmp_path):
    _result(tmp_path, "fig2b", {330.0: square("dome"), 390.0: square("dome")})
    _result(tmp_path, "fig2c", {330.0: square("dome"), 390.0: square("bowl")})   # a bowl only at T
    _result(tmp_path, "fig4b", {470.0: strip(2), 530.0: strip(2)}, nodes=(60, 8), wall_s=3000.0)
    rows = {s: caption_results.scene_row(tmp_path, s) for s in ("fig2b", "fig2c", "fig4b", "fig2d")}
    assert rows["fig2b"]["held"] is True and rows["fig2b"]["at"]["label"] == "dome"
    assert rows["fig2c"]["held"] is False and rows["fig2c"]["before"]["label"] == "dome"
    assert rows["fig4b"]["held"] is True and rows["fig4b"]["wall_min"] == pytest.approx(50.0)
    assert rows["fig2d"]["missing"] and rows["fig2d"]["at"] is None
    out = tmp_path / "table.md"
    assert caption_results.main([str(tmp_path), "--scenes", "fig2b", "fig2c", "fig4b", "fig2d", "--out", str(out)]) == 0
    md = out.read_text().splitlines()
    assert md[2] == "| fig2b | dome (390 min) | dome | dome | yes | 0.0167 | 30 |  |"
    assert md[3].startswith("| fig2c | bowl (390 min) | dome | bowl | no |")
    assert "wave (2 peaks)" in md[4]
    assert "not run: `python -m fullsim run fig2d" in md[5]


def test_snapshot_at_takes_the_nearest_within_half_a_minute(tmp_path):
    for m in (329.7, 330.2, 331.0):
        np.savez(tmp_path / f"snapshot_{m:08.2f}min.npz", positions=square("flat"))
    assert caption_results.snapshot_at(tmp_path, 330.0).name == "snapshot_00330.20min.npz"
    assert caption_results.snapshot_at(tmp_path, 332.0) is None


def test_bad_window_is_refused(tmp_path):
    with pytest.raises(SystemExit):
        caption_results.main([str(tmp_path), "--window", "0"])


def test_a_run_with_only_a_checkpoint_or_stopped_early_names_the_resume(tmp_path):
    """A run cut off after a checkpoint, or stopped before T, says how far it got and how to go on."""
    d = tmp_path / "fig2d"
    d.mkdir()
    cfg = {"domain": {"dt": 0.02}}
    np.savez(d / "checkpoint.npz", time_step=np.array(45000),
             scene_config_json=np.array(json.dumps(cfg)))        # 45000 x 0.02 s = 15 min
    row = caption_results.scene_row(tmp_path, "fig2d")
    assert row["at"] is None and "checkpoint at 15 min" in row["missing"]
    assert f"--resume {d}" in row["missing"]
    _result(tmp_path, "fig2b", {330.0: square("dome")})
    meta = json.loads((tmp_path / "fig2b" / "meta.json").read_text())
    meta.update(stopped_by="until", time_s=336 * 60.0)
    (tmp_path / "fig2b" / "meta.json").write_text(json.dumps(meta))
    row = caption_results.scene_row(tmp_path, "fig2b")
    assert row["before"]["label"] == "dome" and row["at"] is None
    assert "stopped by until at 336 min" in row["missing"] and "--resume" in row["missing"]
    assert "stopped by until" in caption_results.markdown([row])


def test_the_table_goes_between_the_markers_with_a_link_to_the_picture(tmp_path):
    _result(tmp_path, "fig2b", {330.0: square("dome"), 390.0: square("dome")})
    png = tmp_path / "fig2b" / "snapshot_00390.00min.png"
    png.write_bytes(b"")
    readme = tmp_path / "README.md"
    readme.write_text("# title\nbefore\n<!-- caption_results -->\nold table\n<!-- /caption_results -->\nafter\n")
    assert caption_results.main([str(tmp_path), "--scenes", "fig2b", "--into", str(readme)]) == 0
    text = readme.read_text()
    assert "old table" not in text and text.startswith("# title\nbefore\n<!-- caption_results -->\n| scene |")
    assert text.endswith("<!-- /caption_results -->\nafter\n")
    assert f"[png]({png.as_posix()})" in text
    # a gallery block gets the picture at T; a scene without one adds nothing to it
    readme.write_text("<!-- caption_results -->\n<!-- /caption_results -->\n<!-- gallery -->\nold\n<!-- /gallery -->\n")
    assert caption_results.main([str(tmp_path), "--scenes", "fig2b", "fig2c", "--into", str(readme)]) == 0
    block = readme.read_text().split("<!-- gallery -->\n")[1].split("<!-- /gallery -->")[0]
    assert block == f'<img src="{png.as_posix()}" width="32%" title="fig2b at 390 min">\n'
    readme.write_text("<!-- caption_results -->\n<!-- /caption_results -->\n<!-- gallery -->\nunclosed\n")
    with pytest.raises(SystemExit):
        caption_results.main([str(tmp_path), "--scenes", "fig2b", "--into", str(readme)])
    readme.write_text("no markers\n")
    with pytest.raises(SystemExit):
        caption_results.main([str(tmp_path), "--scenes", "fig2b", "--into", str(readme)])

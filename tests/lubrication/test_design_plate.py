"""Inverse design in the plate model (lubrication.design_plate): a hidden block layout recovered from its own
sheet, the relaxation's model against the painted one, and the target's and the blocks' checks."""
import json

import numpy as np
import pytest

import lubrication
from lubrication.cli import main
from lubrication.design_plate import DesignPlate, block_rects, centre_h, load_plate_target
from lubrication.plate_discretisation import PlateDiscretisation
from lubrication.plate_solver import solve_plate

N = 16     # the sheet 9 x 9 cells: 2 x 2 blocks of 4.5 cells


def _scene():
    return lubrication.load_scene("fig2b-2d", {"n": N})


def _hidden(blocks, nb=2):
    sc = _scene()
    d = DesignPlate(sc.model, N, sc.times[-1], np.full((1, 1), 1.1), nb, sc.solver)
    sol = solve_plate(d.painted_model(blocks), N, [sc.times[-1]], sc.solver)
    return sc, sol


def _write(path, **arrays):
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("masked", [False, True])
def test_the_relaxation_at_whole_blocks_is_the_painted_layout(masked):
    """One reaction per block at f = 0 or 1 of the rate is the one-reactant model with those blocks as its patches:
    the residuals agree to round-off at a random state (the two stages search the same model), also where the
    scene masks part of the sheet (the mask applies to every block's reaction as to the painted patches)."""
    sc = _scene()
    blocks = [1, 0, 0, 1]
    model = sc.model
    if masked:
        sh = model.sheet
        mask = lubrication.Rect(sh.x0, 0.5 * (sh.x0 + sh.x1), sh.y0, sh.y0 + 0.3 * (sh.y1 - sh.y0))
        model = model.replace(masks=(mask,))
    d = DesignPlate(model, N, sc.times[-1], np.full((1, 1), 1.1), 2, sc.solver)
    a, b = PlateDiscretisation(d.relaxed_model(np.array(blocks, float)), N), PlateDiscretisation(
        d.painted_model(blocks), N)
    rng = np.random.default_rng(0)
    y, yp = 1.0 + 0.01 * rng.standard_normal(a.size), rng.standard_normal(a.size)
    ra, rb = a.residual(y, yp), b.residual(y, yp)
    np.testing.assert_allclose(ra, rb, rtol=0, atol=1e-12 * np.abs(rb).max())


def test_a_hidden_block_layout_is_recovered_through_the_command(tmp_path):
    """Catalase on the two diagonal blocks of 2 x 2, hidden: the command finds them exactly (rms 0), and its
    design.toml runs as a scene and gives the target's sheet."""
    sc, sol = _hidden([1, 0, 0, 1])
    target = _write(tmp_path / "t.npz", h=sol.h[-1], x=sol.x, y=sol.y)
    out = tmp_path / "d"
    assert main(["design", "fig2b-2d", "--set", f"n={N}", "--blocks", "2", "--target", str(target),
                 "--out", str(out)]) == 0
    res = json.loads((out / "design.json").read_text())
    assert res["blocks"] == [[1, 0], [0, 1]] and res["rms"] < 1e-6 and (out / "design.png").is_file()
    (label, run), = lubrication.run_scene(str(out / "design.toml"))
    signal = np.sqrt(np.mean((sol.h[-1] - 1) ** 2))
    assert np.sqrt(np.mean((run.h[-1] - sol.h[-1]) ** 2)) <= 1e-4 * signal


@pytest.mark.slow   # about a minute on two cores: the 8 x 8 layout of docs/results/design (n = 32)
def test_a_hidden_8x8_layout_is_recovered():
    sc = lubrication.load_scene("fig2b-2d", {"n": 32})
    rects = block_rects(sc.model.sheet, 8)
    hidden = (np.random.default_rng(1).random(64) < 0.35).astype(int)
    d0 = DesignPlate(sc.model, 32, sc.times[-1], np.full((1, 1), 1.1), 8, sc.solver)
    target = solve_plate(d0.painted_model(hidden), 32, [sc.times[-1]], sc.solver).h[-1]
    res = DesignPlate(sc.model, 32, sc.times[-1], target, 8, sc.solver, workers=2).run()
    assert len(rects) == 64 and res.rms <= 0.02
    assert np.array(res.blocks).ravel().tolist() == hidden.tolist()


def test_bad_targets_and_blocks_are_refused_by_name_before_any_solve(tmp_path):
    sc, sol = _hidden([1, 0, 0, 1])
    d = PlateDiscretisation(sc.model, N)
    x, y, h = sol.x, sol.y, sol.h[-1]
    ceiling = sc.model.ceiling
    cases = [(dict(h=h, x=x), "it has no ['y']"),
             (dict(h=h[:-1], x=x[:-1], y=y), "is not the scene's sheet grid"),
             (dict(h=np.where(np.eye(h.shape[0], dtype=bool), np.nan, h), x=x, y=y), "non-finite"),
             (dict(h=h + ceiling, x=x, y=y), "outside the chamber"),
             (dict(h=np.ones_like(h), x=x, y=y), "flat"),
             (dict(h=h[:, :-1], x=x, y=y), "it must be (x.size, y.size)")]
    for k, (arrays, words) in enumerate(cases):
        path = _write(tmp_path / f"t{k}.npz", **arrays)
        with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                           .replace(")", r"\)")):
            load_plate_target(path, d.x, d.y, ceiling)
    with pytest.raises(ValueError, match="3 along x is not allowed: a divisor of the 3D sheet's 16 nodes"):
        block_rects(sc.model.sheet, 3, 4, (16, 16))
    target = _write(tmp_path / "ok.npz", h=h, x=x, y=y)
    assert main(["design", "fig2b-2d", "--set", f"n={N}", "--blocks", "2", "--target", str(target), "--out",
                 str(tmp_path / "d"), "--patches", "2"]) == 2
    twin = lubrication.load_scene("fig3d-twin", {"n": 16})
    with pytest.raises(ValueError, match="several species"):
        DesignPlate(twin.model, 16, twin.times[-1], h, 2)


def test_a_design_painted_on_the_3d_sheet_reads_back_as_its_blocks(tmp_path):
    """--to-3d: the 3D scene with the design's blocks as its [[sheet.patch]] tables loads and validates in fullsim,
    and its sheet read back as a plate layout (lubrication.plate_scene.layout_from_3d) is the design's patches."""
    from fullsim.scene import load_scene as load_3d
    from lubrication.design_plate import PlateDesignResult, paint_3d
    from lubrication.plate_scene import layout_from_3d

    sc = _scene()
    blocks = [[1, 0, 0, 1], [0, 1, 1, 0], [0, 0, 0, 0], [1, 1, 0, 1]]
    rects = block_rects(sc.model.sheet, 4)
    patches = [[r.x0, r.x1, r.y0, r.y1] for b, r in zip(sum(blocks, []), rects) if b]
    res = PlateDesignResult(blocks=blocks, fractions=blocks, patches=patches, rms=0.0, rms_relaxed=0.0, wall_s=0.0,
                            evaluations=0)
    path = tmp_path / "design-3d.toml"
    path.write_text(paint_3d("fig2b", res, "CAT"))
    cfg = load_3d(str(path))
    assert [p["enzyme"] for p in cfg["sheet"]["patch"]] == ["CAT"] * 7
    back = layout_from_3d(str(path), "CAT")["patches"]
    np.testing.assert_allclose(sorted([r.x0, r.x1, r.y0, r.y1] for r in back), sorted(patches), rtol=0, atol=1e-12)
    three = PlateDesignResult(blocks=[[1, 0, 0]] * 3, fractions=[[1, 0, 0]] * 3, patches=[], rms=0.0,
                              rms_relaxed=0.0, wall_s=0.0, evaluations=0)
    with pytest.raises(ValueError, match="do not split into the design's 3 x 3 blocks"):
        paint_3d("fig2b", three, "CAT")


def test_named_targets_pass_their_own_test_and_a_flat_sheet_fails_it():
    """Each named target's field passes its own measure of success; the flat sheet, and for the wave one
    crest too many, fail it; specs out of range, and a dome above the ceiling, are refused by name."""
    from lubrication.design_plate import named_target, target_success

    sc = _scene()
    d = PlateDiscretisation(sc.model, 32)
    for spec in ("dome:1.5", "dome:0.9", "saddle:0.01", "saddle:-0.01", "wave:3:0.01"):
        h, info = named_target(spec, d.x, d.y, sc.model.sheet, sc.model.ceiling)
        assert target_success(info, h, h)["met"], spec
        assert not target_success(info, np.ones_like(h), h)["met"], spec
    h, info = named_target("wave:3:0.01", d.x, d.y, sc.model.sheet)
    four, _ = named_target("wave:4:0.01", d.x, d.y, sc.model.sheet)
    assert target_success(info, four, h) == {"peaks": 4, "met": False}
    i, j = d.nx // 2, d.ny // 2
    dome, _ = named_target("dome:1.5", d.x, d.y, sc.model.sheet)
    assert dome[i - 1:i + 1, j - 1:j + 1].mean() == pytest.approx(1.5, abs=0.01) and dome[0, 0] == 1.0
    for bad in ("dome:1", "dome:-2", "saddle:2", "wave:2.5:0.1", "wave:2", "bowl:1.2", "dome:x"):
        with pytest.raises(ValueError, match="a named target is dome:A"):
            named_target(bad, d.x, d.y, sc.model.sheet)
    with pytest.raises(ValueError, match="outside the chamber"):
        named_target(f"dome:{sc.model.ceiling + 1}", d.x, d.y, sc.model.sheet, sc.model.ceiling)


def test_the_dither_order_spreads_the_painted_nodes():
    """dither_order paints a 2 x 2 block on a diagonal at 2 of 4, visits every node once, and each next node
    of a 4 x 4 block is at least as far from the painted ones as any node left (farthest-point order)."""
    from lubrication.design_plate import dither_order

    assert dither_order(2, 2)[:2] == [(0, 0), (1, 1)]
    for ki, kj in ((2, 2), (4, 4), (5, 8), (1, 3)):
        order = dither_order(ki, kj)
        assert sorted(order) == [(a, b) for a in range(ki) for b in range(kj)]
    order = dither_order(4, 4)
    for m in range(1, 16):
        done = order[:m]

        def d(c, done=done):
            return min((c[0] - o[0]) ** 2 + (c[1] - o[1]) ** 2 for o in done)
        assert d(order[m]) == max(d(c) for c in order[m:])


def test_a_halftone_paints_its_levels_node_for_node_in_both_models(tmp_path):
    """A halftone layout: the node mask has round(level x nodes) nodes in each block, its rectangles cover
    exactly the painted nodes' area (whole blocks merged), and paint_3d writes the same nodes into the 3D scene
    (read back by fullsim, node for node)."""
    from lubrication.design_plate import PlateDesignResult, halftone_nodes, node_rects, paint_3d
    from lubrication.plate_shape import _sheet_nodes

    sc = _scene()
    nodes = _sheet_nodes(sc.config["layout"])[4]
    levels = np.array([[0.0, 0.25, 0.5, 1.0], [0.75, 1.0, 0.0, 0.25], [0.5, 0.5, 0.5, 0.5], [1.0, 0.0, 0.0, 0.75]])
    ki, kj = nodes[0] // 4, nodes[1] // 4
    mask = halftone_nodes(levels, ki, kj)
    counts = mask.reshape(4, ki, 4, kj).sum(axis=(1, 3))
    np.testing.assert_array_equal(counts, np.round(levels * ki * kj))
    sheet = sc.model.sheet
    rects = node_rects(sheet, mask, (4, 4))
    node_area = (sheet.x1 - sheet.x0) * (sheet.y1 - sheet.y0) / mask.size
    assert sum((r.x1 - r.x0) * (r.y1 - r.y0) for r in rects) == pytest.approx(mask.sum() * node_area, rel=1e-12)
    res = PlateDesignResult(blocks=levels.tolist(), fractions=levels.tolist(), patches=[], rms=0.0, rms_relaxed=0.0,
                            wall_s=0.0, evaluations=0)
    path = tmp_path / "d3.toml"
    path.write_text(paint_3d("fig2b", res, "CAT"))
    from fullsim.scene import load_scene as load_3d
    cfg = load_3d(str(path))
    painted = np.zeros(nodes, int)
    for p in cfg["sheet"]["patch"]:
        painted[p["i"][0]:p["i"][1] + 1, p["j"][0]:p["j"][1] + 1] = 1
    np.testing.assert_array_equal(painted, mask)


def test_the_halftone_model_is_the_block_rates_and_whole_blocks_the_painted_layout():
    """With halftone a block at a fraction of its nodes is the block at that fraction of the rate; a layout of
    whole blocks stays the painted one (the same residuals as without halftone)."""
    from lubrication.plate_shape import _sheet_nodes

    sc = _scene()
    nodes = _sheet_nodes(sc.config["layout"])[4]
    d = DesignPlate(sc.model, N, sc.times[-1], np.full((1, 1), 1.1), 2, sc.solver, nodes=nodes, halftone=True)
    plain = DesignPlate(sc.model, N, sc.times[-1], np.full((1, 1), 1.1), 2, sc.solver, nodes=nodes)
    whole = [1, 0, 0, 1]
    assert d.painted_model(whole).patches == plain.painted_model(whole).patches
    part = np.array([0.25, 0.0, 1.0, 0.5])
    m = d.painted_model(part)
    assert [r.Q for r in m.reactions] == pytest.approx([sc.model.Q * f for f in part], rel=1e-12)
    with pytest.raises(ValueError, match="--halftone: the plate scene has no 3D layout"):
        DesignPlate(sc.model, N, sc.times[-1], np.full((1, 1), 1.1), 2, sc.solver, halftone=True)


def test_the_height_stage_puts_the_centre_at_the_asked_height_or_says_it_cannot():
    """_to_height moves the first free key alone: for a height between the centre's at its two bounds the
    painted layout's centre lands on it (Brent, to 1e-6 of the key's range); for one outside, the key stays and
    the message says so."""
    sc = _scene()
    d = DesignPlate(sc.model, N, sc.times[-1], np.full((1, 1), 1.1), 2, sc.solver, free={"Q": (0.05, 1.0)})
    b = np.array([1.0, 1.0, 1.0, 1.0])
    ends = [centre_h(solve_plate(d.painted_model(b, [v]), N, [sc.times[-1]], sc.solver).h[-1]) for v in (0.0, 1.0)]
    assert ends[0] != ends[1]
    want = ends[0] + 0.37 * (ends[1] - ends[0])
    u, rms, msg = d._to_height(b, np.array([0.5]), 1.0, want, [], "m")
    got = centre_h(solve_plate(d.painted_model(b, u), N, [sc.times[-1]], sc.solver).h[-1])
    assert abs(got - want) < 1e-5 * abs(ends[1] - ends[0]) + 1e-12
    assert "set so that the centre is at" in msg and rms == pytest.approx(d.rms(
        solve_plate(d.painted_model(b, u), N, [sc.times[-1]], sc.solver).h[-1]))
    far = ends[1] + 10 * (ends[1] - ends[0])
    u2, _, msg2 = d._to_height(b, np.array([0.5]), 1.0, far, [], "m")
    assert u2[0] == 0.5 and "does not bring the centre" in msg2

"""The shape classifier on analytic surfaces for each of the paper's words, on noise, on every
symmetry of the square (grid renumbering and rotated or mirrored positions), and its CLI."""
import json

import numpy as np
import pytest

from fullsim.sheet import shape

N, B0, R0 = 16, 1.5, 1.3
L = (N - 1) * B0


def _grid(ni=N, nj=N):
    i, j = np.meshgrid(np.arange(ni), np.arange(nj), indexing="ij")
    return (i - (ni - 1) / 2) * B0, (j - (nj - 1) / 2) * B0


def _pack(x, y, z):
    return np.stack([x.ravel() + 30.0, y.ravel() + 30.0, z.ravel()], 1)


def _fold(s, a, rho, theta):
    """Material coordinate s -> (x, z, tangent angle) of a line flat for |s| <= a, bent up beyond
    on a circular arc of radius rho through theta (a cylinder fold), then straight: isometric."""
    sg, e = np.sign(s), np.abs(s) - a
    x, z, ang = np.abs(s).astype(float), np.zeros(s.shape), np.zeros(s.shape)
    arc = (e > 0) & (e <= rho * theta)
    phi = e[arc] / rho
    x[arc], z[arc], ang[arc] = a + rho * np.sin(phi), rho * (1 - np.cos(phi)), phi
    fl = e > rho * theta
    r = e[fl] - rho * theta
    x[fl] = a + rho * np.sin(theta) + r * np.cos(theta)
    z[fl] = rho * (1 - np.cos(theta)) + r * np.sin(theta)
    ang[fl] = theta
    return sg * x, z, sg * ang


def square(kind, A=6.0):
    """16 x 16 sheet, spacing 1.5, on the floor (rest height 1.3) unless lifted."""
    u, v = _grid()
    if kind == "flat":
        z = R0 + 0.02 * np.random.default_rng(0).standard_normal(u.shape)
    elif kind == "lifted":
        z = np.full(u.shape, 8.0)
    elif kind == "dome":
        z = R0 + A * np.cos(np.pi * u / L) * np.cos(np.pi * v / L)
    elif kind == "bowl":
        z = R0 + 0.5 * A * (u * u + v * v) / (L / 2) ** 2
    elif kind == "roll":                 # parabola in x: the two x edges up, the y edges straight
        z = R0 + A * (2 * u / L) ** 2
    elif kind == "roll_arc":             # wrapped on a cylinder, 120 degrees each side: edges past vertical
        phi = np.radians(120.0)
        R = (L / 2) / phi
        return _pack(R * np.sin(u / R), v, R0 + R * (1 - np.cos(u / R)))
    elif kind in ("roll_arch", "roll_arch_tucked"):   # over a cylinder, the x edges on the floor (60 / 120 degrees)
        phi = np.radians(60.0 if kind == "roll_arch" else 120.0)
        R = (L / 2) / phi
        return _pack(R * np.sin(u / R), v, R0 + R * (np.cos(u / R) - np.cos(phi)))
    elif kind == "wing":
        z = R0 + 4 * A * np.maximum(0.0, u * v) / L ** 2
    elif kind == "saddle":               # x^2 - y^2 turned 45 degrees, lifted so that two corners touch
        z = R0 + 0.5 * A * (1 + 4 * u * v / L ** 2)
    elif kind == "envelope":             # each edge strip folded through 135 degrees about its hinge
        a, rho, th = 0.2 * L, 2.0, np.radians(135.0)
        x, zu, _ = _fold(u, a, rho, th)
        y, zv, phv = _fold(v, a, rho, th)
        # the y folds bend the x-folded sheet: a point zu above the y-fold line moves along its normal
        return _pack(x, y - zu * np.sin(phv), R0 + zv + zu * np.cos(phv))
    return _pack(u, v, z)


def strip(peaks, rolled=False, A=4.0, ni=60, nj=8):
    """60 x 8 strip with `peaks` sin^2 humps along it; rolled: the ends folded through 150 degrees."""
    u, v = _grid(ni, nj)
    Ll = (ni - 1) * B0
    if not rolled:
        return _pack(u, v, R0 + A * np.sin(peaks * np.pi * (u + Ll / 2) / Ll) ** 2)
    a = 0.3 * Ll
    x, z, _ = _fold(u, a, 2.5, np.radians(150.0))
    mid = np.abs(u) <= a
    z[mid] = A * np.sin(peaks * np.pi * (u[mid] + a) / (2 * a)) ** 2
    return _pack(x, v, R0 + z)


SQUARES = {"flat": "flat", "lifted": "lifted", "dome": "dome", "bowl": "bowl", "roll": "roll",
           "roll_arc": "roll", "roll_arch": "roll", "roll_arch_tucked": "roll",
           "wing": "wing", "saddle": "saddle", "envelope": "envelope"}
# (peaks, rolled ends) -> (label, peaks)
STRIPS = {(1, False): "dome", (2, False): "wave", (4, False): "wave", (1, True): "dome", (2, True): "wave"}


def _cases():
    for kind, lab in SQUARES.items():
        yield kind, square(kind), (N, N), lab, None, None
    for (p, rolled), lab in STRIPS.items():
        yield f"strip{p}{'r' if rolled else ''}", strip(p, rolled), (60, 8), lab, p, rolled


CASES = list(_cases())


def _grid_symmetries(pos, nodes):
    """The 8 renumberings of the node grid by the symmetries of the square (rectangles swap n_i, n_j)."""
    G = pos.reshape(*nodes, 3)
    for k in range(4):
        for flip in (False, True):
            H = np.rot90(G, k, axes=(0, 1))
            H = H[::-1] if flip else H
            yield H.reshape(-1, 3), H.shape[:2]


def _rot(pos, deg, mirror=False):
    """Positions turned by deg about a vertical axis (and mirrored in x first)."""
    p = pos.copy()
    if mirror:
        p[:, 0] = -p[:, 0]
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    x, y = p[:, 0] - 30.0, p[:, 1] - 30.0
    p[:, 0], p[:, 1] = 30.0 + c * x - s * y, 30.0 + s * x + c * y
    return p


@pytest.mark.parametrize("name,pos,nodes,lab,peaks,rolled", CASES, ids=[c[0] for c in CASES])
def test_each_word_on_its_analytic_surface(name, pos, nodes, lab, peaks, rolled):
    r = shape.classify(pos, nodes, r0=R0, b0=B0)
    assert r["label"] == lab, r
    json.dumps(r)                        # JSON-ready as it is
    if peaks is not None:
        assert r["kind"] == "strip" and r["peaks"] == peaks and r["ends_rolled"] is rolled
    else:
        assert r["kind"] == "square" and r["peaks"] is None


def test_the_numbers_behind_the_decision():
    d = shape.classify(square("dome"), (N, N))
    assert d["centre_h"] == pytest.approx(6.0 * np.cos(np.pi * 0.75 / L) ** 2)
    assert max(d["corner_h"]) < 1e-9 and d["K_centre_rel"] > 30
    assert d["kappa_L"]["i"] == pytest.approx(d["kappa_L"]["j"]) and d["kappa_L"]["i"] < 0   # concave down
    assert d["thresholds"]["floor_tol"] == pytest.approx(shape.FLOOR_TOL_B0 * B0)
    shrunk = square("dome")
    shrunk[:, :2] *= 0.97                                    # every in-plane distance 3 % shorter
    assert shape.classify(shrunk, (N, N))["bond_strain"]["max"] < d["bond_strain"]["max"] - 0.02
    s = shape.classify(square("saddle"), (N, N))
    assert s["K_centre_rel"] < -shape.K_REL and s["centre_h"] == pytest.approx(3.0)
    ro = shape.classify(square("roll_arc"), (N, N))
    assert ro["fold_deg"]["i0"] == pytest.approx(112.0, abs=1.0) and abs(ro["fold_deg"]["j0"]) < 1e-9
    assert ro["kappa_L"]["j"] == 0.0 and abs(ro["K_centre_L2"]) < 1e-9
    env = shape.classify(square("envelope"), (N, N))
    assert min(env["fold_deg"].values()) == pytest.approx(135.0, abs=1.0)
    # a lifted sheet says what it would be on the floor
    up = square("dome")
    up[:, 2] += 5.0
    r = shape.classify(up, (N, N))
    assert r["label"] == "lifted" and r["lifted_shape"] == "dome" and r["floor_fraction"] == 0.0


@pytest.mark.parametrize("name,pos,nodes,lab,peaks,rolled", CASES, ids=[c[0] for c in CASES])
def test_invariant_under_the_symmetries_of_the_square(name, pos, nodes, lab, peaks, rolled):
    # every grid renumbering; the positions in turn as given, turned 90 or 37 degrees, mirrored
    moves = (lambda p: p, lambda p: _rot(p, 90.0), lambda p: _rot(p, 37.0), lambda p: _rot(p, 20.0, mirror=True))
    for q, (p, nn) in enumerate(_grid_symmetries(pos, nodes)):
        r = shape.classify(moves[q % 4](p), nn)
        assert (r["label"], r["peaks"], r.get("ends_rolled")) == (lab, peaks, rolled), (q, nn, r)
    assert shape.label(_rot(pos, 0.0, mirror=True), nodes) == lab


@pytest.mark.parametrize("name,pos,nodes,lab,peaks,rolled", CASES, ids=[c[0] for c in CASES])
def test_small_noise_keeps_the_label(name, pos, nodes, lab, peaks, rolled):
    rng = np.random.default_rng(7)
    for _ in range(3):
        r = shape.classify(pos + 0.05 * rng.standard_normal(pos.shape), nodes)
        assert (r["label"], r["peaks"]) == (lab, peaks), r


def test_large_noise_is_irregular_not_a_paper_shape():
    rng = np.random.default_rng(3)
    flat = square("flat")
    for _ in range(10):
        assert shape.label(flat + 2.0 * rng.standard_normal(flat.shape), (N, N)) == "irregular"
        z = flat.copy()
        z[:, 2] = R0 + rng.uniform(0.0, 6.0, len(z))          # random heights on the floor's side
        assert shape.label(z, (N, N)) == "irregular"
        assert shape.label(square("dome") + 1.5 * rng.standard_normal(flat.shape), (N, N)) == "irregular"
    s = strip(2)
    assert shape.label(s + 2.0 * rng.standard_normal(s.shape), (60, 8)) == "irregular"


def test_shapes_outside_the_words_are_irregular():
    u, v = _grid()
    tilted = _pack(u, v, R0 + 6.0 * (u / L + 0.5))             # a plane resting on one edge
    assert shape.label(tilted, (N, N)) == "irregular"
    one_corner = _pack(u, v, R0 + 6.0 * np.maximum(0.0, (u + v) / L) ** 2)
    assert shape.label(one_corner, (N, N)) == "irregular"
    su, sv = _grid(60, 8)
    ramp = _pack(su, sv, R0 + 8.0 * (su / su.max() + 1) / 2)   # a strip rising end to end: no hump
    assert shape.label(ramp, (60, 8)) == "irregular"


def test_infer_nodes_from_bond_lengths():
    assert shape.infer_nodes(square("dome")) == (N, N)
    assert shape.infer_nodes(strip(2, rolled=True)) == (60, 8)
    t = strip(4).reshape(60, 8, 3).transpose(1, 0, 2).reshape(-1, 3)
    assert shape.infer_nodes(t) == (8, 60)


def test_cli_prints_a_readable_line_by_default(tmp_path, capsys):
    f = tmp_path / "snapshot_final.npz"
    np.savez(f, positions=strip(2))
    assert shape.main([str(f)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 1 and "wave (2 peaks)" in out[0] and "60 x 8 nodes" in out[0]
    with pytest.raises(json.JSONDecodeError):
        json.loads(out[0])


def test_cli_prints_one_json_line_and_nodes_overrides(tmp_path, capsys):
    f = tmp_path / "snapshot_final.npz"
    np.savez(f, time_s=60.0, time_step=10, positions=strip(2))
    assert shape.main([str(f), "--json"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1
    r = json.loads(lines[0])
    assert (r["label"], r["peaks"], r["nodes"], r["nodes_from"]) == ("wave", 2, [60, 8], "bond lengths")
    # counts in the file are used, and --nodes overrides them
    np.savez(f, positions=strip(2), nodes=np.array([60, 8]))
    shape.main([str(f), "--json"])
    assert json.loads(capsys.readouterr().out)["nodes_from"] == "file"
    shape.main([str(f), "--nodes", "8", "60", "--json"])
    r = json.loads(capsys.readouterr().out)
    assert r["nodes"] == [8, 60] and r["nodes_from"] == "--nodes"
    # the run's meta.json beside the snapshot gives counts, r0 and b0
    np.savez(f, positions=square("bowl"))
    (tmp_path / "meta.json").write_text(json.dumps({"config": {"sheet": {"nodes": [N, N], "r0_dx": 1.3}}}))
    shape.main([str(f), "--json"])
    r = json.loads(capsys.readouterr().out)
    assert (r["label"], r["nodes_from"], r["r0"]) == ("bowl", "meta.json", 1.3)
    # a run still going: its checkpoint's configuration (the rest height 3 dx lifts nothing)
    (tmp_path / "meta.json").unlink()
    np.savez(f, positions=square("bowl") + np.array([0.0, 0.0, 1.7]))
    np.savez(tmp_path / "checkpoint.npz", scene_config_json=np.array(json.dumps(
        {"sheet": {"nodes": [N, N], "wall_r0_dx": 3.0}})))
    shape.main([str(f), "--json"])
    r = json.loads(capsys.readouterr().out)
    assert (r["label"], r["nodes_from"], r["r0"]) == ("bowl", "checkpoint.npz", 3.0)
    with pytest.raises(SystemExit):
        shape.main([str(f), "--nodes", "10", "10"])
    with pytest.raises(SystemExit):
        shape.main([str(tmp_path / "missing.npz")])


def test_gallery_table_has_the_label(tmp_path):
    from fullsim.sheet import diagnostics as dg
    from fullsim.tools import gallery

    d = tmp_path / "run"
    d.mkdir()
    pos = square("saddle")
    np.savez(d / "snapshot_final.npz", time_s=600.0, time_step=1000, positions=pos,
             gaussian_curvature=dg.gaussian_curvature(pos, N, N), mean_curvature=dg.mean_curvature(pos, N, N))
    (d / "meta.json").write_text(json.dumps({"scene": "fig3d", "config": {"sheet": {"nodes": [N, N]},
                                                                        "domain": {"dt": 0.02}},
                                             "timing": {"wall_total_s": 60.0}}))
    row = gallery.shape_numbers(gallery.load_run(d))
    assert row["label"] == "saddle"
    assert "| fig3d | saddle |" in gallery.markdown_table([row])

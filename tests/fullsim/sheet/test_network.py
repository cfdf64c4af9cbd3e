import numpy as np
import pytest

from fullsim.sheet import network as nw


def _cylinder(n_i, n_j, b0, R):
    net = nw.square_network(n_i, n_j, b0)
    theta = 2.0 * np.arcsin(b0 / (2.0 * R))
    i, j = np.meshgrid(np.arange(n_i), np.arange(n_j), indexing="ij")
    phi = theta * i.ravel()
    pos = np.stack([R * np.sin(phi), b0 * j.ravel(), R * (1.0 - np.cos(phi))], 1)
    return net, pos


def test_cylinder_energy_per_joint_is_exact():
    b0, R, kb = 1.5, 7.0, 0.3
    net, pos = _cylinder(8, 6, b0, R)
    F = kb / b0
    eb = nw.bending_energy_reference(pos, net, kb)
    joints = (net.n_i - 2) * net.n_j
    # each interior row joint carries F/(2 R^2) times its area b0^2
    assert abs(eb / (joints * b0 ** 2) - F / (2 * R ** 2)) < 1e-14 * F / R ** 2
    assert nw.stretching_energy_reference(pos, net, 1.0) < 1e-25


def test_cylinder_energy_per_area_converges_to_F_over_2R2():
    b0, kb = 1.5, 0.3
    F = kb / b0
    errs = []
    for n in (8, 16, 32, 64):
        R = 0.5 * n * b0  # bend a sheet of fixed shape: R proportional to its size
        net, pos = _cylinder(n, n, b0, R)
        area = ((n - 1) * b0) ** 2
        e = nw.bending_energy_reference(pos, net, kb) / area
        errs.append(abs(e / (F / (2 * R ** 2)) - 1.0))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # the edge rows lose one joint each but the area loses one row too: O(1/n^2)
    assert np.all(np.abs(orders - 2.0) < 0.25), (errs, orders)
    assert errs[-1] < 1e-3


def _random_sheet(seed):
    rng = np.random.default_rng(seed)
    net = nw.square_network(5, 4, 1.5)
    pos = nw.flat_positions(net, (2.0, 2.0, 1.1)) + 0.25 * rng.normal(size=(20, 3))
    pos[7] = pos[3] + np.array([0.6, 0.5, 0.3])  # a non-bonded pair inside r0
    return net, pos


@pytest.mark.parametrize("seed, r0_wall", [(0, None), (1, None), (2, 2.9)])
def test_forces_are_minus_energy_gradient(seed, r0_wall):
    net, pos = _random_sheet(seed)
    ks, kb, eps, om, r0, w = 0.7, 0.3, 0.05, 1.8, 1.3, 0.01
    box = (12.0, 10.0, 9.0)
    if r0_wall is not None:
        pos[:, 2] += 1.0   # every node within the walls' reach, some beyond the nodes' r0
        assert (pos[:, 2] > r0).sum() > 5 and pos[:, 2].max() < r0_wall
    forces = nw.make_sheet_forces(net, ks, kb, eps, om, r0, box, w, r0_wall=r0_wall)

    def energy(p):
        return (nw.stretching_energy_reference(p, net, ks) + nw.bending_energy_reference(p, net, kb)
                + nw.steric_energy_reference(p, box, eps, om, r0, r0_wall) + w * p[:, 2].sum())

    f = forces(pos)[0]
    h = 1e-6
    fd = np.zeros_like(pos)
    for k in range(len(pos)):
        for q in range(3):
            p1, p2 = pos.copy(), pos.copy()
            p1[k, q] += h
            p2[k, q] -= h
            fd[k, q] = -(energy(p1) - energy(p2)) / (2 * h)
    assert np.max(np.abs(f - fd)) < 1e-7 * max(1.0, np.max(np.abs(f)))
    # the steric part is really exercised
    assert nw.steric_energy_reference(pos, box, eps, om, r0, r0_wall) > 1e-4
    if r0_wall is not None:   # and the walls' r0 is not the nodes'
        assert nw.steric_energy_reference(pos, box, eps, om, r0, r0_wall) > nw.steric_energy_reference(
            pos, box, eps, om, r0) + 1e-3


def test_displaced_buoyancy_matches_reference():
    rng = np.random.default_rng(5)
    conc = rng.uniform(0, 50, size=(2, 9, 8, 7))
    pos = rng.uniform(1.0, 6.0, size=(12, 3))
    from fullsim.sheet import kernel
    beta, C_ref, gV = np.array([-1.2e-3, 4e-4]), np.array([20.0, 3.0]), 0.37
    f = np.zeros((12, 3))
    nw.add_displaced_buoyancy(f, kernel.interpolate(conc, pos), beta, C_ref, gV)
    ref = nw.displaced_buoyancy_reference(conc, pos, beta, C_ref, gV)
    np.testing.assert_allclose(f[:, 2], ref, rtol=1e-13, atol=1e-15)
    assert not f[:, :2].any() and np.abs(ref).max() > 1e-3


def test_numba_energies_match_reference_and_total_force_balance():
    net, pos = _random_sheet(3)
    box = (12.0, 10.0, 9.0)
    f, e, es_node, eb_node = nw.make_sheet_forces(net, 0.7, 0.3, 0.05, 1.8, 1.3, box, 0.0)(pos)
    assert abs(e["stretch"] - nw.stretching_energy_reference(pos, net, 0.7)) < 1e-13
    assert abs(e["bend"] - nw.bending_energy_reference(pos, net, 0.3)) < 1e-13
    assert abs(e["steric"] - nw.steric_energy_reference(pos, box, 0.05, 1.8, 1.3)) < 1e-13
    assert abs(es_node.sum() - e["stretch"]) < 1e-13 and abs(eb_node.sum() - e["bend"]) < 1e-13
    # internal forces (away from all walls) sum to zero
    f_int, *_ = nw.make_sheet_forces(net, 0.7, 0.3, 0.05, 1.8, 1.3, (1e3, 1e3, 1e3), 0.0)(pos + 10.0)
    assert np.max(np.abs(f_int.sum(axis=0))) < 1e-13


def test_bad_sheet_refused():
    with pytest.raises(ValueError, match="at least 3 x 3"):
        nw.square_network(2, 5, 1.5)
    with pytest.raises(ValueError, match="b0"):
        nw.square_network(4, 4, 0.0)


def test_face_points_follow_the_normal_of_a_cylinder():
    """Sheet wrapped on a cylinder of radius R about the y axis: the top-face points lie at R + d."""
    from fullsim.sheet.network import face_points

    n_i, n_j, R, d = 21, 5, 10.0, 1.3
    th = np.linspace(-0.6, 0.6, n_i)
    x, y = np.meshgrid(R * np.sin(th), np.arange(n_j, dtype=float), indexing="ij")
    z = np.meshgrid(R * np.cos(th), np.arange(n_j), indexing="ij")[0] - R + 5.0   # dome: axis at z = 5 - R
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    out = face_points(pos, n_i, n_j, d)
    axis = np.array([0.0, 0.0, 5.0 - R])
    rad = np.hypot(out[:, 0] - axis[0], out[:, 2] - axis[2])
    interior = np.tile(np.r_[False, np.ones(n_i - 2, bool), False][:, None], (1, n_j)).ravel()
    assert np.allclose(rad[interior], R + d, rtol=0, atol=1e-9)   # symmetric chord: exactly tangent
    assert np.allclose(out[:, 1], pos[:, 1])
    flat = face_points(np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 2.0)]), n_i, n_j, d, box=(99, 99, 3.0))
    assert np.allclose(flat[:, 2], 3.0)                                 # 2 + 1.3 clipped at the lid z = 3


def test_steric_pair_list_gives_the_all_pairs_terms_along_a_trajectory():
    """The listed steric forces (a pair list kept between calls, rebuilt after a move of half the skin)
    equal the all-pairs loop bit for bit on every step of a random walk: steps small enough to keep the
    list and jumps that force a rebuild, a clump with many pairs, and a list too short for the pairs."""
    rng = np.random.default_rng(4)
    box = np.array([10.0, 9.0, 8.0])
    per = np.zeros(3, np.bool_)
    for cap in (None, 3):
        n = 40
        pos = rng.uniform(0.2, 1, size=(n, 3)) * box
        pos[: n // 2] = pos[0] + 0.6 * rng.normal(size=(n // 2, 3))
        ref, keys = nw.steric_list(n)
        if cap is not None:
            keys = keys[:cap]
        rebuilt = 0
        for step in range(60):
            jump = step % 15 == 0
            pos = pos + (0.4 if jump else 0.02) * rng.normal(size=pos.shape)
            pos = np.clip(pos, 0.1, box - 0.1)
            before = ref.copy()
            f1, f2 = np.zeros((n, 3)), np.zeros((n, 3))
            e1 = nw._steric(pos, box, per, 0.3, 2.0, 1.3, 1.1, f1)
            e2 = nw._steric_listed(pos, box, per, 0.3, 2.0, 1.3, 1.1, f2, ref, keys)
            assert e1 == e2 and np.array_equal(f1, f2), step
            assert e1 > 0.0
            rebuilt += not np.array_equal(before, ref, equal_nan=True)
        if cap is None:
            assert 3 <= rebuilt < 60   # the list was kept on most small steps, rebuilt after the jumps
            assert keys[0] > 0
        else:
            assert np.isnan(ref[0, 0])   # too short: never kept

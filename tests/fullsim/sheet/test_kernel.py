import numpy as np
import pytest

from fullsim.sheet import kernel


def _random_positions(rng, n, shape, margin):
    lo = np.full(3, margin)
    hi = np.array(shape, float) - margin
    return lo + rng.random((n, 3)) * (hi - lo)


def test_phi_partition_of_unity_and_first_moment():
    for x in np.linspace(0.0, 1.0, 17):
        r = x - (np.arange(-3, 4) + 0.5)
        w = kernel.phi(r)
        assert abs(w.sum() - 1.0) < 1e-14
        assert abs((w * r).sum()) < 1e-14
        # Peskin's extra condition: even and odd sums both 1/2
        assert abs(w[::2].sum() - 0.5) < 1e-14


def test_constant_and_linear_fields_interpolated_exactly():
    rng = np.random.default_rng(1)
    shape = (12, 10, 9)
    grid = np.meshgrid(*[np.arange(n) + 0.5 for n in shape], indexing="ij")
    a, b = rng.normal(size=3), rng.normal()
    field = np.stack([np.full(shape, 2.5), a[0] * grid[0] + a[1] * grid[1] + a[2] * grid[2] + b])
    # linear exact away from walls (support inside the box)
    pos = _random_positions(rng, 50, shape, 2.0)
    got = kernel.interpolate(field, pos)
    assert np.allclose(got[:, 0], 2.5, rtol=0, atol=1e-13)
    assert np.allclose(got[:, 1], pos @ a + b, rtol=0, atol=1e-12)
    # constants exact everywhere, also where the support is cut by a wall
    pos = _random_positions(rng, 50, shape, 0.05)
    assert np.allclose(kernel.interpolate(field, pos)[:, 0], 2.5, rtol=0, atol=1e-13)


def test_linear_field_not_exact_at_wall_documented():
    # the renormalisation near a wall shifts the effective centre: this must show
    shape = (8, 8, 8)
    z = np.broadcast_to(np.arange(8) + 0.5, shape)
    field = np.ascontiguousarray(z[None])
    got = kernel.interpolate(field, np.array([[4.0, 4.0, 0.6]]))[0, 0]
    assert abs(got - 0.6) > 1e-3


def test_spread_conserves_total_exactly():
    rng = np.random.default_rng(2)
    shape = (11, 9, 7)
    pos = _random_positions(rng, 40, shape, 0.01)
    vals = rng.normal(size=(40, 3))
    out = kernel.spread(vals, pos, np.zeros((3,) + shape))
    assert np.allclose(out.sum(axis=(1, 2, 3)), vals.sum(axis=0), rtol=1e-13, atol=1e-13)


def test_adjointness():
    rng = np.random.default_rng(3)
    shape = (10, 8, 9)
    pos = _random_positions(rng, 30, shape, 0.01)
    force = rng.normal(size=(30, 3))
    u = rng.normal(size=(3,) + shape)
    f = kernel.spread(force, pos, np.zeros_like(u))
    lhs = (f * u).sum()
    rhs = (force * kernel.interpolate(u, pos)).sum()
    assert abs(lhs - rhs) < 1e-12 * abs(lhs) + 1e-12


def test_numba_agrees_with_reference():
    rng = np.random.default_rng(4)
    shape = (9, 8, 7)
    pos = _random_positions(rng, 15, shape, 0.01)
    u = rng.normal(size=(2,) + shape)
    assert np.allclose(kernel.interpolate(u, pos), kernel.interpolate_reference(u, pos), atol=1e-14)
    vals = rng.normal(size=(15, 2))
    a = kernel.spread(vals, pos, np.zeros((2,) + shape))
    b = kernel.spread_reference(vals, pos, np.zeros((2,) + shape))
    assert np.allclose(a, b, atol=1e-14)


def test_node_outside_box_refused():
    with pytest.raises(ValueError, match="outside the box"):
        kernel.check_inside(np.array([[1.0, 2.0, 9.5]]), (10, 10, 9))


def test_node_weights_equal_the_reference_phi_in_the_box_and_at_its_walls():
    """node_weights (one shared root per axis) against weights_1d (phi of each distance), for nodes
    anywhere in a 7-cell axis: the interior (the four weights sum to 1) and within 2 dx of a wall
    (cells dropped, the rest renormalised).  The support is always 4 consecutive cells inside the
    axis; each cell carries the reference's weight for it (0 for a cell the reference does not reach)."""
    from fullsim.sheet.kernel import weights_1d

    x = np.concatenate([np.linspace(0.05, 6.95, 301), [0.5, 1.0, 1.5, 2.0, 2.5, 3.5, 6.5]])
    pos = np.stack([x, np.full_like(x, 3.3), np.full_like(x, 2.7)], axis=1)
    cells, W = kernel.weights_arrays(len(x))
    kernel.node_weights(pos, 7, 7, 7, kernel.NOT_PERIODIC, cells, W)
    for p, xp in enumerate(x):
        i0, w = weights_1d(xp, 7)
        assert cells[p, 0, 0] >= 0 and cells[p, 0, 3] <= 6
        assert np.array_equal(cells[p, 0], cells[p, 0, 0] + np.arange(4))
        ref = dict(zip(i0 + np.arange(4), w))
        expected = [ref.get(j, 0.0) for j in cells[p, 0]]
        np.testing.assert_allclose(W[p, 0], expected, rtol=0, atol=4e-16)
        assert sum(ref[j] for j in ref if not 0 <= j < 7) == 0.0     # what the shift drops carries no weight


def test_an_axis_shorter_than_the_support_keeps_its_weights():
    """On an axis of 3 cells the support cannot be shifted inside it: the indices are clamped and the
    weights still sum to 1, the interpolation of a constant exact and the spreading conservative."""
    pos = np.array([[2.2, 0.7, 1.6], [3.1, 2.4, 0.4]])
    field = np.full((1, 6, 3, 2), 2.5)
    np.testing.assert_allclose(kernel.interpolate(field, pos), 2.5, rtol=0, atol=1e-14)
    out = kernel.spread(np.array([[1.0], [2.0]]), pos, np.zeros((1, 6, 3, 2)))
    assert out.sum() == pytest.approx(3.0, abs=1e-14)
    np.testing.assert_allclose(kernel.interpolate(field * 0 + np.arange(6)[None, :, None, None] + 0.5,
                                                  pos)[:, 0],
                               kernel.interpolate_reference(field * 0 + np.arange(6)[None, :, None, None] + 0.5,
                                                            pos)[:, 0], rtol=0, atol=1e-14)


def test_a_periodic_axis_wraps_the_kernel():
    """Along a periodic y the support wraps across the seam, with all four weights kept: a field
    periodic in y is interpolated as if the axis were unbounded (the numpy reference), a constant
    exactly, the spreading conserves the total and is the adjoint of the interpolation."""
    rng = np.random.default_rng(3)
    shape = (9, 6, 8)
    per = np.array([False, True, False])
    pos = np.stack([rng.uniform(2.5, 6.5, 12), rng.uniform(-0.7, 6.7, 12), rng.uniform(2.5, 5.5, 12)], axis=1)
    pos[:3, 1] = [0.1, 5.95, -0.4]                         # on and across the seam
    y = np.arange(shape[1]) + 0.5
    field = np.broadcast_to(np.sin(2 * np.pi * y / shape[1])[None, None, :, None], (1,) + shape).copy()
    got = kernel.interpolate(field, pos, per)
    np.testing.assert_allclose(got, kernel.interpolate_reference(field, pos, per), rtol=0, atol=1e-14)
    # the same samples on a box three periods long, without wrapping, the node in the middle period
    wide = np.concatenate([field] * 3, axis=2)
    far = pos.copy()
    far[:, 1] = np.mod(far[:, 1], shape[1]) + shape[1]
    np.testing.assert_allclose(got, kernel.interpolate(wide, far), rtol=0, atol=1e-14)
    assert np.allclose(kernel.interpolate(np.ones((1,) + shape), pos, per), 1.0, rtol=0, atol=1e-14)
    vals = rng.normal(size=(12, 3))
    out = kernel.spread(vals, pos, np.zeros((3,) + shape), per)
    np.testing.assert_allclose(out.sum(axis=(1, 2, 3)), vals.sum(0), rtol=1e-13)
    np.testing.assert_allclose(out, kernel.spread_reference(vals, pos, np.zeros((3,) + shape), per), atol=1e-14)
    u = rng.normal(size=(3,) + shape)
    assert abs((out * u).sum() - (vals * kernel.interpolate(u, pos, per)).sum()) < 1e-12
    # without the wrap the seam's cells are renormalised away: a different answer
    assert not np.allclose(kernel.interpolate(field, pos[:3]), got[:3], atol=1e-3)

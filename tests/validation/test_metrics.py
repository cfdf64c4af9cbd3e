"""The comparison numbers: zero for identical shapes, invariant to amplitude, sensitive to shape."""
import numpy as np
import pytest

from validation.metrics import amplitude, compare_profiles, correlation, extrema, normalised_l2

X = np.linspace(0.0, 1.0, 101)
Q = np.exp(-((X - 0.5) / 0.1) ** 2)


def test_identical_and_scaled_shapes_have_zero_distance():
    assert normalised_l2(Q, Q) == 0.0
    assert normalised_l2(Q, 3.7e-4 * Q) == pytest.approx(0.0, abs=1e-15)
    assert correlation(Q, 3.7e-4 * Q + 2.0) == pytest.approx(1.0, abs=1e-12)


def test_distance_detects_a_different_shape():
    other = np.exp(-((X - 0.3) / 0.1) ** 2)
    d = normalised_l2(Q, other)
    assert d > 0.3
    # opposite shapes: twice the rms of the normalised profile
    assert normalised_l2(Q, -Q) == pytest.approx(2.0 * np.sqrt(np.mean(Q ** 2)), rel=1e-12)
    assert correlation(Q, -Q) == pytest.approx(-1.0, abs=1e-12)


def test_flat_profile_has_no_shape():
    assert normalised_l2(Q, np.zeros_like(Q)) is None
    assert correlation(Q, np.zeros_like(Q)) is None


def test_compare_profiles_on_different_grids():
    xb = np.linspace(0.1, 0.9, 17)
    qb = 5.0 * (2.0 * xb - 1.0)          # a line, exact under linear interpolation
    xa = np.linspace(0.0, 1.0, 301)
    qa = 0.01 * (2.0 * xa - 1.0)
    out, (xg, ga, gb) = compare_profiles(xa, qa, xb, qb)
    assert out["x_range"] == pytest.approx([0.1, 0.9])
    assert out["normalised_l2"] == pytest.approx(0.0, abs=1e-13)
    assert out["amplitude_ratio_b_over_a"] == pytest.approx(500.0, rel=1e-12)
    assert out["amplitude_a"] == pytest.approx(0.01) and out["amplitude_b"] == pytest.approx(5.0 * 0.8)


def test_remove_mean_removes_an_offset():
    shape = np.cos(2 * np.pi * X)
    out_raw, _ = compare_profiles(X, shape, X, 0.2 * shape - 3.0)
    out, _ = compare_profiles(X, shape, X, 0.2 * shape - 3.0, remove_mean=True)
    assert out_raw["normalised_l2"] > 0.5
    assert out["normalised_l2"] == pytest.approx(0.0, abs=1e-12)
    assert out["mean_b"] == pytest.approx(-3.0 + 0.2 * np.mean(np.cos(2 * np.pi * np.linspace(0, 1, 201))))


def test_extrema_positions_and_prominence():
    q = np.cos(8 * np.pi * X) + 2e-2 * (-1.0) ** np.arange(X.size)   # four periods plus a grid-scale ripple
    e = extrema(X, q, prominence=0.05)
    assert e["maxima"] == pytest.approx([0.25, 0.5, 0.75], abs=0.011)
    assert e["minima"] == pytest.approx([0.125, 0.375, 0.625, 0.875], abs=0.011)
    assert len(extrema(X, q, prominence=0.0)["maxima"]) > 3       # the ripple shows without the threshold


def test_amplitude():
    assert amplitude(np.array([-3.0, 2.0])) == 3.0


@pytest.mark.parametrize("args, match", [
    ((np.array([0.0, 1.0]), np.array([1.0])), "same length"),
    ((np.array([1.0, 0.0]), np.array([1.0, 2.0])), "increasing"),
])
def test_bad_profiles_refused(args, match):
    with pytest.raises(ValueError, match=match):
        compare_profiles(*args, X, Q)


def test_no_overlap_refused():
    with pytest.raises(ValueError, match="overlap"):
        compare_profiles(np.array([0.0, 0.1]), np.array([1.0, 2.0]), np.array([0.5, 0.6]), np.array([1.0, 2.0]))

"""Numbers that compare two profiles q_a(x), q_b(x) given on different grids of x/L.

* amplitude        max |q| over a model's own samples;
* common grid      ``n_grid`` equally spaced points on the overlap of the two x ranges; both
                   profiles are interpolated linearly onto it (no extrapolation);
* normalised L2    sqrt(mean over the common grid of (q_a / A_a - q_b / A_b)^2), A the amplitude
                   of each profile on the common grid: 0 for the same shape, unchanged when either
                   profile is multiplied by a positive number; 2 x rms for opposite shapes;
* correlation      Pearson's r on the common grid (insensitive to offset and scale);
* extrema          x/L of the interior local maxima and minima whose prominence exceeds
                   ``prominence`` x (max - min) of the profile (scipy.signal.find_peaks).

``remove_mean=True`` subtracts each profile's mean over the common grid first (used for the
sheet shape, whose mean height in the 3D run is set by the settling of the sheet from its
initial height onto the Morse rest height, an effect absent from the lubrication model).
A profile that is identically zero on the common grid has no shape: the shape numbers are
then None and the reason is given.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

__all__ = ["amplitude", "common_grid", "normalised_l2", "correlation", "extrema", "compare_profiles"]


def _profile(name, x, q):
    x = np.asarray(x, dtype=float)
    q = np.asarray(q, dtype=float)
    if x.ndim != 1 or q.shape != x.shape or x.size < 2:
        raise ValueError(f"{name}: x and q must be 1D arrays of the same length >= 2 "
                         f"(got {x.shape} and {q.shape})")
    if not (np.isfinite(x).all() and np.isfinite(q).all()):
        raise ValueError(f"{name}: non-finite values")
    if np.any(np.diff(x) <= 0):
        raise ValueError(f"{name}: x must be strictly increasing")
    return x, q


def amplitude(q):
    q = np.asarray(q, dtype=float)
    if q.size == 0:
        raise ValueError("amplitude: empty profile")
    return float(np.max(np.abs(q)))


def common_grid(xa, xb, n_grid=201):
    if not (isinstance(n_grid, (int, np.integer)) and n_grid >= 3):
        raise ValueError(f"n_grid = {n_grid!r}; must be an integer >= 3")
    lo, hi = max(xa[0], xb[0]), min(xa[-1], xb[-1])
    if not hi > lo:
        raise ValueError(f"the two profiles do not overlap in x ({xa[0]:.4g}..{xa[-1]:.4g} vs "
                         f"{xb[0]:.4g}..{xb[-1]:.4g})")
    return np.linspace(lo, hi, n_grid)


def _normalised(q):
    a = amplitude(q)
    return None if a == 0.0 else q / a


def normalised_l2(qa, qb):
    """sqrt(mean((qa/|qa|_max - qb/|qb|_max)^2)) for two profiles on the same points."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    if qa.shape != qb.shape:
        raise ValueError(f"normalised_l2: profiles on different points ({qa.shape} vs {qb.shape})")
    na, nb = _normalised(qa), _normalised(qb)
    if na is None or nb is None:
        return None
    return float(np.sqrt(np.mean((na - nb) ** 2)))


def correlation(qa, qb):
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    if qa.shape != qb.shape:
        raise ValueError(f"correlation: profiles on different points ({qa.shape} vs {qb.shape})")
    da, db = qa - qa.mean(), qb - qb.mean()
    sa, sb = np.sqrt(np.sum(da * da)), np.sqrt(np.sum(db * db))
    if sa == 0.0 or sb == 0.0:
        return None
    return float(np.sum(da * db) / (sa * sb))


def extrema(x, q, prominence=0.05):
    """Interior local maxima and minima (x positions) with prominence > prominence * (max - min)."""
    x, q = _profile("extrema", x, q)
    if not (0 <= prominence < 1):
        raise ValueError(f"prominence = {prominence!r}; must be in [0, 1)")
    span = float(q.max() - q.min())
    if span == 0.0:
        return {"maxima": [], "minima": []}
    p = prominence * span
    imax, _ = find_peaks(q, prominence=p if p > 0 else None)
    imin, _ = find_peaks(-q, prominence=p if p > 0 else None)
    return {"maxima": [float(x[i]) for i in imax], "minima": [float(x[i]) for i in imin]}


def compare_profiles(xa, qa, xb, qb, remove_mean=False, n_grid=201, prominence=0.05, probes=()):
    """All comparison numbers for profile a (e.g. lubrication) and b (e.g. 3D).

    probes: x/L positions where each (mean-removed if asked) profile's value is reported
    (e.g. the sheet's edges, centre and x/L = 0.3, 0.7)."""
    xa, qa = _profile("profile a", xa, qa)
    xb, qb = _profile("profile b", xb, qb)
    xg = common_grid(xa, xb, n_grid)
    ga, gb = np.interp(xg, xa, qa), np.interp(xg, xb, qb)
    out = {"x_range": [float(xg[0]), float(xg[-1])], "amplitude_a": amplitude(qa), "amplitude_b": amplitude(qb),
           "mean_a": float(ga.mean()), "mean_b": float(gb.mean())}
    if remove_mean:
        ga, gb = ga - ga.mean(), gb - gb.mean()
    sa, sb = amplitude(ga), amplitude(gb)
    out["shape_amplitude_a"], out["shape_amplitude_b"] = sa, sb
    out["amplitude_ratio_b_over_a"] = None if sa == 0 else sb / sa
    out["normalised_l2"] = normalised_l2(ga, gb)
    out["correlation"] = correlation(ga, gb)
    if out["normalised_l2"] is None:
        out["note"] = "a profile is identically zero on the common grid: no shape to compare"
    out["extrema_a"] = extrema(xg, ga, prominence)
    out["extrema_b"] = extrema(xg, gb, prominence)
    out["probes"] = {f"{p:.4g}": {"a": float(np.interp(p, xg, ga)), "b": float(np.interp(p, xg, gb))}
                     for p in probes}
    return out, (xg, ga, gb)

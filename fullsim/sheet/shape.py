"""The sheet's shape in the paper's words (Manna et al. 2020, Figs 1-4), from its node positions.

    python -m fullsim.sheet.shape FILE.npz [--nodes NI NJ] [--r0 R0] [--b0 B0]

prints one JSON line: ``label``, ``peaks`` (strips) and the numbers behind the decision.
Positions are in lattice units (dx), the floor at z = 0, node k = i * n_j + j.  Heights below
(``*_h``) are above the floor's rest height r0 (the Morse r0, where a resting node sits).

Words (``LABELS``):

* ``flat``: height range small against the sheet size; ``lifted``: no node near the floor (the
  result then also holds ``lifted_shape``, the label of the same sheet lowered onto the floor);
* squares: ``dome`` (centre highest, rim on the floor, K > 0 at the centre); ``bowl`` (corners and
  mid-edges raised, centre on the floor, no edge past vertical); ``envelope`` (all four edges folded
  up past vertical, back over the sheet); ``roll`` (curved about one axis only, K ~ 0: a trough,
  two opposite mid-edges raised over a centre on the floor, or an arch, the two edges across the
  curved axis on the floor under a raised middle, as when Fig 2d's flow "pushes the two long edges
  together"); ``wing`` (one diagonal pair of corners raised, the
  other pair and the centre on the floor); ``saddle`` (as the wing but the centre raised, K < 0);
* strips (aspect ratio > ``STRIP_ASPECT``): ``wave`` with ``peaks`` humps along the long axis, or
  ``dome`` for one central hump; ``ends_rolled`` when both ends fold past vertical;
* ``irregular``: none of these (also a sheet rough at the node scale).

Every decision uses quantities invariant under the 8 symmetries of the square node grid and under
rotations and mirror images of the positions about a vertical axis: heights, the Gaussian
curvature (angle deficit, orientation-free) and angles measured in vertical planes.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.signal import find_peaks

from . import diagnostics

R0_DEFAULT = 1.3    # dx: the paper's Morse r0 (SheetSpec.r0_dx), the rest height of a node on the floor
B0_DEFAULT = 1.5    # dx: the scenes' node spacing (SheetSpec.spacing_dx)

LABELS = ("flat", "lifted", "dome", "bowl", "envelope", "roll", "wing", "saddle", "wave", "irregular")

# Thresholds (lengths in units of the node spacing b0 or of the sheet size L = sqrt(L_i L_j)).
FLOOR_TOL_B0 = 0.5          # near the floor: within b0/2 of r0 (the Morse well is ~1/omega = 0.5 dx wide)
FLAT_RANGE_L = 0.05         # flat: height range < 5 % of L, slopes below ~0.1, nothing visible in a picture
LOW_FRAC = 0.15             # a part is on the floor below FLOOR_TOL or 15 % of the height range
RAISED_FRAC = 0.3           # raised above FLOOR_TOL and 30 % of the range (a bowl's mid-edges sit near half)
DOME_TOP_FRAC = 0.8         # dome: centre within 20 % of the highest node (the paper's domes peak there)
K_REL = 1.0                 # K L^4 / range^2 beyond +-1 has a sign (cos dome ~ +40, z ~ xy saddle -4)
K_ZERO_REL = 5.0            # K ~ 0: |K L^4 / range^2| under an eighth of an equally high dome's
ROLL_ANISO = 0.25           # roll: the straight axis turns < 1/4 as much as the curved one
FOLD_PAST_DEG = 90.0        # folded over: the edge's tangent turned past vertical
ROUGH_DEG = 20.0            # node-scale roughness: median bond-to-bond turning; smooth shapes bend over many bonds
STRIP_ASPECT = 3.0          # strip: material aspect ratio (long / short side) above 3 (Fig 4: 59 / 7)
PEAK_PROMINENCE = 0.2       # a hump rises a fifth of the strip's height range above the dips beside it
CENTRAL_PEAK = 1.0 / 6.0    # a single hump within the middle third of the strip is a dome
PATCH_FRAC = 0.25           # K at the centre: over the middle half of the sheet, where node noise averages out


def _frac(n, frac):
    """Indices k with |k - (n - 1)/2| <= frac (n - 1) (at least the 1 or 2 middle ones)."""
    c = 0.5 * (n - 1)
    k = np.arange(n)
    sel = k[np.abs(k - c) <= max(frac * (n - 1), 0.5)]
    return sel


def _line_angles(Q):
    """Angles (rad) of the segments of polylines Q (m, lines, 3) in vertical planes, measured from
    the horizontal direction d of each line's middle half, unwrapped outward from the middle
    segment; + up when walking along d.  Returns (m - 1, lines)."""
    m = len(Q)
    d = Q[(3 * (m - 1)) // 4, :, :2] - Q[(m - 1) // 4, :, :2]
    chord = Q[-1, :, :2] - Q[0, :, :2]
    nd = np.linalg.norm(d, axis=-1, keepdims=True)
    # middle half vertical or closed on itself: the whole chord, else any direction
    d = np.where(nd > 1e-12, d, chord)
    nd = np.linalg.norm(d, axis=-1, keepdims=True)
    d = np.where(nd > 1e-12, d / np.maximum(nd, 1e-300), np.array([1.0, 0.0]))
    t = np.diff(Q, axis=0)
    a = np.arctan2(t[..., 2], (t[..., :2] * d).sum(-1))
    mid = (len(a) - 1) // 2
    out = np.empty_like(a)
    out[mid:] = np.unwrap(a[mid:], axis=0)
    out[:mid + 1] = np.unwrap(a[:mid + 1][::-1], axis=0)[::-1]
    return out


def _axis_folds(P, axis):
    """Folds of the two edges across `axis` (degrees: the outward tangent's angle above
    horizontal, past vertical > 90) and the mean curvature along it (1/dx, > 0 concave up: total
    turning over length), from the lines along `axis` through the middle half of the other axis."""
    G = P if axis == 0 else P.transpose(1, 0, 2)
    G = G[:, _frac(G.shape[1], 0.25)]
    a = _line_angles(G)
    length = np.linalg.norm(np.diff(G, axis=0), axis=2).sum(0).mean()
    # + 0.0: no -0.0 in the JSON of a flat sheet
    return (float(-np.degrees(a[0]).mean()) + 0.0, float(np.degrees(a[-1]).mean()) + 0.0,
            float((a[-1] - a[0]).mean() / length) + 0.0)


def _roughness_deg(P):
    """Median angle between successive bonds along both grid directions (degrees)."""
    ang = []
    for G in (P, P.transpose(1, 0, 2)):
        t = np.diff(G, axis=0)
        a, b = t[:-1], t[1:]
        c = (a * b).sum(-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1) + 1e-300)
        ang.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))).ravel())
    return float(np.median(np.concatenate(ang)))


def _k_centre(pos, n_i, n_j):
    """Area-weighted mean Gaussian curvature over the central patch: the sum of the angle
    deficits over their area, which (Gauss-Bonnet) depends on the patch's rim only, so that
    node-scale noise inside cancels.  Computed on the patch
    and one ring of neighbours, which holds every triangle the patch's nodes touch."""
    ii, jj = _frac(n_i, PATCH_FRAC), _frac(n_j, PATCH_FRAC)
    si = np.arange(max(ii[0] - 1, 0), min(ii[-1] + 2, n_i))
    sj = np.arange(max(jj[0] - 1, 0), min(jj[-1] + 2, n_j))
    sub = pos.reshape(n_i, n_j, 3)[np.ix_(si, sj)].reshape(-1, 3)
    m_i, m_j = len(si), len(sj)
    K = diagnostics.gaussian_curvature(sub, m_i, m_j).reshape(m_i, m_j)
    A = diagnostics.mixed_areas(sub, diagnostics.triangles(m_i, m_j)).reshape(m_i, m_j)
    sl = np.ix_(ii - si[0], jj - sj[0])
    return float((K[sl] * A[sl]).sum() / A[sl].sum())


def infer_nodes(positions, b0=B0_DEFAULT):
    """(n_i, n_j) whose bonds k -> k + 1 (along j) and k -> k + n_j (along i) are closest to b0."""
    pos = np.asarray(positions, float)
    n = len(pos)
    best, err = None, np.inf
    for n_i in range(3, n // 3 + 1):
        if n % n_i:
            continue
        n_j = n // n_i
        P = pos.reshape(n_i, n_j, 3)
        bj = np.median(np.linalg.norm(np.diff(P, axis=1), axis=2))
        bi = np.median(np.linalg.norm(np.diff(P, axis=0), axis=2))
        e = max(abs(bi - b0), abs(bj - b0))
        if e < err - 1e-9:
            best, err = (n_i, n_j), e
    if best is None:
        raise ValueError(f"{n} nodes: no n_i x n_j grid with both counts >= 3")
    return best


def _levels(h, tol, rng):
    lo, hi = max(tol, LOW_FRAC * rng), max(tol, RAISED_FRAC * rng)
    return np.where(h < lo, "low", np.where(h > hi, "raised", "mid"))


def classify(positions, nodes, r0=R0_DEFAULT, b0=B0_DEFAULT):
    """Label (one of LABELS) and the numbers behind it, as a JSON-ready dict.

    positions: (n_i n_j, 3) in dx, floor at z = 0, node k = i n_j + j; nodes: (n_i, n_j);
    r0: the floor's rest height of a node (dx); b0: node spacing (dx)."""
    n_i, n_j = (int(v) for v in nodes)
    pos = np.asarray(positions, float).reshape(n_i * n_j, 3)
    P = pos.reshape(n_i, n_j, 3)
    h = P[..., 2] - r0
    Li, Lj = (n_i - 1) * b0, (n_j - 1) * b0
    L = float(np.sqrt(Li * Lj))
    tol = FLOOR_TOL_B0 * b0
    rng = float(np.ptp(h))
    strip = max(Li, Lj) / min(Li, Lj) > STRIP_ASPECT
    # "square": any sheet up to STRIP_ASPECT, classified by corners, mid-edges and centre
    out = {"label": None, "peaks": None, "kind": "strip" if strip else "square", "nodes": [n_i, n_j],
           "r0": float(r0), "b0": float(b0), "size_L": L, "height_range": rng, "range_over_L": rng / L,
           "min_h": float(h.min()), "max_h": float(h.max()),
           "floor_fraction": float((h < tol).mean()), "roughness_deg": _roughness_deg(P),
           "bond_strain": dict(zip(("min", "mean", "max"), diagnostics.bond_strain(pos, n_i, n_j, b0))),
           "thresholds": {"floor_tol": tol, "flat_range": FLAT_RANGE_L * L, "low_frac": LOW_FRAC,
                          "raised_frac": RAISED_FRAC, "dome_top_frac": DOME_TOP_FRAC, "K_rel": K_REL,
                          "K_zero_rel": K_ZERO_REL,
                          "roll_aniso": ROLL_ANISO, "fold_past_deg": FOLD_PAST_DEG, "rough_deg": ROUGH_DEG,
                          "strip_aspect": STRIP_ASPECT, "peak_prominence": PEAK_PROMINENCE * rng}}
    centre, corners = diagnostics.heights(pos, n_i, n_j)
    out["centre_h"] = centre - r0
    fi0, fi1, ki = _axis_folds(P, 0)
    fj0, fj1, kj = _axis_folds(P, 1)
    out["fold_deg"] = {"i0": fi0, "i1": fi1, "j0": fj0, "j1": fj1}
    out["max_fold_deg"] = max(fi0, fi1, fj0, fj1)
    out["kappa_L"] = {"i": ki * L, "j": kj * L}
    kc = _k_centre(pos, n_i, n_j)
    out["K_centre_L2"] = kc * L * L
    out["K_centre_rel"] = kc * L ** 4 / rng ** 2 if rng > 0 else 0.0
    if strip:
        _strip(P, rng, out)
    else:
        out["corner_h"] = (corners - r0).tolist()         # (0,0), (n-1,0), (n-1,n-1), (0,n-1)
        mi, mj = _frac(n_i, 0.0), _frac(n_j, 0.0)
        out["mid_edge_h"] = {"i0": float(h[0, mj].mean()), "i1": float(h[-1, mj].mean()),
                             "j0": float(h[mi, 0].mean()), "j1": float(h[mi, -1].mean())}
        out["corner_mean_h"] = float(np.mean(out["corner_h"]))
        out["mid_edge_mean_h"] = float(np.mean(list(out["mid_edge_h"].values())))
    if out["floor_fraction"] == 0.0:
        out["label"] = "lifted"
        low = pos.copy()
        low[:, 2] -= h.min()
        out["lifted_shape"] = classify(low, (n_i, n_j), r0, b0)["label"]
    elif out["roughness_deg"] > ROUGH_DEG:
        out["label"] = "irregular"
    elif rng < FLAT_RANGE_L * L:
        out["label"] = "flat"
    elif strip:
        out["label"] = out.pop("_strip_label")
    else:
        out["label"] = _square_label(out, rng, tol)
    out.pop("_strip_label", None)
    return out


def _square_label(o, rng, tol):
    folds = list(o["fold_deg"].values())
    if min(folds) > FOLD_PAST_DEG:
        return "envelope"
    c = _levels(np.array([o["centre_h"]]), tol, rng)[0]
    cor = _levels(np.array(o["corner_h"]), tol, rng)
    diag = [cor[[0, 2]], cor[[1, 3]]]                    # the two diagonal pairs
    m = o["mid_edge_h"]
    mid = _levels(np.array([m["i0"], m["i1"], m["j0"], m["j1"]]), tol, rng)
    mids = [mid[:2], mid[2:]]                            # edges across i, across j
    k = o["K_centre_rel"]
    if (cor == "raised").all() and (mid == "raised").all() and c == "low" and max(folds) <= FOLD_PAST_DEG:
        return "bowl"
    if (c == "raised" and o["centre_h"] >= DOME_TOP_FRAC * o["max_h"] and (cor == "low").all()
            and (mid == "low").all() and k > K_REL):
        return "dome"
    ki, kj = abs(o["kappa_L"]["i"]), abs(o["kappa_L"]["j"])
    for a, b, ka, kb in ((mids[0], mids[1], ki, kj), (mids[1], mids[0], kj, ki)):
        if abs(k) >= K_ZERO_REL or not kb < ROLL_ANISO * ka:     # curved about one axis only
            continue
        if (a == "raised").all() and (b == "low").all() and c == "low":
            return "roll"          # a trough: the edges across the curved axis up over the centre
        if (a == "low").all() and (b == "raised").all() and c == "raised":
            return "roll"          # an arch: those edges on the floor, pushed together under the middle
    for up, down in ((diag[0], diag[1]), (diag[1], diag[0])):
        if (up == "raised").all() and (down == "low").all():
            if c == "low":
                return "wing"
            if c == "raised" and k < -K_REL:
                return "saddle"
    return "irregular"


def _strip(P, rng, out):
    """Humps along the long axis of a strip: peaks of the width-averaged height profile, not
    counting the parts of the strip past vertical (a rolled end's crest is no hump)."""
    G = P if P.shape[0] >= P.shape[1] else P.transpose(1, 0, 2)
    Q = G.mean(axis=1)                                   # mid-line: mean across the width
    prof = Q[:, 2] - out["r0"]
    a = _line_angles(Q[:, None])[:, 0]
    back = np.zeros(len(Q), bool)                        # node on a segment running backwards
    back[:-1] |= np.abs(a) > np.radians(FOLD_PAST_DEG)
    back[1:] |= np.abs(a) > np.radians(FOLD_PAST_DEG)
    pk, _ = find_peaks(prof, prominence=max(PEAK_PROMINENCE * rng, 1e-12))
    pk = pk[~back[pk]]
    n = len(Q)
    f0, f1 = -np.degrees(a[0]), np.degrees(a[-1])
    out["peaks"] = int(len(pk))
    # positions from the nearer end, so that the list does not depend on which end is i = 0
    out["peak_at"] = sorted(float(min(p, n - 1 - p) / (n - 1)) for p in pk)
    out["end_fold_deg"] = sorted([float(f0), float(f1)])
    out["ends_rolled"] = bool(min(f0, f1) > FOLD_PAST_DEG)
    central = len(pk) == 1 and abs(pk[0] - 0.5 * (n - 1)) <= CENTRAL_PEAK * (n - 1)
    out["_strip_label"] = "dome" if central else ("wave" if len(pk) else "irregular")


def label(positions, nodes, r0=R0_DEFAULT, b0=B0_DEFAULT):
    """The label alone (see classify)."""
    return classify(positions, nodes, r0, b0)["label"]


def rest_height(sheet_table):
    """The floor rest height (dx) of a run's [sheet] table: the walls' Morse r0 (wall_r0_dx), else r0_dx,
    else R0_DEFAULT."""
    w = sheet_table.get("wall_r0_dx")
    return float(w) if w is not None else float(sheet_table.get("r0_dx", R0_DEFAULT))


def _run_sheet_table(d):
    """(the [sheet] table of the run in folder d, the file it came from): its meta.json, else (a run
    still going) the configuration its checkpoint.npz saves; (None, None) when neither says."""
    try:
        if (d / "meta.json").exists():
            return json.loads((d / "meta.json").read_text())["config"]["sheet"], "meta.json"
        if (d / "checkpoint.npz").exists():
            from ..checkpoint import CONFIG_KEY
            with np.load(d / "checkpoint.npz") as z:
                if CONFIG_KEY in z.files:
                    return json.loads(str(z[CONFIG_KEY]))["sheet"], "checkpoint.npz"
    except (ValueError, KeyError, TypeError, OSError):
        pass
    return None, None


def load(path, nodes=None):
    """(positions, nodes, r0, b0, where the node counts came from) of a snapshot .npz: node counts
    from --nodes, else the file, else its run's configuration beside it (meta.json, or the
    checkpoint of a run still going), else inferred from bond lengths; r0 and b0 from that
    configuration, else the defaults."""
    path = Path(path)
    with np.load(path) as z:
        pos = np.asarray(z["positions"], float)
        file_nodes = tuple(int(v) for v in z["nodes"]) if "nodes" in z.files else None
    r0, b0 = R0_DEFAULT, B0_DEFAULT
    meta_nodes = None
    sheet, where = _run_sheet_table(path.parent)
    if sheet is not None:
        try:
            meta_nodes = tuple(int(v) for v in sheet["nodes"]) if "nodes" in sheet else None
            r0, b0 = rest_height(sheet), float(sheet.get("spacing_dx", b0))
        except (ValueError, KeyError, TypeError):
            pass
    for src, n in (("--nodes", nodes), ("file", file_nodes), (where, meta_nodes)):
        if n is not None:
            return pos, tuple(n), r0, b0, src
    return pos, infer_nodes(pos, b0), r0, b0, "bond lengths"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fullsim.sheet.shape", description=__doc__.splitlines()[0])
    ap.add_argument("snapshot", help="snapshot .npz (positions in dx, floor at z = 0)")
    ap.add_argument("--nodes", type=int, nargs=2, metavar=("NI", "NJ"), default=None,
                    help="node counts (default: from the file or its run's meta.json, else inferred)")
    ap.add_argument("--r0", type=float, default=None,
                    help="floor rest height in dx (default: the sheet table of the run beside the snapshot, "
                         f"its meta.json or checkpoint, 3.0 for the built-in scenes; else {R0_DEFAULT})")
    ap.add_argument("--json", action="store_true", help="the label and every number behind it as one JSON line")
    ap.add_argument("--b0", type=float, default=None, help=f"node spacing in dx (default {B0_DEFAULT})")
    a = ap.parse_args(argv)
    try:
        pos, nodes, r0, b0, src = load(a.snapshot, a.nodes)
    except (OSError, KeyError, ValueError) as e:
        ap.error(f"{a.snapshot}: {e}")
    r0 = a.r0 if a.r0 is not None else r0
    b0 = a.b0 if a.b0 is not None else b0
    if nodes[0] * nodes[1] != len(pos) or min(nodes) < 3:
        ap.error(f"--nodes {nodes[0]} {nodes[1]}: the file has {len(pos)} nodes")
    res = classify(pos, nodes, r0, b0)
    res["nodes_from"] = src
    sys.stdout.write((json.dumps(res) if a.json else describe(res, a.snapshot)) + "\n")
    return 0


def describe(res, name="") -> str:
    """One readable line of a classify result."""
    word = res["label"] + (f" ({res['peaks']} peak{'s' if res['peaks'] != 1 else ''})" if res.get("peaks") else "")
    return (f"{name}: {word}; heights over the rest ({res['r0']:g} dx) {res['min_h']:.2f} to {res['max_h']:.2f} dx, "
            f"{100 * res['floor_fraction']:.0f} % of the nodes on the floor; {res['nodes'][0]} x {res['nodes'][1]} "
            f"nodes ({res['nodes_from']}); --json for the numbers behind it").lstrip(": ")


if __name__ == "__main__":
    raise SystemExit(main())

"""Velocity sets generated from rules (XLB style), never typed by hand.

D3Q19 = the rest vector, the 6 first-shell vectors (|c|^2 = 1) and the 12
second-shell vectors (|c|^2 = 2) of the cubic lattice. Weights follow from the
shell (w0 = 1/3, w1 = 1/18, w2 = 1/36 for c_s^2 = 1/3); opposites are found by
search. The ordering puts each vector next to its opposite so TRT pairs are
(1,2), (3,4), ...
"""
from dataclasses import dataclass
from itertools import product

import numpy as np

CS2 = 1.0 / 3.0  # lattice speed of sound squared
SHELL_WEIGHTS_D3Q19 = {0: 1.0 / 3.0, 1: 1.0 / 18.0, 2: 1.0 / 36.0}


@dataclass(frozen=True)
class VelocitySet:
    c: np.ndarray  # (q, 3) integer
    w: np.ndarray  # (q,)
    opp: np.ndarray  # (q,) index of -c_i

    @property
    def q(self):
        return len(self.w)


def _ordered_with_opposites(vectors):
    """Order vectors so that each one is followed by its opposite."""
    rest = [v for v in vectors if not any(v)]
    moving = sorted((v for v in vectors if any(v)), key=lambda v: (sum(x * x for x in v), [-x for x in v]))
    out, seen = [], set()
    for v in moving:
        if v in seen:
            continue
        mv = tuple(-x for x in v)
        out.extend([v, mv])
        seen.update({v, mv})
    return rest + out


def make_velocity_set(max_shell=2, dim=3, weights=SHELL_WEIGHTS_D3Q19):
    vecs = [v for v in product((-1, 0, 1), repeat=dim) if sum(x * x for x in v) <= max_shell]
    vecs = _ordered_with_opposites(vecs)
    c = np.array(vecs, dtype=np.int64)
    shell = (c * c).sum(axis=1)
    w = np.array([weights[s] for s in shell])
    opp = np.array([int(np.flatnonzero((c == -ci).all(axis=1))[0]) for ci in c])
    return VelocitySet(c=c, w=w, opp=opp)


def d3q19():
    return make_velocity_set(2, 3, SHELL_WEIGHTS_D3Q19)

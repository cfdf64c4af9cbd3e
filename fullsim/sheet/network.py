r"""The sheet as a network of nodes joined by elastic rods (Manna et al. 2020, Methods).

Nodes sit on a square lattice of spacing b0 (1.5 dx in the paper), n_i x n_j nodes,
node index k = i * n_j + j (i along x, j along y in the flat reference state).

Discrete elastic energy (lattice units; the paper only says "linear constitutive
relations for a Kirchhoff rod" with stretching modulus kappa_s and bending modulus
kappa_b, so this is our discretisation):

    E_s = sum_bonds  kappa_s / (2 L0) (L - L0)^2          (rod: EA/2 int strain^2 ds)
    E_b = sum_triplets kappa_b / (2 b0) |t1 - t2|^2          (rod: kappa_b/2 int curvature^2 ds)

Bonds are the rods between nearest neighbours along rows and columns (L0 = b0) and,
optionally (``shear_bonds``), the two diagonals of every square (L0 = sqrt(2) b0,
same kappa_s): a square network of straight rods has no in-plane shear stiffness,
and the paper does not say how its network resists shear.  Triplets are three
consecutive nodes (a, b, c) along a row or a column; t1 and t2 are the unit vectors
of the bonds a->b and b->c.  |t1 - t2|^2 = 2 (1 - cos theta) = theta^2 + O(theta^4),
theta being the turning angle at the joint b, so E_b is the rod energy
kappa_b/2 * (theta/b0)^2 * b0 per joint.

F = kappa_b / b0.  Bend the sheet onto a cylinder of radius R with its rows along the
curved direction and every row bond a chord of length b0.  Then the turning angle
satisfies |t1 - t2| = 2 sin(theta/2) = b0 / R exactly, so every interior row joint
stores kappa_b/(2 b0) * b0^2/R^2 = kappa_b b0 / (2 R^2), the columns are straight (no
energy), no bond is stretched (diagonal chords stay sqrt(2) b0), and there is one row
joint per area b0^2.  The energy per area is kappa_b / (2 b0 R^2) = F/2 * h''^2 with

    F = kappa_b / b0,

the plate energy whose first variation gives the F h_xxxx of the paper's beam
equation (11).  tests/fullsim/sheet/test_network.py checks this on discrete sheets
(exact per joint; per sheet area with an O(1/n^2) edge correction that vanishes).
Twisting (h ~ x y) keeps rows and columns straight and costs no bending energy at
linear order in this network: the paper gives no torsion modulus.

Steric repulsion, eqn (1): U(r) = eps (1 - exp(-omega (r - r0)))^2 for r < r0, else
0, between every pair of nodes and between each node and each of the six walls
(distance to the closest point of the wall; the walls' r0 may differ from the nodes',
spec.wall_r0).  Gravity: F_g = -V (rho_s - rho_0) g z^.
"""
from dataclasses import dataclass

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _add_pair_force(force, a, b, fx, fy, fz):
    """Equal and opposite pair force: +f on node a, -f on node b."""
    force[a, 0] += fx
    force[a, 1] += fy
    force[a, 2] += fz
    force[b, 0] -= fx
    force[b, 1] -= fy
    force[b, 2] -= fz


@dataclass(frozen=True)
class Network:
    """Topology of a rectangular sheet of n_i x n_j nodes at spacing b0."""

    n_i: int
    n_j: int
    b0: float
    bonds: np.ndarray      # (m, 2) int64 node pairs
    rest: np.ndarray       # (m,) rest lengths
    triplets: np.ndarray   # (t, 3) int64 consecutive nodes along rows/columns

    @property
    def n_nodes(self):
        return self.n_i * self.n_j

    def index(self, i, j):
        return i * self.n_j + j


def square_network(n_i, n_j, b0, shear_bonds=True):
    """Bonds and bending triplets of an n_i x n_j square sheet."""
    if n_i < 3 or n_j < 3:
        raise ValueError(f"sheet needs at least 3 x 3 nodes, got n_i={n_i}, n_j={n_j}")
    if not b0 > 0:
        raise ValueError(f"node spacing b0 must be > 0, got {b0}")
    idx = np.arange(n_i * n_j).reshape(n_i, n_j)
    bonds = [np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], 1),
             np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1)]
    rest = [np.full(len(b), b0) for b in bonds]
    if shear_bonds:
        diag = [np.stack([idx[:-1, :-1].ravel(), idx[1:, 1:].ravel()], 1),
                np.stack([idx[:-1, 1:].ravel(), idx[1:, :-1].ravel()], 1)]
        bonds += diag
        rest += [np.full(len(b), np.sqrt(2.0) * b0) for b in diag]
    triplets = np.concatenate([
        np.stack([idx[:-2, :].ravel(), idx[1:-1, :].ravel(), idx[2:, :].ravel()], 1),
        np.stack([idx[:, :-2].ravel(), idx[:, 1:-1].ravel(), idx[:, 2:].ravel()], 1)])
    return Network(n_i, n_j, float(b0), np.concatenate(bonds).astype(np.int64),
                   np.concatenate(rest), triplets.astype(np.int64))


def flat_positions(network, origin):
    """Node positions of the flat sheet with node (0, 0) at origin, lying in z = origin[2]."""
    i, j = np.meshgrid(np.arange(network.n_i), np.arange(network.n_j), indexing="ij")
    pos = np.zeros((network.n_nodes, 3))
    pos[:, 0] = origin[0] + network.b0 * i.ravel()
    pos[:, 1] = origin[1] + network.b0 * j.ravel()
    pos[:, 2] = origin[2]
    return pos


# ---------------------------------------------------------------- numpy references
def stretching_energy_reference(pos, network, kappa_s):
    d = pos[network.bonds[:, 1]] - pos[network.bonds[:, 0]]
    L = np.linalg.norm(d, axis=1)
    return float(np.sum(kappa_s / (2.0 * network.rest) * (L - network.rest) ** 2))


def bending_energy_reference(pos, network, kappa_b):
    a, b, c = network.triplets.T
    t1 = pos[b] - pos[a]
    t2 = pos[c] - pos[b]
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 /= np.linalg.norm(t2, axis=1)[:, None]
    return float(kappa_b / (2.0 * network.b0) * np.sum((t1 - t2) ** 2))


def morse_energy(r, eps, omega, r0):
    """Eqn (1), vectorised; zero at and beyond r0."""
    r = np.asarray(r, float)
    e = 1.0 - np.exp(-omega * (np.minimum(r, r0) - r0))
    return np.where(r < r0, eps * e * e, 0.0)


def steric_energy_reference(pos, box, eps, omega, r0, r0_wall=None, periodic=(False, False, False)):
    """Node-node (all pairs) plus node-wall (the walls of the non-periodic axes) Morse energy; r0_wall:
    the walls' r0 (r0)."""
    r0_wall = r0 if r0_wall is None else r0_wall
    d = pos[:, None, :] - pos[None, :, :]
    r = np.sqrt((d ** 2).sum(-1))
    iu = np.triu_indices(len(pos), 1)
    e_nn = morse_energy(r[iu], eps, omega, r0).sum()
    walls = ~np.asarray(periodic, bool)
    dist = np.concatenate([pos[:, walls], np.asarray(box, float)[walls] - pos[:, walls]], axis=1)
    return float(e_nn + morse_energy(dist, eps, omega, r0_wall).sum())


# ---------------------------------------------------------------- numba kernels
@numba.njit(cache=True)
def _stretch(pos, bonds, rest, kappa_s, force, e_node):
    etot = 0.0
    for m in range(bonds.shape[0]):
        a, b = bonds[m, 0], bonds[m, 1]
        dx = pos[b, 0] - pos[a, 0]
        dy = pos[b, 1] - pos[a, 1]
        dz = pos[b, 2] - pos[a, 2]
        L = np.sqrt(dx * dx + dy * dy + dz * dz)
        k = kappa_s / rest[m]
        e = 0.5 * k * (L - rest[m]) ** 2
        etot += e
        e_node[a] += 0.5 * e
        e_node[b] += 0.5 * e
        f = k * (L - rest[m]) / L  # pulls a towards b when stretched
        _add_pair_force(force, a, b, f * dx, f * dy, f * dz)
    return etot


@numba.njit(cache=True)
def _bend(pos, triplets, c, force, e_node):
    """E = c |t1 - t2|^2 per triplet; c = kappa_b / (2 b0).  Scalars only (no temporaries: this runs
    every step)."""
    etot = 0.0
    for m in range(triplets.shape[0]):
        a, b, cc = triplets[m, 0], triplets[m, 1], triplets[m, 2]
        t1x = pos[b, 0] - pos[a, 0]
        t1y = pos[b, 1] - pos[a, 1]
        t1z = pos[b, 2] - pos[a, 2]
        t2x = pos[cc, 0] - pos[b, 0]
        t2y = pos[cc, 1] - pos[b, 1]
        t2z = pos[cc, 2] - pos[b, 2]
        i1 = 1.0 / np.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)   # two divisions a triplet, not twelve
        i2 = 1.0 / np.sqrt(t2x * t2x + t2y * t2y + t2z * t2z)
        t1x *= i1
        t1y *= i1
        t1z *= i1
        t2x *= i2
        t2y *= i2
        t2z *= i2
        dot = t1x * t2x + t1y * t2y + t1z * t2z
        e = c * 2.0 * (1.0 - dot)
        etot += e
        e_node[b] += e
        # dE/dd1 = -2c (I - t1 t1) t2 / L1 ; dE/dd2 = -2c (I - t2 t2) t1 / L2
        k1 = -2.0 * c * i1
        k2 = -2.0 * c * i2
        g1x = k1 * (t2x - dot * t1x)
        g1y = k1 * (t2y - dot * t1y)
        g1z = k1 * (t2z - dot * t1z)
        g2x = k2 * (t1x - dot * t2x)
        g2y = k2 * (t1y - dot * t2y)
        g2z = k2 * (t1z - dot * t2z)
        force[a, 0] += g1x          # d1 = r_b - r_a: -dE/dr_a = +dE/dd1
        force[a, 1] += g1y
        force[a, 2] += g1z
        force[b, 0] += -g1x + g2x
        force[b, 1] += -g1y + g2y
        force[b, 2] += -g1z + g2z
        force[cc, 0] -= g2x
        force[cc, 1] -= g2y
        force[cc, 2] -= g2z
    return etot


@numba.njit(cache=True, inline="always")
def _morse_dudr(r, eps, omega, r0):
    e = np.exp(-omega * (r - r0))
    return 2.0 * eps * omega * (1.0 - e) * e


@numba.njit(cache=True, inline="always")
def _walls(pos, a, box, periodic, eps, omega, r0, force, etot):
    """Morse node-wall terms of node a (the two walls of each non-periodic axis) added to force and
    to etot."""
    for q in range(3):
        if periodic[q]:
            continue
        for side in range(2):
            d = pos[a, q] if side == 0 else box[q] - pos[a, q]
            if d < r0:
                x = 1.0 - np.exp(-omega * (d - r0))
                etot += eps * x * x
                f = -_morse_dudr(d, eps, omega, r0)
                force[a, q] += f if side == 0 else -f
    return etot


@numba.njit(cache=True, inline="always")
def _morse_pair(pos, a, b, eps, omega, r0, force):
    """The node-node Morse term of nodes a and b when closer than r0 (|r_a - r_b|^2 < r0^2): its force
    added into `force`, its energy returned (0 otherwise).  One definition for the all-pairs loop and the
    pair lists, so they add the same terms in the same arithmetic."""
    dx = pos[a, 0] - pos[b, 0]
    dy = pos[a, 1] - pos[b, 1]
    dz = pos[a, 2] - pos[b, 2]
    rsq = dx * dx + dy * dy + dz * dz
    if not rsq < r0 * r0:
        return 0.0
    r = np.sqrt(rsq)
    x = 1.0 - np.exp(-omega * (r - r0))
    f = -_morse_dudr(r, eps, omega, r0) / r  # > 0: pushes a away from b
    _add_pair_force(force, a, b, f * dx, f * dy, f * dz)
    return eps * x * x


@numba.njit(cache=True)
def _steric(pos, box, periodic, eps, omega, r0, r0w, force):
    """Morse node-node (all pairs, brute force, r0) and node-wall (r0w); returns the energy."""
    n = pos.shape[0]
    etot = 0.0
    for a in range(n):
        for b in range(a + 1, n):
            etot += _morse_pair(pos, a, b, eps, omega, r0, force)
        etot = _walls(pos, a, box, periodic, eps, omega, r0w, force, etot)
    return etot


@numba.njit(cache=True)
def _steric_pairs(pos, r0):
    """All node pairs (a < b) closer than r0 (|r_a - r_b|^2 < r0^2, the test of _steric), sorted by
    (a, b).  The nodes are binned on a grid in (x, y) of cells a little wider than r0 (a counting
    sort, O(n)), and a node is tested only against the nodes of its own and the eight neighbouring
    cells: a pair closer than r0 cannot lie farther apart.  A flat or gently curved sheet so costs
    a few distance tests a node instead of the n/2 of the all-pairs loop."""
    n = pos.shape[0]
    keys = np.empty(16, np.int64)
    if n < 2:
        return keys[:0]
    h = r0 * (1.0 + 1e-9)        # wider than r0: rounding in the binning cannot split a close pair by 2 cells
    x0, y0 = pos[0, 0], pos[0, 1]
    x1, y1 = x0, y0
    for a in range(n):
        x0 = min(x0, pos[a, 0])
        x1 = max(x1, pos[a, 0])
        y0 = min(y0, pos[a, 1])
        y1 = max(y1, pos[a, 1])
    area = (x1 - x0) * (y1 - y0)
    if area > 16.0 * n * h * h:   # nodes spread far apart (a periodic axis): coarser cells bound the grid
        h = np.sqrt(area / (16.0 * n))
    ih = 1.0 / h
    nbx = int((x1 - x0) * ih) + 1
    nby = int((y1 - y0) * ih) + 1
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    cell = np.empty(n, np.int64)
    start = np.zeros(nbx * nby + 1, np.int64)
    for a in range(n):
        cx[a] = min(int((pos[a, 0] - x0) * ih), nbx - 1)
        cy[a] = min(int((pos[a, 1] - y0) * ih), nby - 1)
        cell[a] = cx[a] * nby + cy[a]
        start[cell[a] + 1] += 1
    for k in range(nbx * nby):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    members = np.empty(n, np.int64)
    for a in range(n):                # in node order: each cell lists its nodes ascending
        members[fill[cell[a]]] = a
        fill[cell[a]] += 1
    r0sq = r0 * r0
    m = 0
    for a in range(n):
        ylo, yhi = max(cy[a] - 1, 0), min(cy[a] + 1, nby - 1)
        for ix in range(max(cx[a] - 1, 0), min(cx[a] + 2, nbx)):
            # the three cells (ix, ylo..yhi) are one run of members: one loop, fewer mispredicted exits
            for t in range(start[ix * nby + ylo], start[ix * nby + yhi + 1]):
                b = members[t]
                dx = pos[a, 0] - pos[b, 0]
                dy = pos[a, 1] - pos[b, 1]
                dz = pos[a, 2] - pos[b, 2]
                if b > a and dx * dx + dy * dy + dz * dz < r0sq:
                    if m == keys.size:
                        bigger = np.empty(2 * m, np.int64)
                        bigger[:m] = keys
                        keys = bigger
                    keys[m] = a * n + b
                    m += 1
    return np.sort(keys[:m])


@numba.njit(cache=True)
def _steric_sorted(pos, box, periodic, eps, omega, r0, r0w, force):
    """_steric with the pairs from _steric_pairs: the same terms added in the same order (pairs by
    (a, b), the walls of node a after its pairs), so the result is bit-identical."""
    n = pos.shape[0]
    keys = _steric_pairs(pos, r0)
    etot = 0.0
    k = 0
    for a in range(n):
        hi = (a + 1) * n
        while k < keys.size and keys[k] < hi:
            b = keys[k] - a * n
            k += 1
            etot += _morse_pair(pos, a, b, eps, omega, r0, force)
        etot = _walls(pos, a, box, periodic, eps, omega, r0w, force, etot)
    return etot


STERIC_SKIN = 0.5   # lattice units: the pair list holds the pairs closer than r0 + skin


def steric_list(n):
    """An empty pair list for n nodes (ref, keys) for _steric_listed: ref the positions it was built
    at (NaN: not built), keys[0] the number of pairs and keys[1:] the pairs (a * n + b)."""
    return np.full((n, 3), np.nan), np.zeros(1 + 32 * n, np.int64)


@numba.njit(cache=True)
def _steric_listed(pos, box, periodic, eps, omega, r0, r0w, force, ref, keys):
    """_steric_sorted with the pairs taken from a list of the pairs closer than r0 + STERIC_SKIN, rebuilt
    only when a node has moved more than 0.45 skin since it was built: until then no pair outside the
    list can have come closer than r0 (two nodes close in by at most 0.9 skin; the 0.1 left covers
    rounding).  The pairs closer than r0 are filtered from the list with the
    test of _steric, in the list's (a, b) order, so the terms and their order are _steric_sorted's and
    the result is bit-identical.  ref, keys: steric_list(n), kept between calls."""
    n = pos.shape[0]
    lim = (0.45 * STERIC_SKIN) ** 2
    fresh = False
    for a in range(n):
        dx = pos[a, 0] - ref[a, 0]
        dy = pos[a, 1] - ref[a, 1]
        dz = pos[a, 2] - ref[a, 2]
        if not dx * dx + dy * dy + dz * dz <= lim:     # NaN (never built) included
            fresh = True
            break
    if fresh:
        found = _steric_pairs(pos, r0 + STERIC_SKIN)
        m = found.size
        if m < keys.size:
            keys[0] = m
            keys[1:m + 1] = found
            ref[:] = pos
        else:             # more pairs than the list holds (a crumpled sheet): this step from `found` alone
            ref[0, 0] = np.nan
        lst = found
    else:
        lst = keys[1:keys[0] + 1]
    etot = 0.0
    k = 0
    for a in range(n):
        hi = (a + 1) * n          # the keys of node a's pairs are a * n + b < (a + 1) * n: no division a pair
        while k < lst.size and lst[k] < hi:
            b = lst[k] - a * n
            k += 1
            etot += _morse_pair(pos, a, b, eps, omega, r0, force)
        etot = _walls(pos, a, box, periodic, eps, omega, r0w, force, etot)
    return etot


@numba.njit(cache=True, parallel=True)
def sheet_forces(pos, bonds, rest, kappa_s, triplets, c, box, periodic, eps, omega, r0, r0w, weight, nbr_ref,
                 nbr_keys, f, es_node, eb_node, energies):
    """Node forces into f (n, 3) (zeroed first), per-node stretch / bend energies, and
    energies[:] = (stretch, bend, steric).  c = kappa_b / (2 b0); r0 node-node, r0w node-wall Morse r0;
    weight along -z; nbr_ref, nbr_keys: the steric pair list (steric_list), updated here.  Two tasks
    side by side: the stretch into f, the bending and the steric terms into their own arrays (on a
    16 x 16 sheet 7-8 microseconds against 7 + 3; a parallel region's start and join cost about 2.5),
    added after: f = stretch + (bend + steric) - weight."""
    n = f.shape[0]
    fb = np.zeros((n, 3))
    fs = np.zeros((n, 3))
    for task in numba.prange(2):
        if task == 0:
            f[:] = 0.0
            es_node[:] = 0.0
            energies[0] = _stretch(pos, bonds, rest, kappa_s, f, es_node)
        else:
            eb_node[:] = 0.0
            energies[1] = _bend(pos, triplets, c, fb, eb_node)
            energies[2] = _steric_listed(pos, box, periodic, eps, omega, r0, r0w, fs, nbr_ref, nbr_keys)
    for a in range(n):
        f[a, 0] += fb[a, 0] + fs[a, 0]
        f[a, 1] += fb[a, 1] + fs[a, 1]
        f[a, 2] += (fb[a, 2] + fs[a, 2]) - weight


def make_sheet_forces(network, kappa_s, kappa_b, eps, omega, r0, box, weight, r0_wall=None, periodic=None):
    """Build force(pos) -> (force[n,3], energies dict, per-node stretch, per-node bend).

    All arguments in lattice units; weight = V (rho_s - rho_0) g per node (>= 0),
    acting along -z; r0_wall: the Morse r0 of the walls (default r0); periodic: the (3,) axes without
    walls (default none).  forces.args: the arguments of sheet_forces after pos (for the engine's
    jitted driver).
    """
    bonds, rest, triplets = network.bonds, network.rest, network.triplets
    c = kappa_b / (2.0 * network.b0)
    box = np.asarray(box, float)
    periodic = np.zeros(3, np.bool_) if periodic is None else np.asarray(periodic, np.bool_)
    r0w = float(r0 if r0_wall is None else r0_wall)

    nbr_ref, nbr_keys = steric_list(network.n_i * network.n_j)

    def forces(pos):
        n = pos.shape[0]
        f = np.empty((n, 3))
        es_node = np.empty(n)
        eb_node = np.empty(n)
        e = np.empty(3)
        sheet_forces(pos, bonds, rest, kappa_s, triplets, c, box, periodic, eps, omega, r0, r0w, weight, nbr_ref,
                     nbr_keys, f, es_node, eb_node, e)
        return f, {"stretch": e[0], "bend": e[1], "steric": e[2]}, es_node, eb_node

    forces.args = (bonds, rest, float(kappa_s), triplets, float(c), box, periodic, float(eps), float(omega),
                   float(r0), r0w, float(weight), nbr_ref, nbr_keys)
    return forces


@numba.njit(cache=True)
def add_displaced_buoyancy(f, cnode, beta, C_ref, gV):
    """The solid sheet's buoyancy (spec "displaced"): f[k, z] += gV sum_i beta_i (cnode[k, i] - C_ref_i),
    cnode the species at the nodes (kernel.interpolate_weighted of C), gV = g V rho0 per node.  Each
    node then weighs V (rho_s - rho_local) g instead of V (rho_s - rho0) g."""
    for k in range(f.shape[0]):
        d = 0.0
        for i in range(beta.shape[0]):
            d += beta[i] * (cnode[k, i] - C_ref[i])
        f[k, 2] += gV * d


def displaced_buoyancy_reference(conc, positions, beta, C_ref, gV):
    """Numpy reference of add_displaced_buoyancy with its interpolation: the z force per node."""
    from .kernel import interpolate_reference
    c = interpolate_reference(conc, positions)
    return gV * ((c - np.asarray(C_ref)[None, :]) * np.asarray(beta)[None, :]).sum(axis=1)


def face_points(pos, n_i, n_j, offset, box=None):
    """Points `offset` along each node's unit normal (the side that is +z in the flat sheet).

    Normal = d r / d i  x  d r / d j from second-order differences on the node grid (one-sided
    at the edges, numpy.gradient); a degenerate normal (folded onto itself) falls back to +z.
    box: clip the points into [0, box] so that a sheet touching the lid still reacts inside.
    """
    r = np.asarray(pos, float).reshape(n_i, n_j, 3)
    ti = np.gradient(r, axis=0)
    tj = np.gradient(r, axis=1)
    nrm = np.cross(ti, tj).reshape(-1, 3)
    length = np.linalg.norm(nrm, axis=1)
    ok = length > 1e-12
    nrm[ok] /= length[ok, None]
    nrm[~ok] = (0.0, 0.0, 1.0)
    out = np.asarray(pos, float) + offset * nrm
    if box is not None:
        np.clip(out, 0.0, np.asarray(box, float), out=out)
    return out


@numba.njit(cache=True)
def face_points_into(pos, n_i, n_j, offset, box, out):
    """Numba version of face_points (same arithmetic) writing into out; box: clip bounds (3,)."""
    for i in range(n_i):
        for j in range(n_j):
            k = i * n_j + j
            ti = np.empty(3)
            tj = np.empty(3)
            for q in range(3):
                if n_i == 1:
                    ti[q] = 0.0
                elif i == 0:
                    ti[q] = (pos[k + n_j, q] - pos[k, q]) / 1.0
                elif i == n_i - 1:
                    ti[q] = (pos[k, q] - pos[k - n_j, q]) / 1.0
                else:
                    ti[q] = (pos[k + n_j, q] - pos[k - n_j, q]) / 2.0
                if n_j == 1:
                    tj[q] = 0.0
                elif j == 0:
                    tj[q] = (pos[k + 1, q] - pos[k, q]) / 1.0
                elif j == n_j - 1:
                    tj[q] = (pos[k, q] - pos[k - 1, q]) / 1.0
                else:
                    tj[q] = (pos[k + 1, q] - pos[k - 1, q]) / 2.0
            nx = ti[1] * tj[2] - ti[2] * tj[1]
            ny = ti[2] * tj[0] - ti[0] * tj[2]
            nz = ti[0] * tj[1] - ti[1] * tj[0]
            length = np.sqrt(nx * nx + ny * ny + nz * nz)
            if length > 1e-12:
                nx /= length
                ny /= length
                nz /= length
            else:
                nx, ny, nz = 0.0, 0.0, 1.0
            out[k, 0] = min(max(pos[k, 0] + offset * nx, 0.0), box[0])
            out[k, 1] = min(max(pos[k, 1] + offset * ny, 0.0), box[1])
            out[k, 2] = min(max(pos[k, 2] + offset * nz, 0.0), box[2])
    return out

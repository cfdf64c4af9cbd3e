"""Chemistry on the sheet: eqns (4) and (6) at the catalytic nodes.

Node k carrying enzyme e consumes its substrate at S K_d = S r_m C / (K_M + C) mol/s
(S: enzyme-coated area per node, r_m = r_m,sheet of the scene's caption, C the
substrate concentration interpolated to the node with the IB kernel) and makes each
tracked product at yield x that rate (fullsim.chemistry: moles of product per mole of
substrate).  The rates are spread onto the lattice with the same kernel, so the
lattice receives exactly what the nodes react: the total substrate taken out equals
the node total, and the products equal yield x that, to round-off.

Only what the scene needs: an enzyme whose substrate is not a lattice species does
no work (its nodes are dropped when the reaction is built), and its products need
no field.
"""
from dataclasses import dataclass

import numba
import numpy as np

from .. import chemistry
from . import kernel


@dataclass(frozen=True)
class NodeReaction:
    """One enzyme on a set of nodes, with the lattice species it touches."""

    enzyme: str
    nodes: np.ndarray        # (m,) node indices carrying this enzyme
    r_max: float             # mol / (m^2 s), r_m,sheet
    K_M: float               # mol / m^3
    substrate: int           # species index on the lattice
    species: np.ndarray      # (k,) species indices: substrate first, then products
    coeffs: np.ndarray       # (k,) -1 for the substrate, + yield for each product


def build_reactions(enzyme_of_node, r_max, species):
    """enzyme_of_node: sequence of enzyme names or '' per node; r_max: {enzyme: mol/(m^2 s)};
    species: lattice species names in order.  Returns the list of active NodeReaction."""
    enzyme_of_node = np.asarray(enzyme_of_node, dtype=object)
    species = [chemistry.ALIASES.get(s, s) for s in species]
    out = []
    for name in sorted({e for e in enzyme_of_node if e}):
        enz = chemistry.enzyme(name)  # raises on an unknown enzyme
        if name not in r_max:
            raise ValueError(f"sheet enzyme {name!r} has no rate: give r_max[{name!r}] in mol/(m^2 s)")
        if not r_max[name] >= 0:
            raise ValueError(f"r_max[{name!r}] = {r_max[name]}; must be >= 0 mol/(m^2 s)")
        if enz.substrate not in species:
            continue  # substrate absent: no reaction work, no product fields
        idx, coef = [species.index(enz.substrate)], [-1.0]
        for prod, y in enz.product_yield().items():
            if prod not in species:
                raise ValueError(f"enzyme {name!r} makes {prod!r} but it is not a lattice species "
                                 f"(species: {species})")
            idx.append(species.index(prod))
            coef.append(y)
        out.append(NodeReaction(name, np.flatnonzero(enzyme_of_node == name).astype(np.int64),
                                float(r_max[name]), enz.K_M_si, idx[0],
                                np.array(idx, np.int64), np.array(coef)))
    return out


def node_rates_reference(conc_at_nodes, area, r_max, K_M):
    """mol/s of substrate consumed at each node; negative concentrations count as zero."""
    c = np.maximum(conc_at_nodes, 0.0)
    return area * r_max * c / (K_M + c)


@numba.njit(cache=True, fastmath={"contract"})
def react_weighted(conc, cells, W, nodes, sub, species, coeffs, area, r_max, K_M, to_conc, source):
    """Sample substrate, Michaelis-Menten rate, spread -rate / +yield*rate; returns mol/s total.
    cells, W: the kernel's cells and weights of every node (kernel.node_weights).  The substrate is summed
    as the velocity is (kernel._interpolate3: one partial sum per z cell of the support, weighted along z
    at the end), and each species' amount spread row by row in the source's precision (kernel._spread3)."""
    _, nx, ny, nz = conc.shape
    cs = conc[sub].reshape(nx * ny * nz)
    src = source.reshape((source.shape[0], nx * ny * nz))
    T = src.dtype.type
    total = 0.0
    for m in range(nodes.shape[0]):
        p = nodes[m]
        z0 = cells[p, 2, 0]
        d1, d2, d3 = cells[p, 2, 1] - z0, cells[p, 2, 2] - z0, cells[p, 2, 3] - z0
        w0, w1, w2, w3 = W[p, 2, 0], W[p, 2, 1], W[p, 2, 2], W[p, 2, 3]
        s0 = s1 = s2 = s3 = 0.0
        for a in range(kernel.SUPPORT):
            xb = cells[p, 0, a] * ny
            wa = W[p, 0, a]
            for b in range(kernel.SUPPORT):
                k = (xb + cells[p, 1, b]) * nz + z0
                wab = wa * W[p, 1, b]
                s0, s1, s2, s3 = kernel.row_sums(cs, k, d1, d2, d3, wab, s0, s1, s2, s3)
        c = max((w0 * s0 + w1 * s1) + (w2 * s2 + w3 * s3), 0.0)
        rate = area * r_max * c / (K_M + c)
        total += rate
        amount = rate * to_conc
        for q in range(species.shape[0]):
            o = src[species[q]]
            aq = coeffs[q] * amount
            for a in range(kernel.SUPPORT):
                xb = cells[p, 0, a] * ny
                wa = W[p, 0, a]
                for b in range(kernel.SUPPORT):
                    k = (xb + cells[p, 1, b]) * nz + z0
                    kernel.add_row(o, k, d1, d2, d3, (wa * W[p, 1, b]) * aq, w0, w1, w2, w3, T)
    return total


@numba.njit(cache=True)
def _react(conc, positions, periodic, nodes, sub, species, coeffs, area, r_max, K_M, to_conc, source):
    n = positions.shape[0]
    cells = np.empty((n, 3, kernel.SUPPORT), np.int64)
    W = np.empty((n, 3, kernel.SUPPORT))
    kernel.node_weights(positions, conc.shape[1], conc.shape[2], conc.shape[3], periodic, cells, W)
    return react_weighted(conc, cells, W, nodes, sub, species, coeffs, area, r_max, K_M, to_conc, source)


def make_sheet_chemistry(reactions, area, to_conc):
    """Factory: react(conc, positions, source) adds each reaction's concentration change into
    source[species, nx, ny, nz] and returns {enzyme: mol/s}.

    area: enzyme-coated area per node (m^2); to_conc: factor turning mol/s at a node into the
    source's units (e.g. dt / dx^3 for a concentration change per step in mol/m^3)."""
    if not area > 0:
        raise ValueError(f"coated area per node = {area}; must be > 0 m^2")

    def react(conc, positions, source, every=1, periodic=kernel.NOT_PERIODIC):
        """every: the amounts of `every` steps at once (domain.species_every); periodic: the (3,)
        axes on which the kernel wraps."""
        per = np.asarray(periodic, np.bool_)
        return {r.enzyme: _react(conc, positions, per, r.nodes, r.substrate, r.species, r.coeffs,
                                 area, r.r_max, r.K_M, to_conc * every, source) for r in reactions}

    react.area, react.to_conc = float(area), float(to_conc)
    return react


def react_reference(reactions, conc, positions, source, area, to_conc, periodic=(False, False, False)):
    """Numpy reference of make_sheet_chemistry(...)(conc, positions, source)."""
    out = {}
    for r in reactions:
        p = positions[r.nodes]
        c = kernel.interpolate_reference(conc[[r.substrate]], p, periodic)[:, 0]
        rate = node_rates_reference(c, area, r.r_max, r.K_M)
        vals = (rate * to_conc)[:, None] * r.coeffs[None, :]
        tmp = kernel.spread_reference(vals, p, np.zeros((len(r.species),) + conc.shape[1:]), periodic)
        for q, s in enumerate(r.species):
            source[s] += tmp[q]
        out[r.enzyme] = float(rate.sum())
    return out

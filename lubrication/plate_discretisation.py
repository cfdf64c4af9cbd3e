"""Finite volumes for the plate model (lubrication.plate): grids, operators, the residual of the
index-1 DAE, its exact sparse Jacobian, and the state-vector layout.

The chamber [0, 1] x [0, width] has a grid fitted to the sheet (_axis): the sheet is round(side n) equal
cells each way (dx by dy), and cells of the same sides reach out to the walls, the cell at a wall taking
up the remainder.  The sheet's cells are chamber cells and its edges chamber faces, so the c~ values
beside every sheet face are at hand; where the sheet's edges lie on faces of n this is the square grid
of side 1/n.  Off the sheet the fluxes of c and of the open layer are finite volumes on that grid.

On every sheet face (x-faces and y-faces alike), with hL, hR the heights either side:

* the lower layer's face mobility m^- = 2 hL^2 hR^2 / (hL + hR), the inverse of the exact mean of
  h^-3 over the segment from hL to hR; the upper layer's m^+ the same in g = H/h0 - h.  In one
  lateral dimension q^- + q^+ = 0 combines them into 1/M = 1/m^- + 1/m^+: the 1D solver's face
  mobility (lubrication.discretisation), so a y-uniform plate gives the 1D discrete equations.
* W = B lap^2 h on the cells (13-point stencil); grad W at a face by the two cells beside it.
* free edges: two ghost cells per edge by linear extrapolation along the normal (h_nn = h_nnn = 0 on
  the edge face; corners as the tensor product), and the ghost of W is -W of the edge cell
  (lap^2 h = 0 on the edge face: p^+ = p^-).  There the net flux is zero, q^- = -M (grad_n W - G_n).
* a sheet edge on a chamber wall is a plane of symmetry: mirror ghosts, no flux of either layer.  A
  strip across the chamber is then the 1D model, and a quarter of a symmetric layout holds the whole.

State vector: [c (chamber cells), h (sheet cells), P (sheet cells)], each row-major with x first;
this class owns the layout.  P is fixed to 0 in one cell (the pressure's gauge: only grad P enters),
which takes the place of that cell's redundant flux balance.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from .plate import PlateModel

__all__ = ["PlateDiscretisation"]

MIN_CELLS = 6
# the model numbers that enter the residual only at evaluation (PlateDiscretisation.with_model)
WITH_MODEL_KEYS = ("Q", "cini_over_C0", "KM_over_C0", "sheet_buoyancy_over_C0", "sheet_weight", "contact_strength",
                   "contact_range", "contact_width", "lift")
FACE_VARS = ("hL", "hR", "dW", "cL", "cR", "PL", "PR")   # a face's local unknowns (_faces' partials), in fill order


GHOSTS = {"free": {1: (2.0, -1.0), 2: (3.0, -2.0)},   # linear extrapolation: h_nn = h_nnn = 0 on the face
          "wall": {1: (1.0, 0.0), 2: (0.0, 1.0)}}    # mirror image: a plane of symmetry


def _ext1(n, kinds=("free", "free")):
    """(n + 4, n): two ghost cells per end, by the rule of that end's kind (GHOSTS)."""
    rows, cols, vals = list(range(2, n + 2)), list(range(n)), [1.0] * n
    for g in (1, 2):
        for k in range(2):
            for end, kind in enumerate(kinds):
                w = GHOSTS[kind][g][k]
                if w:
                    rows.append(2 - g if end == 0 else n + 1 + g)
                    cols.append(k if end == 0 else n - 1 - k)
                    vals.append(w)
    return sp.csr_matrix((vals, (rows, cols)), shape=(n + 4, n))


def _band(n_rows, n_cols, offsets, weights):
    """(n_rows, n_cols) with weights[k] at column row + offsets[k]."""
    r = np.arange(n_rows)
    rows = np.repeat(r, len(offsets))
    cols = (r[:, None] + np.asarray(offsets)).ravel()
    return sp.csr_matrix((np.tile(weights, n_rows), (rows, cols)), shape=(n_rows, n_cols))


def _covered_fraction(xe, ye, patches, masks=()):
    """Fraction of each cell of the tensor grid covered by the union of the patches less the union of
    the masks, exactly: the rectangles' edges cut the plane into atoms that each lie wholly inside or
    outside every rectangle."""
    rects = tuple(patches) + tuple(masks)
    if not patches:
        return np.zeros((xe.size - 1, ye.size - 1))
    ax = np.unique([v for p in rects for v in (p.x0, p.x1)])
    ay = np.unique([v for p in rects for v in (p.y0, p.y1)])
    mx, my = 0.5 * (ax[1:] + ax[:-1]), 0.5 * (ay[1:] + ay[:-1])
    inside = lambda ps: np.any([np.outer((p.x0 < mx) & (mx < p.x1), (p.y0 < my) & (my < p.y1))   # noqa: E731
                                for p in ps], axis=0) if ps else np.zeros((mx.size, my.size), bool)
    active = inside(patches) & ~inside(masks)                         # (atoms x, atoms y)

    def overlap(e, a):   # (cells, atoms): length of cell k inside atom l
        return np.clip(np.minimum(e[1:, None], a[None, 1:]) - np.maximum(e[:-1, None], a[None, :-1]), 0, None)

    Ox, Oy = overlap(xe, ax), overlap(ye, ay)
    area = np.outer(np.diff(xe), np.diff(ye))
    return np.minimum(Ox @ active.astype(float) @ Oy.T / area, 1.0)


def _axis(a, b, length, n, name):
    """One axis of the chamber [0, length] for a sheet on [a, b]: its cell edges, the sheet's first and
    end cell, and their side d.  The sheet has round((b - a) n) equal cells; beside it cells of the same
    side reach to the walls, the remainder taken up by the cell at the wall (1/2 to 3/2 of d), so the
    cell beside a free edge is always a whole one and the sheet's edges are faces.  With the sheet's
    edges on faces of n it is the square grid of side 1/n."""
    ns = max(1, int(round((b - a) * n)))
    d = (b - a) / ns

    def gap_cells(gap, edge):
        if gap <= 1e-9 * length:
            return np.zeros(0)
        if abs(gap / d - 1.0) < 1e-6:
            return np.array([gap])
        k = max(2, int(round(gap / d)))   # two or more: the cell beside the sheet is a whole one
        if gap < 1.5 * d * (1 - 1e-9):
            raise ValueError(f"n = {n} puts the sheet's {name}-edge at {edge:g} within 1.5 cells ({gap / d:.3g}) "
                             f"of the chamber wall: the cell at the wall would be under half a cell; use n >= "
                             f"{math.ceil(1.5 / gap)} or one that puts the edge on a face")
        return np.array([gap - (k - 1) * d] + [d] * (k - 1))

    left, right = gap_cells(a, a), gap_cells(length - b, b)[::-1]
    widths = np.concatenate([left, np.full(ns, d), right])
    edges = np.concatenate([[0.0], np.cumsum(widths)])
    edges[-1] = length
    i0 = left.size
    edges[i0], edges[i0 + ns] = a, b
    return edges, i0, i0 + ns, d


def _axis_laplacian(w):
    """d^2/dx^2 with no flux through the ends on cells of sides w (finite volumes: each face's flux by the
    distance between the centres beside it)."""
    n = w.size
    D = _band(n - 1, n, [0, 1], [-1.0, 1.0])
    dist = 0.5 * (w[1:] + w[:-1])
    return (-sp.diags(1.0 / w) @ D.T @ sp.diags(1.0 / dist) @ D).tocsr()


class PlateDiscretisation:
    """Grids, operators and state layout of one plate model with n cells per chamber length."""

    def __init__(self, model: PlateModel, n: int):
        if not (isinstance(n, (int, np.integer)) and n >= 8):
            raise ValueError(f"n = {n!r} is not allowed: it must be an integer >= 8 (cells per chamber length)")
        n = int(n)
        self.model, self.n = model, n
        s = model.sheet
        self.xe, self.ia, ib, self.dx = _axis(s.x0, s.x1, 1.0, n, "x")
        self.ye, self.ja, jb, self.dy = _axis(s.y0, s.y1, model.width, n, "y")
        self.Nx, self.Ny = self.xe.size - 1, self.ye.size - 1
        self.wx, self.wy = np.diff(self.xe), np.diff(self.ye)      # chamber cell sides
        self.nx, self.ny = ib - self.ia, jb - self.ja
        if min(self.nx, self.ny) < MIN_CELLS:
            raise ValueError(f"n = {n} gives the sheet {self.nx} x {self.ny} cells: at least {MIN_CELLS} needed "
                             f"each way; use n >= {math.ceil(MIN_CELLS / min(s.x1 - s.x0, s.y1 - s.y0))}")
        for p in model.patches:
            if p.x1 - p.x0 < 2 * self.dx * (1 - 1e-9) or p.y1 - p.y0 < 2 * self.dy * (1 - 1e-9):
                least = math.ceil(2 / min(p.x1 - p.x0, p.y1 - p.y0))
                raise ValueError(f"n = {n} is too coarse for the patch {p}: a side is under two cells "
                                 f"({self.dx:g} x {self.dy:g}); use n >= {least}")
        self.xc = 0.5 * (self.xe[1:] + self.xe[:-1])
        self.yc = 0.5 * (self.ye[1:] + self.ye[:-1])
        self.x = self.xc[self.ia:ib]
        self.y = self.yc[self.ja:jb]
        self.patch_fraction = _covered_fraction(self.xe, self.ye, model.patches, model.masks).ravel()
        self.cell_area = np.outer(self.wx, self.wy).ravel()       # of the chamber cells, in L^2
        self.n_chamber, self.n_sheet = self.Nx * self.Ny, self.nx * self.ny
        self.n_species = max(1, len(model.species))
        self.n_c = self.n_species * self.n_chamber     # the c block: each species on every chamber cell, in turn
        self.c_index = np.arange(self.n_c)
        self.h_index = self.n_c + np.arange(self.n_sheet)
        self.p_index = self.n_c + self.n_sheet + np.arange(self.n_chamber)
        self.size = self.n_c + self.n_sheet + self.n_chamber
        self._reaction_fractions = self._fractions(model)
        # the drive's c: sum over the species of weight x depletion (one species: c itself)
        weights = [s.weight for s in model.species] or [1.0]
        self.W = sp.hstack([w * sp.identity(self.n_chamber, format="csr") for w in weights], format="csr")
        on = np.zeros((self.Nx, self.Ny), bool)
        on[self.ia:ib, self.ja:jb] = True
        self.on_sheet = on.ravel()           # chamber cells under the sheet
        self.gauge = self.ia * self.Ny + self.ja   # the chamber cell (the sheet's first) whose P is 0
        # the open chamber's conductance (H/h0)^3; 0 with the edge closure, whose P lives on the sheet only
        self.whole = model.chamber == "whole"
        self.O = model.ceiling ** 3 if self.whole else 0.0
        pinned = np.zeros(self.n_chamber, bool)
        pinned[self.gauge] = True
        if not self.whole:
            pinned |= ~self.on_sheet
        self.pinned = pinned                 # P rows replaced by P = 0
        # a sheet edge on a chamber wall is a plane of symmetry (no flux through it); elsewhere free
        self.edge_kinds = {"x": tuple("wall" if i in (0, self.Nx) else "free" for i in (self.ia, ib)),
                           "y": tuple("wall" if j in (0, self.Ny) else "free" for j in (self.ja, jb))}
        self._numbers(model)
        self._build()

    def _numbers(self, m):
        self.e, self.ci, self.kmci, self.G = m.h0_over_H, m.cini_over_C0, m.KM_over_C0 + m.cini_over_C0, m.ceiling
        self.sb = m.buoyancy_over_C0   # the sheet's buoyancy in the drive (c_ini/C0 unless the sheet's weight is given)
        s = m.sheet
        self.lift_total = m.lift * m.sheet_weight * (s.x1 - s.x0) * (s.y1 - s.y0)   # the lift's force, in p L^2
        # every species (D, c_ini/C0) and enzyme (substrate, products, Q, (K_M + c_ini)/C0, c_ini/C0, where) in one
        # form; the one-reactant model is one species and one enzyme without products
        if m.species:
            self.species = [(s.D, s.cini_over_C0) for s in m.species]
            self.reactions = [(r.substrate, tuple(r.products), r.Q, r.KM_over_C0 + m.species[r.substrate].cini_over_C0,
                               m.species[r.substrate].cini_over_C0, f)
                              for r, f in zip(m.reactions, self._reaction_fractions)]
        else:
            self.species = [(m.D, m.cini_over_C0)]
            self.reactions = [(0, (), m.Q, self.kmci, self.ci, self._reaction_fractions[0])]

    def _fractions(self, m):
        """Each enzyme's share of each chamber cell: the covered fraction of its patches less its masks, and for
        a wall enzyme 1 / (the cell's side normal to the wall) in the cells beside that wall (a rate per wall
        area made a rate per volume)."""
        if not m.species:
            return [self.patch_fraction]
        out = []
        for r in m.reactions:
            f = _covered_fraction(self.xe, self.ye, r.patches, r.masks).reshape(self.Nx, self.Ny)
            for w in r.walls:
                if w == "x_lo":
                    f[0, :] += 1.0 / self.wx[0]
                elif w == "x_hi":
                    f[-1, :] += 1.0 / self.wx[-1]
                elif w == "y_lo":
                    f[:, 0] += 1.0 / self.wy[0]
                else:
                    f[:, -1] += 1.0 / self.wy[-1]
            out.append(f.ravel())
        return out

    def with_model(self, **changes) -> PlateDiscretisation:
        """This grid with the model's numbers changed where no operator holds them (WITH_MODEL_KEYS: the
        reaction, the sheet's weight and buoyancy, the contact's range and width, its strength while it stays
        on): a shallow copy, no rebuild, for continuation in one of them."""
        bad = sorted(set(changes) - set(WITH_MODEL_KEYS))
        if self.model.species and set(changes) & {"Q", "cini_over_C0", "KM_over_C0"}:
            bad = sorted(set(changes) & {"Q", "cini_over_C0", "KM_over_C0"})
        if bad:
            raise ValueError(f"with_model: {bad} are held by the operators; allowed: {list(WITH_MODEL_KEYS)} "
                             f"(build a new PlateDiscretisation for the others)")
        if "contact_strength" in changes and (changes["contact_strength"] > 0) != (self.model.contact_strength > 0):
            raise ValueError("with_model: contact_strength may not switch the contact on or off (its Jacobian "
                             "terms are built only where it is on)")
        import copy
        other = copy.copy(self)
        other.model = self.model.replace(**changes)
        other._numbers(other.model)
        return other

    # ------------------------------------------------------------------ operators
    def _build(self):
        nx, ny, dx, dy = self.nx, self.ny, self.dx, self.dy
        Ex, Ey = _ext1(nx, self.edge_kinds["x"]), _ext1(ny, self.edge_kinds["y"])
        E = sp.kron(Ex, Ey, format="csr")                       # sheet -> ghost-extended (nx+4)(ny+4)
        sel = lambda n: _band(n, n + 4, [2], [1.0])            # noqa: E731  interior of an extended axis
        d4 = lambda n: _band(n, n + 4, [0, 1, 2, 3, 4], [1.0, -4.0, 6.0, -4.0, 1.0])   # noqa: E731
        d2 = lambda n: _band(n, n + 4, [1, 2, 3], [1.0, -2.0, 1.0])   # noqa: E731
        cross = 2.0 if self.model.bending == "plate" else 0.0   # the network's triplets have no h_xxyy term
        L4 = (sp.kron(d4(nx), sel(ny)) / dx**4 + cross * sp.kron(d2(nx), d2(ny)) / (dx * dy)**2
              + sp.kron(sel(nx), d4(ny)) / dy**4)
        self.L4 = (L4 @ E).tocsr()        # lap^2 (or h_xxxx + h_yyyy) on the sheet cells, ghosts eliminated

        def face_diff(n, d, edge_w):   # (n+1, n): (v_f - v_{f-1}) / d on the faces, edge rows edge_w * (+-v)
            G = sp.lil_matrix((n + 1, n))
            for f in range(1, n):
                G[f, f], G[f, f - 1] = 1.0, -1.0
            G[0, 0], G[n, n - 1] = edge_w, -edge_w
            return G.tocsr() / d

        grad_w = lambda n, d: face_diff(n, d, 2.0)   # noqa: E731  ghost W = -W at the edges

        def div(n, d):      # (n, n+1): cells from faces
            return (_band(n, n + 1, [1], [1.0]) - _band(n, n + 1, [0], [1.0])) / d

        def edge(n, kinds):   # (free, inner): 1 on free-edge faces, 1 on inner faces; a wall face has neither
            free, inner = np.zeros(n + 1), np.ones(n + 1)
            inner[[0, n]] = 0.0
            free[[0, n]] = [kind == "free" for kind in kinds]
            return free, inner

        self.axes = []
        Iy, Ix = sp.identity(ny, format="csr"), sp.identity(nx, format="csr")
        for axis in ("x", "y"):
            if axis == "x":
                SL = sp.kron(_band(nx + 1, nx + 4, [1], [1.0]), sel(ny)) @ E
                SR = sp.kron(_band(nx + 1, nx + 4, [2], [1.0]), sel(ny)) @ E
                GW, DIV, d = sp.kron(grad_w(nx, dx), Iy), sp.kron(div(nx, dx), Iy), dx
                w_cell = np.repeat(self.wx, self.Ny)
                free, inner = (np.kron(v, np.ones(ny)) for v in edge(nx, self.edge_kinds["x"]))
                f, j = np.meshgrid(np.arange(nx + 1), np.arange(ny), indexing="ij")
                cl = np.clip(self.ia + f - 1, 0, self.Nx - 1) * self.Ny + self.ja + j
                cr = np.clip(self.ia + f, 0, self.Nx - 1) * self.Ny + self.ja + j
            else:
                SL = sp.kron(sel(nx), _band(ny + 1, ny + 4, [1], [1.0])) @ E
                SR = sp.kron(sel(nx), _band(ny + 1, ny + 4, [2], [1.0])) @ E
                GW, DIV, d = sp.kron(Ix, grad_w(ny, dy)), sp.kron(Ix, div(ny, dy)), dy
                w_cell = np.tile(self.wy, self.Nx)
                free, inner = (np.kron(np.ones(nx), v) for v in edge(ny, self.edge_kinds["y"]))
                i, g = np.meshgrid(np.arange(nx), np.arange(ny + 1), indexing="ij")
                cl = (self.ia + i) * self.Ny + np.clip(self.ja + g - 1, 0, self.Ny - 1)
                cr = (self.ia + i) * self.Ny + np.clip(self.ja + g, 0, self.Ny - 1)
            nf = free.size
            CL = sp.csr_matrix((np.ones(nf), (np.arange(nf), cl.ravel())), shape=(nf, self.n_chamber))
            CR = sp.csr_matrix((np.ones(nf), (np.arange(nf), cr.ravel())), shape=(nf, self.n_chamber))
            # the side of a free edge face that is open chamber: +1 on the right, -1 on the left
            sJ = free * np.where(self.on_sheet[cr.ravel()], -1.0, 1.0)
            B = self.model.B
            self.axes.append(dict(SL=SL.tocsr(), SR=SR.tocsr(), GWL=(GW @ (B * self.L4)).tocsr(),
                                  GW0=GW.tocsr(), GW0_ones=GW @ np.ones(GW.shape[1]), DIV=DIV.tocsr(), CL=CL, CR=CR,
                                  edge=free, inner=inner, sJ=sJ, d=d,
                                  DIVC=(sp.diags(1.0 / w_cell) @ (CL.T - CR.T)).tocsr(),
                                  # one product each for the faces' h values and their c and P values
                                  H3=sp.vstack([SL, SR, GW @ (B * self.L4)], format="csr"),
                                  C2=sp.vstack([CL, CR], format="csr"), nf=nf))
        # the lift's column integral per unit force: a Gaussian about the sheet's centre, normalised on the cells
        sh = self.model.sheet
        gx = np.exp(-0.5 * ((self.xc - 0.5 * (sh.x0 + sh.x1)) / self.model.lift_sigma) ** 2)
        gy = np.exp(-0.5 * ((self.yc - 0.5 * (sh.y0 + sh.y1)) / self.model.lift_sigma) ** 2)
        g = np.outer(gx, gy).ravel()
        self.phi_unit = g / np.sum(g * self.cell_area)
        for ax in self.axes:   # its difference across each sheet face, as the c~ difference dc
            ax["dPhi"] = (ax["CR"] @ self.phi_unit - ax["CL"] @ self.phi_unit) / ax["d"]
        # the open layer's div(grad .) over its faces away from the sheet (both axes): q = -O (grad P + Ra grad c)
        self.open_lap = (self._open_lap("x") + self._open_lap("y")).tocsr() if self.whole else None
        self.lap_c = (sp.kron(_axis_laplacian(self.wx), sp.identity(self.Ny))
                      + sp.kron(sp.identity(self.Nx), _axis_laplacian(self.wy))).tocsr()
        # every species' D lap, block-diagonal (one product for all)
        self._diffusion = sp.block_diag([D * self.lap_c for D, _ in self.species], format="csr")
        self._build_pattern()

    def _open_lap(self, axis):
        """div(grad .) through the chamber's inner faces of `axis` away from the sheet (neither side under it)."""
        Nx, Ny = self.Nx, self.Ny
        if axis == "x":
            f, j = np.meshgrid(np.arange(1, Nx), np.arange(Ny), indexing="ij")
            cl, cr = (f - 1) * Ny + j, f * Ny + j
            w_cell, dist = np.repeat(self.wx, Ny), np.repeat(0.5 * (self.wx[1:] + self.wx[:-1]), Ny)
        else:
            i, g = np.meshgrid(np.arange(Nx), np.arange(1, Ny), indexing="ij")
            cl, cr = i * Ny + g - 1, i * Ny + g
            w_cell, dist = np.tile(self.wy, Nx), np.tile(0.5 * (self.wy[1:] + self.wy[:-1]), Nx)
        keep = ~(self.on_sheet[cl.ravel()] | self.on_sheet[cr.ravel()])
        cl, cr, dist = cl.ravel()[keep], cr.ravel()[keep], dist[keep]
        nf = cl.size
        CL = sp.csr_matrix((np.ones(nf), (np.arange(nf), cl)), shape=(nf, self.n_chamber))
        CR = sp.csr_matrix((np.ones(nf), (np.arange(nf), cr)), shape=(nf, self.n_chamber))
        return (sp.diags(1.0 / w_cell) @ (CL.T - CR.T) @ sp.diags(1.0 / dist) @ (CR - CL)).tocsr()

    def neumann_modes(self):
        """The chamber's no-flux Laplacian diagonalised axis by axis, computed once per grid: per axis (Q, mu,
        w) with lap_axis = -Q diag(mu) Q^T diag(w) (Q^T diag(w) Q = I, the generalised symmetric eigenproblem
        of the finite-volume operator on cells of sides w), so (cj - D lap) z = r is solved in the modes."""
        if getattr(self, "_modes", None) is None:
            from scipy.linalg import eigh

            modes = []
            for w in (self.wx, self.wy):
                T = -(sp.diags(w) @ _axis_laplacian(w)).toarray()      # symmetric: D^T diag(1/dist) D
                mu, Q = eigh(T, np.diag(w))
                modes.append((Q, np.maximum(mu, 0.0), w))          # mu >= 0; the constant mode's is 0 to round-off
            self._modes = tuple(modes)
        return self._modes

    # ------------------------------------------------------------------ layout
    def initial_state(self) -> np.ndarray:
        """The rest state h~ = 1, c~ = 0, no flow: P = 0 above the sheet, and beside it the floor's pressure
        P = J = 2 Ra e b, the weight of the fluid under the sheet's level (0 with the edge closure)."""
        y = np.zeros(self.size)
        y[self.h_index] = 1.0
        if self.model.sheet_weight > 0:   # the weight squeezes fluid out at the free edges: P from the balance
            return self.consistent(np.ones((self.nx, self.ny)), np.zeros(self.n_c))
        if self.whole:
            y[self.p_index[~self.on_sheet]] = 2 * self.model.Ra * self.e * self.sb
        return y

    def unpack(self, Y):
        """(h, c, P) from one state (size,) or a stack (n_t, size): h (.., nx, ny), c and P (.., Nx, Ny); with
        several species c is (.., species, Nx, Ny)."""
        Y = np.asarray(Y)
        lead = Y.shape[:-1]
        cs = (self.Nx, self.Ny) if not self.model.species else (self.n_species, self.Nx, self.Ny)
        return (Y[..., self.h_index].reshape(lead + (self.nx, self.ny)),
                Y[..., self.c_index].reshape(lead + cs),
                Y[..., self.p_index].reshape(lead + (self.Nx, self.Ny)))

    # ------------------------------------------------------------------ residual
    def _faces(self, ax, h, c, P, partials=False):
        """The fluxes through the sheet's faces of one axis: q^- (qlo) and q^- + q^+ (qsum), and with
        `partials` their derivatives in the face's local unknowns (hL, hR, cL, cR, PL, PR, dW).

        Inner faces: q^- = -m^- (dP + dW), q^+ = -m^+ (dP + G).  A free edge face joins three half cells,
        the two layers on the sheet's side and the open chamber (conductance O = (H/h0)^3) on the other, at
        one pressure p_e (p^+ = p^- there).  The open side's P is the floor's pressure; at the edge it is
        p^+ + J, J = 2 Ra e (b - c) h, the hydrostatic weight of the fluid under the sheet's level.  With
        X = P_R - P_L - sJ J (both sides at the sheet's level), delta = 2/dx, A = m^- + m^+, S = A + O,
        eliminating p_e from q^- + q^+ = q_open gives
            q^- + q^+ = -O (A delta X + A Ra dc + m^- dW + m^+ G) / S,
            q^-       = -m^- ((O delta X + O Ra dc - m^- dW - m^+ G) / S + dW);
        O = 0 (the edge closure) leaves q^- + q^+ = 0 and q^- = -M (dW - G), 1/M = 1/m^- + 1/m^+."""
        m = self.model
        dx, e, Ra, Oo = ax["d"], self.e, m.Ra, self.O
        nf = ax["nf"]
        hv = ax["H3"] @ h                        # hL, hR and B grad lap^2 h on the faces, in one product
        hL, hR, dW = hv[:nf], hv[nf:2 * nf], hv[2 * nf:]
        gL, gR = self.G - hL, self.G - hR
        mlo = 2 * hL**2 * hR**2 / (hL + hR)
        mup = 2 * gL**2 * gR**2 / (gL + gR)
        cp = ax["C2"] @ np.column_stack([c, P])
        cL, cR, PL, PR = cp[:nf, 0], cp[nf:, 0], cp[:nf, 1], cp[nf:, 1]
        cf, dc = 0.5 * (cL + cR), (cR - cL) / dx
        hf, dh = 0.5 * (hL + hR), (hR - hL) / dx
        Gf = Ra * (2 * e * (self.sb - cf) * dh + (1 - e * hf) * dc)
        dphi = self.lift_total * ax["dPhi"] if self.lift_total else 0.0   # the lift: fixed, no partials
        Gf = Gf + dphi
        if m.contact_strength > 0:   # the floor's disjoining pressure in the sheet's pressure: W = B lap^2 h - Pi(h)
            dW = dW - ax["GW0"] @ self.contact_pressure(h)
        if m.sheet_weight > 0:       # W = B lap^2 h + w: uniform, it acts at the free edges (W = 0 on their faces)
            dW = dW + m.sheet_weight * ax["GW0_ones"]
        dP = (PR - PL) / dx
        edge, inner, sJ = ax["edge"], ax["inner"], ax["sJ"]
        J = 2 * Ra * e * (self.sb - cf) * hf
        X = PR - PL - sJ * J
        delta = 2.0 / dx
        A = mlo + mup
        S = A + Oo
        N = A * delta * X + A * (Ra * dc + dphi) + mlo * dW + mup * Gf
        K = Oo * delta * X + Oo * (Ra * dc + dphi) - mlo * dW - mup * Gf
        qlo = inner * (-mlo * (dP + dW)) + edge * (-mlo * (K / S + dW))
        qsum = inner * (-mlo * (dP + dW) - mup * (dP + Gf)) + edge * (-Oo * N / S)
        f = dict(qlo=qlo, qsum=qsum)
        if not partials:
            return f
        # d/d(intermediate) of each flux: mobilities, G, dc, dP, X, dW
        lo = dict(mlo=inner * -(dP + dW) + edge * (-(K / S + dW) - mlo * (-dW / S - K / S**2)),
                  mup=edge * (-mlo * (-Gf / S - K / S**2)),
                  Gf=edge * (mlo * mup / S), dc=edge * (-mlo * Oo * Ra / S), dP=inner * -mlo,
                  X=edge * (-mlo * Oo * delta / S), dW=inner * -mlo + edge * (-mlo * (1 - mlo / S)))
        sm = dict(mlo=inner * -(dP + dW) + edge * (-(Oo / S) * (delta * X + Ra * dc + dphi + dW) + Oo * N / S**2),
                  mup=inner * -(dP + Gf) + edge * (-(Oo / S) * (delta * X + Ra * dc + dphi + Gf) + Oo * N / S**2),
                  Gf=inner * -mup + edge * (-(Oo / S) * mup), dc=edge * (-(Oo / S) * A * Ra),
                  dP=inner * -(mlo + mup), X=edge * (-(Oo / S) * A * delta),
                  dW=inner * -mlo + edge * (-(Oo / S) * mlo))
        a, b = hL, hR
        s2 = (a + b) ** 2
        dmlo = (2 * a * b**2 * (a + 2 * b) / s2, 2 * b * a**2 * (b + 2 * a) / s2)
        t2 = (gL + gR) ** 2
        dmup = (-2 * gL * gR**2 * (gL + 2 * gR) / t2, -2 * gR * gL**2 * (gR + 2 * gL) / t2)
        gam = (-2 * Ra * e * (self.sb - cf) / dx - Ra * e * dc / 2,      # dG/dhL, dG/dhR
               2 * Ra * e * (self.sb - cf) / dx - Ra * e * dc / 2)
        kap = (-Ra * e * dh - Ra * (1 - e * hf) / dx,                   # dG/dcL, dG/dcR
               -Ra * e * dh + Ra * (1 - e * hf) / dx)
        dJ_h, dJ_c = Ra * e * (self.sb - cf), -Ra * e * hf              # dJ/dhL = dJ/dhR, dJ/dcL = dJ/dcR
        for name, q in (("lo", lo), ("sum", sm)):
            dXs = q["X"] * -sJ
            f["d" + name] = dict(
                hL=q["mlo"] * dmlo[0] + q["mup"] * dmup[0] + q["Gf"] * gam[0] + dXs * dJ_h,
                hR=q["mlo"] * dmlo[1] + q["mup"] * dmup[1] + q["Gf"] * gam[1] + dXs * dJ_h,
                cL=q["Gf"] * kap[0] - q["dc"] / dx + dXs * dJ_c,
                cR=q["Gf"] * kap[1] + q["dc"] / dx + dXs * dJ_c,
                PL=-q["dP"] / dx - q["X"], PR=q["dP"] / dx + q["X"], dW=q["dW"])
        return f

    def residual(self, y, yp, out=None):
        """F(y, y') of the DAE: h' + div q^-, div(q^- + q^+) over the chamber (P = 0 in the pinned cells),
        c' - (D lap c + R)."""
        m = self.model
        c, h, P = y[self.c_index], y[self.h_index], y[self.p_index]
        rho = self.W @ c                  # the drive's c (one species: c)
        out = np.empty(self.size) if out is None else out
        rh = np.array(yp[self.h_index], dtype=float)
        rp = np.zeros(self.n_chamber)
        for ax in self.axes:
            f = self._faces(ax, h, rho, P)
            rh += ax["DIV"] @ f["qlo"]
            rp += ax["DIVC"] @ f["qsum"]
        if self.whole:   # the open layer: div q, q = -O (grad P + Ra grad c), P the floor's pressure
            drive = P + m.Ra * rho
            if self.lift_total:
                drive = drive + self.lift_total * self.phi_unit
            rp -= self.O * (self.open_lap @ drive)
        rp[self.pinned] = P[self.pinned]
        out[self.h_index] = rh
        out[self.p_index] = rp
        out[self.c_index] = yp[self.c_index] - self.chamber_rate(c)
        return out

    def chamber_rate(self, c) -> np.ndarray:
        """c_t of every species: D lap c + its reactions (c (n_c,), species in turn)."""
        return self.reaction(c) + self._diffusion @ c

    def chamber_jacobian(self, c) -> sp.csr_matrix:
        """d(chamber_rate)/dc (n_c, n_c): the diffusion and each reaction's own rate derivative in its
        substrate's row (+) and its products' (- moles per mole)."""
        nc = self.n_chamber
        cells = np.arange(nc)
        rows, cols, vals = [], [], []
        for sub, prods, Q, kmci, ci, frac in self.reactions:
            cs = c[sub * nc:(sub + 1) * nc]
            dR = Q * frac * (ci - kmci) / (kmci - cs) ** 2
            for k, nu in ((sub, -1.0), *prods):
                rows.append(k * nc + cells)
                cols.append(sub * nc + cells)
                vals.append(-nu * dR)
        R = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(self.n_c, self.n_c))
        return (self._diffusion + R).tocsr()

    def contact_pressure(self, h, derivative=False):
        """Pi(h) = -dU/dh of the floor's Morse repulsion (lubrication.kernels.contact_pressure, the 1D's), or
        dPi/dh; 0 above contact_range."""
        m = self.model
        eps, r0, om = m.contact_strength, m.contact_range, m.contact_width
        s = np.exp(-om * (np.minimum(h, r0) - r0))
        on = h < r0
        if derivative:
            return np.where(on, -2.0 * eps * om * om * s * (2.0 * s - 1.0), 0.0)
        return np.where(on, 2.0 * eps * om * s * (s - 1.0), 0.0)

    def reaction(self, c):
        """The reactions' sources in every species' c_t (n_c,): the substrate's depletion grows at the rate R =
        Q frac (c_ini - c) / (K_M + c_ini - c) and each product's falls at its moles per mole times R."""
        nc = self.n_chamber
        out = np.zeros(self.n_c)
        for sub, prods, Q, kmci, ci, frac in self.reactions:
            cs = c[sub * nc:(sub + 1) * nc]
            R = Q * frac * (ci - cs) / (kmci - cs)
            out[sub * nc:(sub + 1) * nc] += R
            for p, nu in prods:
                out[p * nc:(p + 1) * nc] -= nu * R
        return out

    def consistent(self, h, c) -> np.ndarray:
        """The state with sheet h (nx, ny) and chamber c (Nx, Ny), and the pressure that balances them:
        the flux balance is linear in P, so one sparse solve of its block of the Jacobian."""
        from scipy.sparse.linalg import spsolve

        y = np.zeros(self.size)
        y[self.h_index], y[self.c_index] = np.ravel(h), np.ravel(c)
        r = self.residual(y, np.zeros(self.size))[self.p_index]
        J = self.jacobian(y, 0.0).tocsr()[self.p_index][:, self.p_index]
        y[self.p_index] = -spsolve(J.tocsc(), r)
        return y

    def rates(self, y):
        """h_t and c_t of a consistent state (P solving its balance): the differential part of y'."""
        r = self.residual(y, np.zeros(self.size))
        return -r[self.h_index], -r[self.c_index]

    # ------------------------------------------------------------------ Jacobian
    def jacobian(self, y, cj) -> sp.csc_matrix:
        """The exact dF/dy + cj dF/dy' (sparse, CSC): the faces' local derivatives (_faces) chained through
        the fixed stencil operators."""
        m = self.model
        c, h, P = y[self.c_index], y[self.h_index], y[self.p_index]
        ns, nc = self.n_sheet, self.n_chamber
        Jhh = sp.identity(ns, format="csr") * cj
        Jhp, Jhc = sp.csr_matrix((ns, nc)), sp.csr_matrix((ns, nc))
        Jph, Jpp, Jpc = sp.csr_matrix((nc, ns)), sp.csr_matrix((nc, nc)), sp.csr_matrix((nc, nc))
        d = sp.diags
        for ax in self.axes:
            f = self._faces(ax, h, self.W @ c, P, partials=True)
            GWL = ax["GWL"]
            if m.contact_strength > 0:   # d(dW)/dh with the contact pressure
                GWL = GWL - ax["GW0"] @ d(self.contact_pressure(h, derivative=True))
            SL, SR, CL, CR = ax["SL"], ax["SR"], ax["CL"], ax["CR"]
            for q, div, rows in (("dlo", ax["DIV"], "h"), ("dsum", ax["DIVC"], "p")):
                g = f[q]
                dq_h = d(g["hL"]) @ SL + d(g["hR"]) @ SR + d(g["dW"]) @ GWL
                dq_c = d(g["cL"]) @ CL + d(g["cR"]) @ CR
                dq_p = d(g["PL"]) @ CL + d(g["PR"]) @ CR
                if rows == "h":
                    Jhh, Jhc, Jhp = Jhh + div @ dq_h, Jhc + div @ dq_c, Jhp + div @ dq_p
                else:
                    Jph, Jpc, Jpp = Jph + div @ dq_h, Jpc + div @ dq_c, Jpp + div @ dq_p
        if self.whole:
            Jpp = Jpp - self.O * self.open_lap
            Jpc = Jpc - self.O * m.Ra * self.open_lap
        keep = (~self.pinned).astype(float)
        pin = self.pinned.astype(float)
        Jph, Jpc = d(keep) @ Jph, d(keep) @ Jpc
        Jpp = d(keep) @ Jpp + d(pin)
        Jhc, Jpc = Jhc @ self.W, Jpc @ self.W           # the drive's c is W c over the species
        Jcc = sp.identity(self.n_c, format="csr") * cj - self.chamber_jacobian(c)
        return sp.bmat([[Jcc, sp.csr_matrix((self.n_c, ns)), sp.csr_matrix((self.n_c, nc))], [Jhc, Jhh, Jhp],
                        [Jpc, Jph, Jpp]], format="csc")

    def _build_pattern(self):
        """The Jacobian's structure, from the operators' structures (no cancellation can drop an entry)."""
        A = lambda M: abs(M).astype(bool).astype(float)   # noqa: E731
        ns, nc = self.n_sheet, self.n_chamber
        hh = sp.identity(ns, format="csr")
        hc = sp.csr_matrix((ns, nc))
        ph, pc = sp.csr_matrix((nc, ns)), sp.csr_matrix((nc, nc))
        for ax in self.axes:
            face_h = A(ax["SL"]) + A(ax["SR"]) + A(ax["GWL"]) + A(ax["GW0"])
            face_c = A(ax["CL"]) + A(ax["CR"])
            hh = hh + A(ax["DIV"]) @ face_h
            hc = hc + A(ax["DIV"]) @ face_c
            ph = ph + A(ax["DIVC"]) @ face_h
            pc = pc + A(ax["DIVC"]) @ face_c
        if self.whole:
            pc = pc + A(self.open_lap)
        pp = pc + sp.identity(nc, format="csr")
        Wp = A(self.W)
        S = self.n_species
        one = sp.identity(nc, format="csr") + A(self.lap_c)
        cc = sp.block_diag([one] * S, format="csr") if S > 1 else one
        couple = np.zeros((S, S))                    # a reaction's product rows depend on its substrate
        for sub, prods, *_ in self.reactions:
            for k, _ in prods:
                couple[k, sub] = 1.0
        if couple.any():
            cc = cc + sp.kron(sp.csr_matrix(couple), sp.identity(nc))
        pat = sp.bmat([[cc, None, None], [hc @ Wp, hh, hc], [pc @ Wp, ph, pp]], format="csc")
        pat.data[:] = 1.0
        pat.sum_duplicates()
        pat.sort_indices()
        self.sparsity = pat
        cols = np.repeat(np.arange(pat.shape[1]), np.diff(pat.indptr))
        self._pattern_keys = cols.astype(np.int64) * self.size + pat.indices
        self._build_fill()

    # ------------------------------------------------------------------ the Jacobian's fill
    def _product_map(self, div, op, col_off, row_off, row_scale):
        """The entries of row_scale * (div @ diag(g) @ op), placed from (row_off, col_off) in the Jacobian, as a
        sparse (pattern nnz, faces) map M: data = M @ g.  Each product is linear in the face values g."""
        D, Op = div.tocsc(), op.tocsr()
        nd, no = np.diff(D.indptr), np.diff(Op.indptr)
        cnt = nd * no
        faces = np.repeat(np.arange(cnt.size), cnt)
        local = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        di = D.indptr[faces] + local // no[faces]
        oi = Op.indptr[faces] + local % no[faces]
        rows, cols = D.indices[di], Op.indices[oi]
        vals = D.data[di] * Op.data[oi] * row_scale[rows]
        pos = self._positions(rows + row_off, cols + col_off)
        return sp.csr_matrix((vals, (pos, faces)), shape=(self.sparsity.nnz, cnt.size))

    def _positions(self, rows, cols):
        keys = cols.astype(np.int64) * self.size + rows
        pos = np.searchsorted(self._pattern_keys, keys)
        if pos.size and (pos.max() >= self._pattern_keys.size or np.any(self._pattern_keys[pos] != keys)):
            raise RuntimeError("the plate Jacobian has an entry outside its sparsity pattern")
        return pos

    def _build_fill(self):
        """The maps that fill the Jacobian's CSC data from the faces' local derivatives in one sparse
        product (jacobian_fill), instead of assembling and adding sparse matrices (jacobian, the reference)."""
        m, nc, ns, n_c = self.model, self.n_chamber, self.n_sheet, self.n_c
        keep = (~self.pinned).astype(float)
        ones_h = np.ones(ns)
        oc, oh, op = 0, n_c, n_c + ns                   # first row/column of the c, h and P blocks
        maps, contact = [], []
        for ax in self.axes:
            local = {"hL": (ax["SL"], oh), "hR": (ax["SR"], oh), "dW": (ax["GWL"], oh), "cL": (ax["CL"] @ self.W, oc),
                     "cR": (ax["CR"] @ self.W, oc), "PL": (ax["CL"], op), "PR": (ax["CR"], op)}
            for div, row_off, scale in ((ax["DIV"], oh, ones_h), (ax["DIVC"], op, keep)):   # the dlo, dsum rows
                for var in FACE_VARS:
                    maps.append(self._product_map(div, *local[var], row_off, scale))
                if m.contact_strength > 0:   # div diag(g_dW) GW0 diag(-Pi'(h)): the column's Pi' applied after
                    contact.append(self._product_map(div, ax["GW0"], oh, row_off, scale))
        self._fill = sp.hstack(maps, format="csr")
        self._fill_contact = sp.hstack(contact, format="csr") if contact else None
        P = self.sparsity
        col = np.repeat(np.arange(P.shape[1]), np.diff(P.indptr))
        self._fill_contact_cell = np.clip(col - oh, 0, ns - 1)   # the sheet cell of each entry's column
        # constant parts: -D lap c of each species, the open layer (its P rows kept), the pinned rows' P = 0
        const = -sp.bmat([[self._diffusion, None], [None, sp.csr_matrix((ns + nc, ns + nc))]])
        if self.whole:
            z = sp.csr_matrix
            open_rows = sp.diags(keep) @ self.open_lap
            const = const + sp.bmat([[z((n_c, n_c)), z((n_c, ns)), z((n_c, nc))],
                                     [z((ns, n_c)), z((ns, ns)), z((ns, nc))],
                                     [-self.O * m.Ra * open_rows @ self.W, z((nc, ns)), -self.O * open_rows]])
        const = const.tocoo()
        pin = np.flatnonzero(self.pinned)
        rows = np.concatenate([const.row, op + pin])
        cols = np.concatenate([const.col, op + pin])
        vals = np.concatenate([const.data, np.ones(pin.size)])
        self._fill_const = np.bincount(self._positions(rows, cols), vals, minlength=P.nnz)
        diag_c, diag_h = np.arange(n_c), oh + np.arange(ns)
        self._pos_cj = self._positions(np.concatenate([diag_c, diag_h]), np.concatenate([diag_c, diag_h]))
        # each reaction's rate derivative dR/dc_substrate enters its substrate's row (-1) and its products' (+nu)
        cells = np.arange(nc)
        self._pos_reaction = [[(self._positions(k * nc + cells, sub * nc + cells), coef)
                               for k, coef in ((sub, -1.0), *prods)] for sub, prods, *_ in self.reactions]
        # the preconditioner's blocks (c | h, P) as index maps into the CSC data
        tagged = sp.csc_matrix((np.arange(1, P.nnz + 1, dtype=float), P.indices, P.indptr), shape=P.shape)
        self._blocks = {}
        for name, (r, c) in {"cc": (slice(0, n_c), slice(0, n_c)), "ss": (slice(n_c, None), slice(n_c, None)),
                             "sc": (slice(n_c, None), slice(0, n_c))}.items():
            B = tagged[r, c].tocsc()
            B.sort_indices()
            self._blocks[name] = (B.data.astype(np.int64) - 1, B.indices, B.indptr, B.shape)

    def jacobian_fill(self, y, cj, out=None) -> np.ndarray:
        """The CSC data of dF/dy + cj dF/dy' on the sparsity pattern: the same entries as jacobian(y, cj)."""
        c, h, P = y[self.c_index], y[self.h_index], y[self.p_index]
        g = []
        gdw = []
        rho = self.W @ c
        for ax in self.axes:
            f = self._faces(ax, h, rho, P, partials=True)
            for q in ("dlo", "dsum"):
                d = f[q]
                g.extend(d[k] for k in FACE_VARS)
                gdw.append(d["dW"])
        out = np.empty(self.sparsity.nnz) if out is None else out
        out[:] = self._fill @ np.concatenate(g)
        out += self._fill_const
        if self._fill_contact is not None:
            out -= (self._fill_contact @ np.concatenate(gdw)) * self.contact_pressure(h, True)[self._fill_contact_cell]
        out[self._pos_cj] += cj
        nc = self.n_chamber
        for (sub, _, Q, kmci, ci, frac), entries in zip(self.reactions, self._pos_reaction):
            cs = c[sub * nc:(sub + 1) * nc]
            dR = Q * frac * (ci - kmci) / (kmci - cs) ** 2
            for pos, coef in entries:
                out[pos] += coef * dR
        return out

    def block(self, data, name) -> sp.csc_matrix:
        """One block of the Jacobian from its CSC data: 'cc' (chamber), 'ss' ((h, P) by (h, P)) or 'sc'
        ((h, P) by c)."""
        idx, indices, indptr, shape = self._blocks[name]
        return sp.csc_matrix((data[idx], indices, indptr), shape=shape)

    def jacobian_data(self, J, out):
        """Write J's entries into `out`, the CSC data of the sparsity pattern (SUNDIALS' sparse template)."""
        J = J.tocsc()
        J.sum_duplicates()
        J.sort_indices()
        cols = np.repeat(np.arange(J.shape[1]), np.diff(J.indptr))
        out[:] = 0.0
        out[self._positions(J.indices, cols)] = J.data

"""Finite-volume discretisation of eqns (23)-(24): grids, stencils and the state-vector layout.

The chamber [0, 1] has ``n_chamber`` equal cells; the sheet's cells are the chamber
cells it covers, so sheet faces lie on chamber faces and the c~ values beside every
sheet face are at hand without interpolation.

Sheet equation (23) in conservative form, h_t = (q_{i+1/2} - q_{i-1/2}) / dx, with the
face flux q = M_face * Phi,  Phi = B h_xxxxx - Ra (2 e (cs - c) h_x + c_x (1 - e h)), cs = c_ini/C0 (the paper's):

* h_xxxxx at a face: the 6-point central difference (second order).
* h_x, h at a face: two-point difference and average; c, c_x likewise from the chamber.
* M_face: the exact average of 1/M = h^-3 + g^-3 over the segment between the two
  neighbouring values (closed form, Zhornitskaya-Bertozzi style), so
  1/M_face = (a + b) / (2 a^2 b^2) + (ga + gb) / (2 ga^2 gb^2). It vanishes as either
  neighbour touches a wall and needs no cancelling differences.
* Free ends (21): three ghost cells per end from the second-order conditions at the end
  face: h_xx = h_xxx = 0 give linear extrapolation h_-1 = 2h_0 - h_1, h_-2 = 3h_0 - 2h_1,
  and h_xxxx = 0 (average of the two neighbouring fourth differences) gives
  h_-3 = 3h_0 - h_1 - h_2.  The ghosts are eliminated at set-up: each face flux becomes a
  stencil over at most six interior cells.

Chamber equation (24): second-order central diffusion with zero-flux walls, the reaction
term weighted by the covered fraction f_j of each chamber cell.

The state vector interleaves the fields cell by cell along the chamber (c_j, then h_i
and, in the DAE form, p_i, for the sheet cell above chamber cell j), so that the
Jacobian is banded with a small bandwidth (6 for the ODE form).  This class owns that
layout: nothing else indexes the state vector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .model import SheetModel

__all__ = ["Discretisation"]

# Face stencils on the ghost-extended sheet vector (extended index = cell index + 3),
# for the face between cells f-1 and f: offsets relative to cell f-3.
_D5 = np.array([-1.0, 5.0, -10.0, 10.0, -5.0, 1.0])  # / dx^5, cells f-3..f+2
_D4 = np.array([1.0, -4.0, 6.0, -4.0, 1.0])          # / dx^4, cells i-2..i+2
N_GHOST = 3
WINDOW = 6           # interior cells a face flux depends on, at most
ROW_SLOTS = 12       # nonzeros per Jacobian row, at most


def _covered_fraction(edges: np.ndarray, patches) -> np.ndarray:
    """Fraction of each cell [edges[j], edges[j+1]] covered by the union of the patches."""
    frac = np.zeros(edges.size - 1)
    for p in patches:
        lo = np.clip(edges[:-1], p.start, p.end)
        hi = np.clip(edges[1:], p.start, p.end)
        frac += (hi - lo) / np.diff(edges)
    return np.minimum(frac, 1.0)


@dataclass(frozen=True)
class _Params:
    Ra: float
    B: float
    D: float
    Q: float
    e: float
    ci: float
    km_ci: float
    ceiling: float
    dx: float
    contact_strength: float
    contact_range: float
    contact_width: float
    cs: float                     # the sheet's buoyancy in the drive (c_ini/C0 for the paper's sheet)

    def as_array(self) -> np.ndarray:
        return np.array([self.Ra, self.B, self.D, self.Q, self.e, self.ci, self.km_ci,
                         self.ceiling, self.dx, self.contact_strength, self.contact_range,
                         self.contact_width, self.cs])


class Discretisation:
    """Grids, stencils and state layout of one model on ``n_chamber`` chamber cells.

    ``form="ode"`` has unknowns (c, h); ``form="dae"`` adds the bending pressure
    p = B h_xxxx on the sheet cells as algebraic unknowns (used with IDA).
    """

    def __init__(self, model: SheetModel, n_chamber: int, form: str = "ode"):
        if not (isinstance(n_chamber, (int, np.integer)) and n_chamber >= 8):
            raise ValueError(f"n_chamber = {n_chamber!r} is not allowed: it must be an integer >= 8")
        if form not in ("ode", "dae"):
            raise ValueError(f"form = {form!r} is not allowed: it must be 'ode' or 'dae'")
        self.model = model
        self.form = form
        self.n_chamber = n_c = int(n_chamber)
        self.dx = dx = 1.0 / n_c
        self.periodic = model.sheet_ends == "periodic"

        # Sheet ends must sit on chamber faces.
        a, b = model.sheet_start * n_c, model.sheet_end * n_c
        if abs(a - round(a)) > 1e-9 * n_c or abs(b - round(b)) > 1e-9 * n_c:
            raise ValueError(
                f"n_chamber = {n_c} does not put the sheet ends x/L = {model.sheet_start}, "
                f"{model.sheet_end} on chamber faces: n_chamber * sheet_start and "
                f"n_chamber * sheet_end must be integers")
        self.j0 = int(round(a))
        self.n_sheet = n_s = int(round(b)) - self.j0
        if n_s < WINDOW:
            raise ValueError(f"n_chamber = {n_c} gives {n_s} sheet cells: at least {WINDOW} needed")

        self.xc = (np.arange(n_c) + 0.5) * dx
        self.x = self.xc[self.j0:self.j0 + n_s]
        self.edges = np.arange(n_c + 1) * dx
        self.patch_fraction = _covered_fraction(self.edges, model.patches)
        for p in model.patches:  # a patch must cover at least two cells
            if (p.end - p.start) < 2 * dx:
                raise ValueError(
                    f"n_chamber = {n_c} is too coarse for the patch [{p.start}, {p.end}]: "
                    f"its width {p.end - p.start:g} is under two cells (dx = {dx:g}); "
                    f"use n_chamber >= {math.ceil(2 / (p.end - p.start))}")

        m = model
        self.params = _Params(m.Ra, m.B, m.D, m.Q, m.h0_over_H, m.cini_over_C0,
                              m.KM_over_C0 + m.cini_over_C0, m.ceiling, dx,
                              m.contact_strength, m.contact_range, m.contact_width, m.buoyancy_over_C0)
        self._build_face_stencils()
        self._build_layout()
        self._build_pattern()

    # ------------------------------------------------------------------ stencils
    def _extension(self) -> sp.csr_matrix:
        """Sparse E (n_s + 6, n_s): ghost-extended sheet vector from the interior one."""
        n = self.n_sheet
        rows = list(range(N_GHOST, N_GHOST + n))
        cols = list(range(n))
        vals = [1.0] * n
        if self.periodic:
            for g in range(N_GHOST):
                rows += [g, N_GHOST + n + g]
                cols += [(g - N_GHOST) % n, g % n]
                vals += [1.0, 1.0]
        else:
            left = {1: [2, -1, 0], 2: [3, -2, 0], 3: [3, -1, -1]}  # ghost -k from h_0, h_1, h_2
            for k, coef in left.items():
                for j, w in enumerate(coef):
                    if w:
                        rows += [N_GHOST - k, N_GHOST + n - 1 + k]
                        cols += [j, n - 1 - j]
                        vals += [float(w), float(w)]
        return sp.csr_matrix((vals, (rows, cols)), shape=(n + 2 * N_GHOST, n))

    def _build_face_stencils(self):
        n, dx = self.n_sheet, self.dx
        E = self._extension()   # sparse: set-up stays O(n)
        nf = n if self.periodic else n + 1
        shape = (nf, n + 2 * N_GHOST)
        rows5 = np.repeat(np.arange(nf), 6)
        cols5 = (np.arange(nf)[:, None] + np.arange(6)).ravel()
        rows2 = np.repeat(np.arange(nf), 2)
        cols2 = (np.arange(nf)[:, None] + np.array([2, 3])).ravel()
        f_ = np.arange(nf)
        stencils = {
            "D5": sp.csr_matrix((np.tile(_D5 / dx**5, nf), (rows5, cols5)), shape=shape),
            "Dx": sp.csr_matrix((np.tile([-1 / dx, 1 / dx], nf), (rows2, cols2)), shape=shape),
            "Av": sp.csr_matrix((np.full(2 * nf, 0.5), (rows2, cols2)), shape=shape),
            "L": sp.csr_matrix((np.ones(nf), (f_, f_ + 2)), shape=shape),
            "R": sp.csr_matrix((np.ones(nf), (f_, f_ + 3)), shape=shape),
        }
        onint = {k: (v @ E).tocsr() for k, v in stencils.items()}
        for v in onint.values():
            v.eliminate_zeros()
        win = np.zeros((nf, WINDOW), dtype=np.int64)
        coef = {k: np.zeros((nf, WINDOW)) for k in onint}
        for f in range(nf):
            cols = sorted(set().union(*(v.indices[v.indptr[f]:v.indptr[f + 1]]
                                        for v in onint.values())))
            assert len(cols) <= WINDOW, (f, cols)
            win[f] = cols + [cols[-1]] * (WINDOW - len(cols))  # pad: repeated index, zero weight
            slot = {c: k for k, c in enumerate(cols)}
            for k, v in onint.items():
                for j in range(v.indptr[f], v.indptr[f + 1]):
                    coef[k][f, slot[v.indices[j]]] = v.data[j]
        self.n_faces = nf
        self.face_window = win
        self.face_coef = np.stack([coef[k] for k in ("D5", "Dx", "Av", "L", "R")])  # (5, nf, 6)
        # chamber cells left/right of each sheet face (clamped at walls: zero c_x there)
        j = self.j0 + np.arange(nf)
        if self.periodic:
            self.face_cl = (j - 1) % self.n_chamber
            self.face_cr = j % self.n_chamber
        else:
            self.face_cl = np.clip(j - 1, 0, self.n_chamber - 1)
            self.face_cr = np.clip(j, 0, self.n_chamber - 1)
        self.cell_left_face = np.arange(n)
        self.cell_right_face = (np.arange(n) + 1) % nf
        # DAE form: p_i = B D4 h over cells i-2..i+2 (ghosts eliminated), and the
        # pressure ghosts at a free end: p_-1 = -p_0 (h_xxxx = 0 on the end face).
        rows = np.repeat(np.arange(n), 5)
        cols = (np.arange(n)[:, None] + np.arange(1, 6)).ravel()
        P4 = (sp.csr_matrix((np.tile(self.model.B * _D4 / dx**4, n), (rows, cols)),
                            shape=(n, n + 2 * N_GHOST)) @ E).tocsr()
        P4.eliminate_zeros()
        self.p_window = np.zeros((n, 5), dtype=np.int64)
        self.p_coef = np.zeros((n, 5))
        for i in range(n):
            idx = P4.indices[P4.indptr[i]:P4.indptr[i + 1]]
            val = P4.data[P4.indptr[i]:P4.indptr[i + 1]]
            order = np.argsort(idx)
            cols_i = list(idx[order]) or [i]
            self.p_window[i] = cols_i + [cols_i[-1]] * (5 - len(cols_i))
            self.p_coef[i, :len(order)] = val[order]
        # p at the two cells beside each face, and their signs (ghost mirror at free ends)
        pl = np.arange(nf) - 1
        pr = np.arange(nf).copy()
        sl = np.ones(nf)
        sr = np.ones(nf)
        if self.periodic:
            pl %= n
        else:
            pl[0], sl[0] = 0, -1.0          # p_-1 = -p_0
            pr[n], sr[n] = n - 1, -1.0      # p_n = -p_{n-1}
        self.face_pl, self.face_pr = pl, pr
        self.face_psign = np.stack([sl, sr])

    # ------------------------------------------------------------------ layout
    def _build_layout(self):
        n_c, n_s, j0 = self.n_chamber, self.n_sheet, self.j0
        per_sheet = 3 if self.form == "dae" else 2
        c_idx = np.empty(n_c, dtype=np.int64)
        h_idx = np.empty(n_s, dtype=np.int64)
        p_idx = np.empty(n_s if self.form == "dae" else 0, dtype=np.int64)
        pos = 0
        for j in range(n_c):
            c_idx[j] = pos
            pos += 1
            i = j - j0
            if 0 <= i < n_s:
                h_idx[i] = pos
                if self.form == "dae":
                    p_idx[i] = pos + 1
                pos += per_sheet - 1
        self.size = pos
        self.c_index, self.h_index, self.p_index = c_idx, h_idx, p_idx

    def _build_pattern(self):
        """Column slots of each Jacobian row (the exact sparsity of the discrete equations)."""
        rows: list[set] = [set() for _ in range(self.size)]
        ci, hi, pi = self.c_index, self.h_index, self.p_index
        n_c = self.n_chamber
        for j in range(n_c):
            r = ci[j]
            rows[r].add(r)
            for jj in (j - 1, j + 1):
                if self.periodic:
                    rows[r].add(ci[jj % n_c])
                elif 0 <= jj < n_c:
                    rows[r].add(ci[jj])
        for i in range(self.n_sheet):
            r = hi[i]
            rows[r].add(r)
            for f in (self.cell_left_face[i], self.cell_right_face[i]):
                rows[r].update(ci[[self.face_cl[f], self.face_cr[f]]])
                if self.form == "ode":
                    rows[r].update(hi[self.face_window[f]])
                else:  # h enters only through mobility and buoyancy; bending through p
                    used = np.any(self.face_coef[1:, f] != 0, axis=0)
                    rows[r].update(hi[self.face_window[f][used]])
                    rows[r].update(pi[[self.face_pl[f], self.face_pr[f]]])
            if self.form == "dae":
                rp = pi[i]
                rows[rp].add(rp)
                rows[rp].update(hi[self.p_window[i]])
        width = max(len(s) for s in rows)
        assert width <= ROW_SLOTS, width
        cols = -np.ones((self.size, ROW_SLOTS), dtype=np.int64)
        for r, s in enumerate(rows):
            cols[r, :len(s)] = sorted(s)
        self.jac_cols = cols
        rr = np.repeat(np.arange(self.size), ROW_SLOTS)
        cc = cols.ravel()
        keep = cc >= 0
        self.sparsity = sp.csc_matrix((np.ones(keep.sum()), (rr[keep], cc[keep])),
                                      shape=(self.size, self.size))
        self.sparsity.sort_indices()
        off = cc[keep] - rr[keep]
        self.uband = int(max(0, off.max()))
        self.lband = int(max(0, -off.min()))
        # position of each (row, slot) in the CSC data array
        csc = self.sparsity
        lookup = {}
        for col in range(self.size):
            for k in range(csc.indptr[col], csc.indptr[col + 1]):
                lookup[(csc.indices[k], col)] = k
        self.jac_csc_pos = -np.ones_like(cols)
        for r in range(self.size):
            for s in range(ROW_SLOTS):
                if cols[r, s] >= 0:
                    self.jac_csc_pos[r, s] = lookup[(r, cols[r, s])]

    # ------------------------------------------------------------------ state
    def initial_state(self) -> np.ndarray:
        """h~ = 1 on the sheet, c~ = 0 everywhere (and p = 0 in the DAE form)."""
        y = np.zeros(self.size)
        y[self.h_index] = 1.0
        return y

    def pack(self, h: np.ndarray, c: np.ndarray) -> np.ndarray:
        y = np.zeros(self.size)
        y[self.h_index] = h
        y[self.c_index] = c
        if self.form == "dae":
            y[self.p_index] = self.pressure(h)
        return y

    def unpack(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(h [.., n_sheet], c [.., n_chamber]) from states y [.., size]."""
        return y[..., self.h_index], y[..., self.c_index]

    def pressure(self, h: np.ndarray) -> np.ndarray:
        """Bending pressure p = B h_xxxx at the sheet cells (ghost cells from the end conditions)."""
        return np.einsum("ik,ik->i", self.p_coef, h[self.p_window])

    def arrays(self) -> tuple:
        """The stencil arrays the kernels take, in their argument order."""
        return (self.params.as_array(), self.c_index, self.h_index, self.face_window,
                self.face_coef, self.face_cl, self.face_cr, self.patch_fraction,
                int(self.periodic))

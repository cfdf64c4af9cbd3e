"""Eqns (23)-(24) written as a py-pde PDE, solved by py-pde's scipy solver.

This is the independent "library path" of the work-precision study: the state is a py-pde
FieldCollection (h~ and c~ on the chamber grid; h~ is only evolved on the sheet's cells),
the rate is the same finite-volume discretisation (numpy reference), and time stepping is
py-pde's :class:`~pde.solvers.ScipySolver`, which forwards ``method``, tolerances and the
Jacobian sparsity to :func:`scipy.integrate.solve_ivp`.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from ..discretisation import Discretisation
from ..model import SheetModel
from ..reference import rhs_reference
from ..solution import Solution

__all__ = ["solve_pypde"]


def _make_pde(disc: Discretisation):
    from pde import PDEBase

    class SheetPDE(PDEBase):
        """h_t = d/dx[M(h)(B h_xxxxx - Ra(...))] on the sheet, c_t = D c_xx + Q R(c) f(x)."""

        def evolution_rate(self, state, t=0):
            h_all, c = state[0].data, state[1].data
            y = disc.pack(h_all[disc.j0:disc.j0 + disc.n_sheet], c)
            dh, dc = disc.unpack(rhs_reference(disc, y))
            rate = state.copy()
            rate[0].data[:] = 0.0
            rate[0].data[disc.j0:disc.j0 + disc.n_sheet] = dh
            rate[1].data[:] = dc
            return rate

    return SheetPDE()


def _sparsity_in_collection_layout(disc: Discretisation) -> sp.csr_matrix:
    """Our Jacobian sparsity permuted to py-pde's flat layout [h on chamber, c on chamber]."""
    n = disc.n_chamber
    flat_h = disc.j0 + np.arange(disc.n_sheet)
    S = disc.sparsity.tocoo()
    ours_to_flat = np.empty(disc.size, dtype=np.int64)
    ours_to_flat[disc.h_index] = flat_h
    ours_to_flat[disc.c_index] = n + np.arange(n)
    rows, cols = ours_to_flat[S.row], ours_to_flat[S.col]
    M = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(2 * n, 2 * n)).tocsr()
    # h outside the sheet never changes: its rows stay empty; keep the diagonal for scipy
    return (M + sp.identity(2 * n, format="csr")).astype(bool).astype(float)


def solve_pypde(model: SheetModel, n_chamber: int, t_out, rtol=1e-6, atol=1e-9,
                method="BDF") -> Solution:
    from pde import CartesianGrid, FieldCollection, ScalarField
    from pde.solvers import Controller, ScipySolver
    from pde.trackers import DataTracker

    t0 = time.perf_counter()
    disc = Discretisation(model, n_chamber)
    grid = CartesianGrid([[0.0, 1.0]], [n_chamber], periodic=disc.periodic)
    state = FieldCollection([ScalarField(grid, 1.0, label="h"), ScalarField(grid, 0.0, label="c")])
    eq = _make_pde(disc)
    times = np.concatenate([[0.0], np.asarray(t_out, float)])
    snaps = []
    tracker = DataTracker(lambda s, t: (t, s[0].data[disc.j0:disc.j0 + disc.n_sheet].copy(),
                                        s[1].data.copy()),
                          interrupts=list(times))
    solver = ScipySolver(eq, backend="numpy", method=method, rtol=rtol, atol=atol,
                         jac_sparsity=_sparsity_in_collection_layout(disc))
    setup = time.perf_counter() - t0
    t1 = time.perf_counter()
    Controller(solver, t_range=float(times[-1]), tracker=[tracker]).run(state)
    solve_seconds = time.perf_counter() - t1
    for t, h, c in tracker.data:
        if not snaps or t > snaps[-1][0] + 1e-15:
            snaps.append((t, h, c))
    t = np.array([s[0] for s in snaps])
    keep = [int(np.argmin(abs(t - tt))) for tt in times]
    return Solution(t=t[keep], x=disc.x.copy(), h=np.array([snaps[k][1] for k in keep]),
                    xc=disc.xc.copy(), c=np.array([snaps[k][2] for k in keep]),
                    status="completed", message="py-pde scipy solver reached the final time",
                    method=f"py-pde-{method.lower()}",
                    stats=dict(solve_seconds=solve_seconds, setup_seconds=setup,
                               compile_seconds=0.0, nfev=solver.info.get("steps"), steps=None))

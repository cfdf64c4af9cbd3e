"""IDA on the plate model: the index-1 DAE (h, c differential; P algebraic) with its exact sparse
Jacobian, and the solution as named (t, x, y) fields.

The stepping loop, the state checks (finite, 0 < h~ < H/h0), the touchdown and ceiling events and
the trackers are the 1D solver's (lubrication.solvers._Run).  Deviations from the SUNDIALS defaults
are lubrication.options' (tolerances, steps per output, and the block-preconditioned GMRES it
describes); ``linsolver = "sparse"`` is the direct alternative: SuperLU_MT on the exact coupled
Jacobian.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from chemomorph.trackers import finish_all, start_all

from .options import SolverOptions
from .plate import PlateModel
from .plate_discretisation import PlateDiscretisation
from .solution import STATUSES, TerminalEvent, run_attributes, with_physical, write_netcdf
from .solvers import StepState, _Run, validate_times

__all__ = ["PlateSolution", "solve_plate"]


@dataclass
class PlateSolution:
    """t [n_t]; x [nx], y [ny] sheet cell centres and h [n_t, nx, ny]; xc [Nx], yc [Ny] chamber cell
    centres, c [n_t, Nx, Ny] and the pressure P [n_t, Nx, Ny] (above the sheet on its cells, the floor's
    beside it; 0 beside it with the edge closure) (x, y in units of L).  With several species c is the
    drive's (the weighted sum) and ``variables`` holds each one's depletion as c_NAME.  ``status`` and
    ``message`` as in lubrication.solution.Solution."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    xc: np.ndarray
    yc: np.ndarray
    c: np.ndarray
    P: np.ndarray
    status: str
    message: str
    stats: dict
    event: TerminalEvent | None = None
    method: str = "ida"
    variables: dict = field(default_factory=dict)

    def __post_init__(self):
        assert self.status in STATUSES, self.status
        assert self.h.shape == (self.t.size, self.x.size, self.y.size)
        assert self.c.shape == (self.t.size, self.xc.size, self.yc.size)

    @property
    def success(self) -> bool:
        return self.status == "completed"

    def arrays(self) -> dict:
        return dict(t=self.t, x=self.x, y=self.y, h=self.h, xc=self.xc, yc=self.yc, c=self.c, P=self.P,
                    **{k: v for k, v in self.variables.items() if k.startswith("c_")})

    def summary(self) -> str:
        s = self.stats
        line = (f"ida (plate {self.x.size} x {self.y.size}): {self.status} at t~ = {self.t[-1]:.6g}; steps "
                f"{s.get('steps')}, nfev {s.get('nfev')}, njev {s.get('njev')}, solve "
                f"{s.get('solve_seconds', 0):.3g} s")
        if self.event is not None:
            line += "; " + self.event.describe()
        elif self.status == "failed":
            line += "; " + self.message
        return line

    def plot(self, title: str = "", max_rows: int = 4):
        """h~ - 1 on the sheet and c~ on the chamber at up to max_rows output times (a matplotlib Figure)."""
        from .plotting import plate_figure
        return plate_figure(self, title, max_rows)

    def to_xarray(self, model=None, physical=None, time_scale: str = "Ra", **attrs):
        """As Solution.to_xarray, on (x, y) and (xc, yc); ``physical`` adds time_s, the lengths in m,
        h_m and c_mol_m3."""
        import xarray as xr

        data = {"h": (("t", "x", "y"), self.h, {"long_name": "sheet height h/h0", "units": "1"}),
                "P": (("t", "xc", "yc"), self.P, {"long_name": "pressure: above the sheet, the floor's beside it "
                                                      "(dimensionless)"}),
                "c": (("t", "xc", "yc"), self.c, {"long_name": "chamber concentration c/C0", "units": "1"})}
        coords = {"t": ("t", self.t, {"long_name": "time t~ (dimensionless)", "units": "1"}),
                  "x": ("x", self.x, {"long_name": "sheet cell centre x/L", "units": "1"}),
                  "y": ("y", self.y, {"long_name": "sheet cell centre y/L", "units": "1"}),
                  "xc": ("xc", self.xc, {"long_name": "chamber cell centre x/L", "units": "1"}),
                  "yc": ("yc", self.yc, {"long_name": "chamber cell centre y/L", "units": "1"})}
        ds = xr.Dataset(data, coords=coords, attrs=run_attributes(self, model, None, attrs))
        return with_physical(ds, physical, time_scale)

    def to_netcdf(self, path, model=None, **attrs):
        return write_netcdf(self.to_xarray(model, **attrs), path)


class _PlateRun(_Run):
    """The 1D stepping loop; positions reported as the sheet cell's (x, y)."""

    def where(self, i) -> str:
        d = self.disc
        return f"(x, y)/L = ({d.x[i // d.ny]:.4f}, {d.y[i % d.ny]:.4f})"

    def position(self, i) -> float:
        return float(self.disc.x[i // self.disc.ny])


# tuned: a factorisation is kept while cj stays within this factor of the one it was made with (GMRES
# absorbs the difference); fig2b's twin to its caption time: 598 -> 248 factorisations, h the same to 1e-11
CJ_LAG = 4.0


def _species_order(disc):
    """The species in an order where each comes after every substrate it is made from, or None when the
    reactions make a cycle; and the couplings (product, substrate)."""
    S = disc.n_species
    after = {k: set() for k in range(S)}
    for sub, prods, *_ in disc.reactions:
        for k, _ in prods:
            if k != sub:
                after[k].add(sub)
    order, done = [], set()
    while len(order) < S:
        ready = [k for k in range(S) if k not in done and after[k] <= done]
        if not ready:
            return None, after
        order += ready
        done |= set(ready)
    return order, after


class _Modes:
    """(cj - D lap) z = r on the chamber, lap the no-flux Laplacian: in its axis modes
    (PlateDiscretisation.neumann_modes), four dense products of the axes' sizes, no factorisation."""

    def __init__(self, disc, D, cj):
        (self.Qx, mux, wx), (self.Qy, muy, wy) = disc.neumann_modes()
        self.QxW, self.QyW = self.Qx.T * wx, self.Qy.T * wy      # Q^T diag(w)
        self.den = cj + D * (mux[:, None] + muy[None, :])
        self.shape = (wx.size, wy.size)

    def solve(self, r):
        g = self.QxW @ r.reshape(self.shape) @ self.QyW.T
        return (self.Qx @ (g / self.den) @ self.Qy.T).ravel()


class _ModesRefined:
    """A substrate's block A = cj - D lap + diag(d), d its rate's derivative on the enzyme's cells: the modes'
    solve of cj - D lap refined against A (z += M^-1 (r - A z)), each refinement cutting the error by
    max|d| / cj.  Used where that is under MODES_RATIO, with the refinements that take it under 1e-9."""

    def __init__(self, modes, A, ratio):
        self.modes, self.A = modes, A
        self.steps = int(np.ceil(np.log(1e-9) / np.log(max(ratio, 1e-300)))) - 1 if ratio > 0 else 0

    def solve(self, r):
        z = self.modes.solve(r)
        for _ in range(self.steps):
            z += self.modes.solve(r - self.A @ z)
        return z


# a substrate's block is solved in the Laplacian's modes (refined) while its rate's derivative is under this
# fraction of cj (then at most three refinements reach 1e-9), else by its LU
MODES_RATIO = 0.005


class _ChamberFactor:
    """The chamber block's inverse.  With several species it is block lower-triangular (a product's rows
    depend on its substrates, never the reverse), so one solve per species and forward substitution over
    the species in order.  A species that no enzyme uses up has the block cj - D lap, solved in the
    Laplacian's modes (_Modes: fig3d's products, 0.066 ms a solve against 0.20 ms for its LU); a substrate's
    block, with its rate's derivative, in the same modes refined against it while that derivative is under
    MODES_RATIO of cj (_ModesRefined), else by its LU; one LU of the whole block where the reactions make a
    cycle."""

    def __init__(self, disc, cc, splu, cj=None):
        self.nc, self.S = disc.n_chamber, disc.n_species
        order, after = _species_order(disc) if self.S > 1 else (None, None)
        if order is None:
            self.whole, self.order = splu(cc, permc_spec="MMD_AT_PLUS_A"), None
            return
        A, nc = cc.tocsr(), self.nc
        blk = lambda i, j: A[i * nc:(i + 1) * nc, j * nc:(j + 1) * nc]   # noqa: E731
        self.order, self.after = order, after
        substrates = {r[0] for r in disc.reactions}
        lap_diag = disc.lap_c.diagonal()
        self.lu = {}
        for k in order:
            D, Akk = disc.species[k][0], blk(k, k)
            if cj is None:
                self.lu[k] = splu(Akk.tocsc(), permc_spec="MMD_AT_PLUS_A")
                continue
            modes = _Modes(disc, D, cj)
            ratio = np.abs(Akk.diagonal() - (cj - D * lap_diag)).max() / cj if k in substrates else 0.0
            self.lu[k] = (modes if ratio == 0.0 else _ModesRefined(modes, Akk, ratio) if ratio < MODES_RATIO
                          else splu(Akk.tocsc(), permc_spec="MMD_AT_PLUS_A"))
        self.off = {(k, j): blk(k, j) for k in order for j in after[k]}

    def solve(self, r):
        if self.order is None:
            return self.whole.solve(r)
        nc, z = self.nc, np.empty_like(r)
        for k in self.order:
            rk = r[k * nc:(k + 1) * nc].copy()
            for j in self.after[k]:
                rk -= self.off[(k, j)] @ z[j * nc:(j + 1) * nc]
            z[k * nc:(k + 1) * nc] = self.lu[k].solve(rk)
        return z


def _block_preconditioner(disc):
    """IDAPrecond's (setup, solve) and their counter: the exact Jacobian, block lower-triangular in
    (c | h, P), inverted by an LU of the chamber block (_ChamberFactor) and one of the sheet's h-P block;
    P z = r by block forward substitution.  A set-up keeps the factors it has while cj is within CJ_LAG
    of theirs and time moves on; a call at the same or an earlier t (IDA retrying a failed step)
    refactors."""
    from scipy.sparse.linalg import splu

    nc = disc.n_c
    factors = {"setups": 0, "kept": 0, "t": -np.inf}

    def setup(t, y, yp, res, cj):
        later, factors["t"] = t > factors["t"], t
        if later and "cj" in factors and 1 / CJ_LAG <= cj / factors["cj"] <= CJ_LAG:
            factors["kept"] += 1
            return
        factors["setups"] += 1
        factors["cj"] = cj
        data = disc.jacobian_fill(y, cj)
        # minimum degree on A^T + A: the blocks are structurally near-symmetric; it cuts the (h, P) block's
        # fill against SuperLU's COLAMD default (fig2b, n = 64: 0.79 M against 1.2 M entries in L + U)
        factors["cc"] = _ChamberFactor(disc, disc.block(data, "cc"), splu, cj)
        factors["ss"] = splu(disc.block(data, "ss"), permc_spec="MMD_AT_PLUS_A")
        factors["sc"] = disc.block(data, "sc").tocsr()

    def solve(t, y, yp, res, r, z, cj, delta):
        zc = factors["cc"].solve(np.asarray(r[:nc]))
        z[:nc] = zc
        z[nc:] = factors["ss"].solve(np.asarray(r[nc:]) - factors["sc"] @ zc)

    return setup, solve, factors


def solve_plate(model: PlateModel, n: int, t_out, options: SolverOptions | None = None,
                trackers=(), initial=None) -> PlateSolution:
    """Integrate the plate model on IDA from h~ = 1, c~ = 0, P = 0 (a consistent start: no flow), or from
    ``initial``, a state of this grid with its pressure balanced (PlateDiscretisation.consistent)."""
    import sksundae as sun

    opts = (options or SolverOptions(method="ida", linsolver="gmres"))
    if opts.method != "ida":
        raise ValueError(f"solver.method = {opts.method!r} is not allowed for a plate scene: it must be 'ida' "
                         f"(h and c differential, the pressure algebraic)")
    if opts.linsolver not in ("gmres", "sparse"):
        raise ValueError(f"solver.linsolver = {opts.linsolver!r} is not allowed for a plate scene: it must be "
                         f"'gmres' (the block-preconditioned default) or 'sparse' (direct, the coupled LU)")
    times = validate_times(t_out)
    t_setup = time.perf_counter()
    disc = PlateDiscretisation(model, n)
    run = _PlateRun(disc, times, opts, trackers)
    jdata_shape = disc.sparsity.nnz

    def resfn(t, y, yp, res):
        disc.residual(y, yp, res)

    def jacfn(t, y, yp, res, cj, JJ):
        disc.jacobian_fill(y, cj, JJ)

    def eventsfn(t, y, yp, events):
        run.events(y, events)

    eventsfn.terminal = [True, True]
    eventsfn.direction = [-1, -1]
    factors = {}
    if opts.linsolver == "gmres":
        setup, psolve, factors = _block_preconditioner(disc)
        kw = dict(linsolver="gmres", precond=sun.ida.IDAPrecond(setup, psolve))
    else:
        kw = dict(linsolver="sparse", sparsity=disc.sparsity, jacfn=jacfn)
    solver = sun.ida.IDA(resfn, eventsfn=eventsfn, num_events=2, algebraic_idx=disc.p_index,
                         **kw, **opts.sundials_kwargs())
    if initial is None:
        y0 = disc.initial_state()
    else:
        y0 = np.array(initial, dtype=float)
        if y0.shape != (disc.size,):
            raise ValueError(f"initial has shape {y0.shape}: this grid's state has {disc.size} entries")
        unbalanced = np.abs(disc.residual(y0, np.zeros(disc.size))[disc.p_index]).max()
        if not unbalanced <= 1e-8 * max(1.0, np.abs(y0[disc.p_index]).max()):
            raise ValueError(f"initial: its pressure does not balance the fluxes (residual {unbalanced:.3g}); "
                             f"build it with PlateDiscretisation.consistent(h, c)")
    yp0 = np.zeros(disc.size)
    yp0[disc.h_index], yp0[disc.c_index] = disc.rates(y0)
    setup_seconds = time.perf_counter() - t_setup
    start_all(run.trackers, StepState(disc, y0), 0.0)
    t0 = time.perf_counter()
    r = run.sundials_loop(solver, y0, yp0)
    solve_seconds = time.perf_counter() - t0
    counters = dict(nfev=int(r.nfev), njev=int(r.njev)) if r is not None else {}
    if "setups" in factors:   # GMRES: the exact Jacobian is built once per preconditioner set-up
        counters["njev"] = factors["setups"]
        counters["preconditioner_kept"] = factors["kept"]
    counters.update(finish_all(run.trackers, StepState(disc, run.out_y[-1] if run.out_y else None),
                               run.out_t[-1] if run.out_t else 0.0))
    stats = dict(steps=run.steps, solve_seconds=solve_seconds, setup_seconds=setup_seconds, n_state=disc.size,
                 n_sheet=disc.n_sheet, n_chamber=disc.n_chamber, jacobian_nnz=jdata_shape, options=asdict(opts),
                 **counters)
    Y = np.array(run.out_y)
    h, c, P = disc.unpack(Y)
    variables = {}
    if model.species:   # c: the drive's, sum of weight x depletion; each species' own depletion beside it
        variables = {f"c_{s.name}": c[:, k] for k, s in enumerate(model.species)}
        c = np.einsum("k,tkij->tij", [s.weight for s in model.species], c)
    return PlateSolution(t=np.array(run.out_t), x=disc.x.copy(), y=disc.y.copy(), h=h, xc=disc.xc.copy(),
                         yc=disc.yc.copy(), c=c, P=P, status=run.status, message=run.message, stats=stats,
                         event=run.event, variables=variables)

"""Time integration of a discretised lubrication model: CVODE, IDA, scipy, and the plain way.

All integrators share one stepping loop (:class:`_Run`): it takes one internal step at a
time up to each output time, checks every accepted state (finite, 0 < h~ < H/h0),
watches the terminal events (touchdown, ceiling contact), and on any failure keeps what
was computed so far.  ``_collect`` is the one place where the integrators' (n_t, n_y)
state arrays become fields of a :class:`~lubrication.solution.Solution`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from chemomorph.trackers import StopRun, finish_all, start_all

from . import kernels
from .discretisation import Discretisation
from .model import SheetModel
from .options import SolverOptions
from .reference import rhs_reference
from .solution import Solution, TerminalEvent

__all__ = ["solve", "compile_kernels", "validate_times", "StepState"]

BAND_MAX_SIZE = 6000  # dense N x N Jacobian template of scikit-sundae's band path: <= 0.27 GiB
_COMPILED: dict = {}  # kernel name -> first-call seconds in this process (compile or cache load)


def compile_kernels() -> float:
    """Compile (or load from cache) every kernel on a tiny problem; returns the seconds taken
    the first time in this process, 0 afterwards."""
    if "all" in _COMPILED:
        return 0.0
    t0 = time.perf_counter()
    for form in ("ode", "dae"):
        d = Discretisation(SheetModel(sheet_start=0.25, sheet_end=0.75,
                                      patches=()), 32, form=form)
        out = np.empty(d.size)
        y_rw = d.initial_state()
        y_ro = y_rw.copy()
        y_ro.setflags(write=False)     # scikit-sundae hands the callbacks a read-only y
        for y in (y_rw, y_ro):
            if form == "ode":
                kernels.rhs_ode(y, out, *d.arrays())
                J = np.zeros(d.jac_cols.shape)
                kernels.jac_ode(y, J, d.jac_cols, *d.arrays())
                kernels.sheet_extremes(y, d.h_index)
            else:
                kernels.residual_dae(y, np.zeros(d.size), out, *_dae_args(d))
                kernels.residual_dae(y, y, out, *_dae_args(d))
        if form == "ode":
            kernels.jac_to_dense(J, d.jac_cols, np.zeros((d.size, d.size)))
            kernels.jac_to_csc(J, d.jac_csc_pos, np.zeros(d.sparsity.nnz))
    _COMPILED["all"] = time.perf_counter() - t0
    return _COMPILED["all"]


def validate_times(t_out) -> np.ndarray:
    t = np.asarray(t_out, dtype=float)
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"output times = {t_out!r} are not allowed: they must be a non-empty "
                         "list of finite numbers")
    if t[0] <= 0 or np.any(np.diff(t) <= 0):
        raise ValueError(f"output times = {list(t)} are not allowed: they must be > 0 (after the "
                         "start t~ = 0) and strictly increasing")
    return np.concatenate([[0.0], t])


def _dae_args(d: Discretisation) -> tuple:
    (par, c_idx, h_idx, win, coef, cl, cr, frac, periodic) = d.arrays()
    return (par, c_idx, h_idx, d.p_index, win, coef, cl, cr, frac, periodic,
            d.p_window, d.p_coef, d.face_pl, d.face_pr, d.face_psign)


@dataclass(frozen=True)
class StepState:
    """What a tracker sees at an accepted step: the discretisation (it owns the layout of y:
    ``disc.unpack(y)`` gives h~, c~) and the state vector."""
    disc: Discretisation
    y: np.ndarray


class _Run:
    """The shared stepping loop and its checks; calls the trackers (chemomorph.trackers) at
    every ``interval``-th accepted step."""

    def __init__(self, disc: Discretisation, times: np.ndarray, opts: SolverOptions, trackers=()):
        self.disc, self.times, self.opts = disc, times, opts
        self.trackers = list(trackers)
        self.G = disc.model.ceiling
        m = disc.model
        # With the contact regularisation on, the sheet may rest inside the repulsive layer;
        # touchdown then means penetrating it (h~ below a tenth of its range).
        self.touchdown = opts.touchdown_height if m.contact_strength == 0 else 0.1 * m.contact_range
        self.out_t: list[float] = []
        self.out_y: list[np.ndarray] = []
        self.status, self.message, self.event = "completed", "reached the final time", None
        self.steps = 0

    def record(self, t, y):
        self.out_t.append(float(t))
        self.out_y.append(np.array(y, dtype=float))

    def check_state(self, t, y) -> bool:
        """False (and status 'failed') if y is non-finite or the sheet left (0, H/h0)."""
        if not np.all(np.isfinite(y)):
            bad = np.flatnonzero(~np.isfinite(y))[0]
            self.fail(t, f"non-finite state at t~ = {t:.6g} (first at state index {bad})")
            return False
        lo, ilo, hi, ihi = kernels.sheet_extremes(y, self.disc.h_index)
        if lo <= 0 or hi >= self.G:
            self.fail(t, f"sheet height {lo if lo <= 0 else hi:.4g} outside (0, H/h0 = {self.G:g}) "
                         f"at t~ = {t:.6g}, {self.where(ilo if lo <= 0 else ihi)}")
            return False
        return True

    def where(self, i) -> str:
        """Where sheet cell i is, for messages."""
        return f"x/L = {self.disc.x[i]:.4f}"

    def position(self, i) -> float:
        return float(self.disc.x[i])

    def fail(self, t, message):
        self.status = "failed"
        self.message = message

    def set_event(self, name, t, y):
        h = y[self.disc.h_index]
        i = int(np.argmin(h) if name == "touchdown" else np.argmax(h))
        self.status = name
        self.event = TerminalEvent(name, float(t), self.position(i), float(h[i]))
        self.message = self.event.describe()

    def track(self, t, y) -> bool:
        """Call the trackers due at this accepted step; False (status 'stopped') if one
        raised StopRun."""
        try:
            for tr in self.trackers:
                if self.steps % tr.interval == 0:
                    tr.handle(StepState(self.disc, y), t)
        except StopRun as stop:
            self.status, self.message = "stopped", f"stopped by a tracker at t~ = {t:.6g}: {stop.reason}"
            return False
        return True

    def events(self, y, out):
        lo, _, hi, _ = kernels.sheet_extremes(y, self.disc.h_index)
        out[0] = lo - self.touchdown
        out[1] = (self.G - hi) - self.opts.ceiling_gap

    def sundials_loop(self, solver, y0, yp0=None):
        """Drive a scikit-sundae CVODE/IDA object one internal step at a time."""
        r = solver.init_step(0.0, y0) if yp0 is None else solver.init_step(0.0, y0, yp0)
        if not r.success:
            self.fail(0.0, f"SUNDIALS initialisation failed: {r.message}")
            self.record(0.0, y0)
            return r
        self.record(0.0, y0)
        t, y_last = 0.0, np.array(y0)
        for t_target in self.times[1:]:
            n_here = 0
            while t < t_target:
                try:
                    r = solver.step(t_target, method="onestep", tstop=t_target)
                except Exception as exc:  # an exception raised in a user callback
                    self.fail(t, f"{type(exc).__name__} in the right-hand side at t~ = {t:.6g}: {exc}")
                    self.record(t, y_last)
                    return r
                self.steps += 1
                n_here += 1
                if not r.success:
                    self.fail(t, f"SUNDIALS failed after t~ = {t:.6g} (status {r.status}): {r.message}")
                    self.record(t, y_last)
                    return r
                y = np.asarray(r.y)
                t_new = float(np.atleast_1d(r.t)[-1])
                if not self.check_state(t_new, y):
                    self.record(t, y_last)
                    return r
                if r.t_events is not None and len(r.t_events):
                    ev = np.atleast_2d(r.i_events)[-1]
                    self.set_event("touchdown" if ev[0] != 0 else "ceiling", t_new, y)
                    self.record(t_new, y)
                    self.track(t_new, y)
                    return r
                if n_here > self.opts.max_num_steps or self.steps > self.opts.max_total_steps:
                    self.fail(t_new, f"more than {self.opts.max_num_steps} steps before the output "
                                     f"t~ = {t_target:.6g} (reached t~ = {t_new:.6g}): the step size "
                                     "collapsed")
                    self.record(t_new, y)
                    return r
                t, y_last = t_new, y
                if not self.track(t, y):
                    self.record(t, y)
                    return r
            self.record(t_target, y_last)
        return r


def _collect(run: _Run, disc: Discretisation, method: str, stats: dict) -> Solution:
    """The one conversion from integrator states (n_t, n_y) to named fields."""
    Y = np.array(run.out_y)
    h, c = disc.unpack(Y)
    variables = {}
    if disc.form == "dae":
        variables["p"] = Y[:, disc.p_index]
    return Solution(t=np.array(run.out_t), x=disc.x.copy(), h=h, xc=disc.xc.copy(), c=c,
                    status=run.status, message=run.message, method=method, stats=stats,
                    event=run.event, variables=variables)


def solve(model: SheetModel, n_chamber: int, t_out, options: SolverOptions | None = None,
          trackers=()) -> Solution:
    """Integrate the model from h~ = 1, c~ = 0 and return the states at the output times.

    ``trackers`` (chemomorph.trackers): start(StepState, 0) before the run, handle(StepState, t)
    at every ``interval``-th accepted step (CVODE and IDA; the scipy methods hand over no
    steps), finish() at the end, its dict merged into ``Solution.stats``.  A StopRun raised in
    handle ends the run with status 'stopped' and the outputs so far.
    """
    opts = options or SolverOptions()
    times = validate_times(t_out)
    compile_seconds = compile_kernels() if opts.method in ("cvode", "ida") else 0.0
    t_setup = time.perf_counter()
    form = "dae" if opts.method == "ida" else "ode"
    disc = Discretisation(model, n_chamber, form=form)
    run = _Run(disc, times, opts, trackers)
    builder = {"cvode": _cvode, "cvode-plain": _cvode_plain, "ida": _ida,
               "scipy-bdf": _scipy, "scipy-radau": _scipy}[opts.method]
    integrate = builder(disc, run, opts)
    setup_seconds = time.perf_counter() - t_setup
    start_all(run.trackers, StepState(disc, disc.initial_state()), 0.0)
    t0 = time.perf_counter()
    counters = integrate()
    solve_seconds = time.perf_counter() - t0
    t_end = run.out_t[-1] if run.out_t else 0.0
    counters.update(finish_all(run.trackers, StepState(disc, run.out_y[-1] if run.out_y else None), t_end))
    stats = dict(steps=run.steps, solve_seconds=solve_seconds, setup_seconds=setup_seconds,
                 compile_seconds=compile_seconds, n_state=disc.size, n_sheet=disc.n_sheet,
                 n_chamber=disc.n_chamber, options=asdict(opts), **counters)
    return _collect(run, disc, opts.method, stats)


# --------------------------------------------------------------------- integrators
def _linsolver_kwargs(disc: Discretisation, opts: SolverOptions) -> dict:
    if opts.linsolver == "gmres":
        raise ValueError("linsolver = 'gmres' is not allowed for a 1D scene: it is the plate scenes' "
                         "preconditioned solver; use 'band', 'sparse' or 'dense'")
    if opts.linsolver == "band":
        if disc.size > BAND_MAX_SIZE:
            raise ValueError(
                f"linsolver = 'band' is not allowed for {disc.size} unknowns (at most "
                f"{BAND_MAX_SIZE}): scikit-sundae 1.2 hands the Jacobian over as a dense N x N "
                f"array ({8 * disc.size**2 / 2**30:.1f} GiB here); use linsolver = 'sparse'")
        if disc.periodic:
            raise ValueError("linsolver = 'band' is not allowed for a periodic sheet (the "
                             "Jacobian wraps around): use 'sparse' or 'dense'")
        return dict(linsolver="band", lband=disc.lband, uband=disc.uband)
    if opts.linsolver == "sparse":
        return dict(linsolver="sparse", sparsity=disc.sparsity)
    return dict(linsolver="dense")


def _cvode_common(disc, run, opts, rhsfn, jacfn):
    import sksundae as sun

    def eventsfn(t, y, events):
        run.events(y, events)

    eventsfn.terminal = [True, True]
    eventsfn.direction = [-1, -1]
    kw = dict(method="BDF", eventsfn=eventsfn, num_events=2, **opts.sundials_kwargs(),
              **_linsolver_kwargs(disc, opts))
    if jacfn is not None:
        kw["jacfn"] = jacfn
    with warnings.catch_warnings():
        # scikit-sundae warns that 'sparsity' does not drive its own FD Jacobian when we
        # pass jacfn: intended, the sparsity is for the sparse linear solver.
        warnings.filterwarnings("ignore", message="Custom sparse Jacobian")
        solver = sun.cvode.CVODE(rhsfn, **kw)
    y0 = disc.initial_state()

    def integrate():
        r = run.sundials_loop(solver, y0)
        return dict(nfev=int(r.nfev), njev=int(r.njev))

    return integrate


def _cvode(disc, run, opts):
    args = disc.arrays()
    cols, pos = disc.jac_cols, disc.jac_csc_pos
    slots = np.zeros(cols.shape)

    def rhsfn(t, y, yp):
        kernels.rhs_ode(y, yp, *args)

    if opts.linsolver == "sparse":
        def jacfn(t, y, yp, JJ):
            kernels.jac_ode(y, slots, cols, *args)
            kernels.jac_to_csc(slots, pos, JJ)
    else:
        def jacfn(t, y, yp, JJ):
            kernels.jac_ode(y, slots, cols, *args)
            kernels.jac_to_dense(slots, cols, JJ)
    return _cvode_common(disc, run, opts, rhsfn, jacfn)


def _cvode_plain(disc, run, opts):
    """CVODE the plain way: numpy right-hand side, scikit-sundae's own sparse FD Jacobian."""

    def rhsfn(t, y, yp):
        yp[:] = rhs_reference(disc, y)

    return _cvode_common(disc, run, opts.replace(linsolver="sparse"), rhsfn, None)


def _ida(disc, run, opts):
    import sksundae as sun

    args = _dae_args(disc)

    def resfn(t, y, yp, res):
        kernels.residual_dae(y, yp, res, *args)

    def eventsfn(t, y, yp, events):
        run.events(y, events)

    eventsfn.terminal = [True, True]
    eventsfn.direction = [-1, -1]
    kw = dict(eventsfn=eventsfn, num_events=2, algebraic_idx=disc.p_index,
              **opts.sundials_kwargs(), **_linsolver_kwargs(disc, opts))
    solver = sun.ida.IDA(resfn, **kw)
    y0 = disc.initial_state()
    y0[disc.p_index] = disc.pressure(y0[disc.h_index])
    res = np.empty(disc.size)
    kernels.residual_dae(y0, np.zeros(disc.size), res, *args)
    yp0 = -res                                   # y' = f(y) on the differential rows
    yp0[disc.p_index] = disc.pressure(yp0[disc.h_index])

    def integrate():
        r = run.sundials_loop(solver, y0, yp0)
        return dict(nfev=int(r.nfev), njev=int(r.njev))

    return integrate


def _scipy(disc, run, opts):
    """scipy solve_ivp (BDF or Radau) on the same discretisation, FD Jacobian with its sparsity."""
    from scipy.integrate import solve_ivp

    args = disc.arrays()
    method = "BDF" if opts.method == "scipy-bdf" else "Radau"

    def fun(t, y):
        out = np.empty_like(y)
        kernels.rhs_ode(y, out, *args)
        return out

    def touchdown(t, y):
        ev = np.empty(2)
        run.events(y, ev)
        return ev[0]

    def ceiling(t, y):
        ev = np.empty(2)
        run.events(y, ev)
        return ev[1]

    for ev in (touchdown, ceiling):
        ev.terminal, ev.direction = True, -1

    def integrate():
        y0 = disc.initial_state()
        sol = solve_ivp(fun, (0.0, run.times[-1]), y0, method=method, t_eval=run.times,
                        jac_sparsity=disc.sparsity, rtol=opts.rtol, atol=opts.atol,
                        events=(touchdown, ceiling),
                        first_step=opts.first_step or None,
                        max_step=opts.max_step or np.inf)
        for k in range(sol.t.size):
            run.record(sol.t[k], sol.y[:, k])
        if sol.status == 1:
            name = "touchdown" if len(sol.t_events[0]) else "ceiling"
            te, ye = (sol.t_events[0], sol.y_events[0]) if name == "touchdown" else \
                (sol.t_events[1], sol.y_events[1])
            run.set_event(name, te[0], ye[0])
            run.record(te[0], ye[0])
        elif sol.status < 0:
            run.fail(sol.t[-1] if sol.t.size else 0.0, f"scipy {method} failed: {sol.message}")
        for k in range(len(run.out_y)):
            if not run.check_state(run.out_t[k], run.out_y[k]):
                del run.out_t[k:], run.out_y[k:]
                break
        run.steps = None
        return dict(nfev=int(sol.nfev), njev=int(sol.njev), nlu=int(sol.nlu))

    return integrate

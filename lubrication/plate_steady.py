"""Steady sheets of the plate model and their branches: the steady problem solved with its exact
Jacobian (pseudo-transient continuation into Newton), and pseudo-arclength continuation in one
parameter, with its folds.

What is held fixed: the chamber's reactant c~.  In the plate model c~ does not depend on the sheet (no
flow carries it: c_t = D lap c + R(c)), so the c~ of a time integration at time T is exactly the run's,
whatever the sheet does; the steady sheet for that c~ is the state the sheet would settle to if the
reactant stood still at its time-T field.  The steady problem is then the sheet's rows of the DAE with
h_t = 0,

    G(h, P; lam) = [div q^-, flux balance] = 0       (PlateDiscretisation.residual, y' = 0),

whose Jacobian in (h, P) is the Jacobian's (h, P) block at cj = 0.  A branch is continued in a parameter
lam that enters G either through the model's numbers that the operators do not hold (the sheet's weight
and buoyancy: PlateDiscretisation.with_model) or through c~ itself (a rate: c~(T) from the reactant's
own integration at each rate of a grid, linear between them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.linalg import splu

__all__ = ["Branch", "SteadyFailed", "chamber_field", "continue_branch", "flat_start", "loaded_sheet",
           "pseudo_arclength", "steady_sheet"]


class SteadyFailed(RuntimeError):
    """The steady solve did not converge: the message says where (iteration, residual, step)."""


def _split(disc, u):
    return u[:disc.n_sheet], u[disc.n_sheet:]


def _state(disc, c, u):
    y = np.empty(disc.size)
    y[disc.c_index] = c
    y[disc.h_index], y[disc.p_index] = _split(disc, u)
    return y


def flat_start(disc, c) -> np.ndarray:
    """u for the flat sheet h~ = 1 over the chamber field c, its pressure balanced: a start for the steady
    solve."""
    y = disc.consistent(np.ones((disc.nx, disc.ny)), c)
    return np.concatenate([y[disc.h_index], y[disc.p_index]])


def sheet_residual(disc, c, u) -> np.ndarray:
    """G(u), u = [h (sheet cells), P (chamber cells)], for the chamber field c (n_c: every species)."""
    r = disc.residual(_state(disc, c, u), np.zeros(disc.size))
    return np.concatenate([r[disc.h_index], r[disc.p_index]])


def sheet_jacobian(disc, c, u):
    """dG/du: the Jacobian's (h, P) block at cj = 0 (CSC)."""
    return disc.block(disc.jacobian_fill(_state(disc, c, u), 0.0), "ss")


def steady_sheet(disc, c, u0, tol: float = 1e-10, max_iter: int = 200, dt0: float = 1e-2):
    """The steady sheet for the chamber field c, from u0: pseudo-transient continuation, (J + M/dt) du = -G
    with M the sheet rows (implicit Euler in h~; the pressure stays balanced), dt grown as the residual falls
    (switched evolution relaxation) until the steps are Newton's.  So it finds the steady state the
    sheet's own dynamics reaches from u0, not any root of G.  Returns (u, iterations); raises SteadyFailed
    with the last residual."""
    import scipy.sparse as sp

    ns = disc.n_sheet
    M = sp.diags(np.r_[np.ones(ns), np.zeros(u0.size - ns)]).tocsc()
    u = np.array(u0, dtype=float)
    g = sheet_residual(disc, c, u)
    dt = dt0
    for it in range(1, max_iter + 1):
        lu = splu((sheet_jacobian(disc, c, u) + M / dt).tocsc(), permc_spec="MMD_AT_PLUS_A")
        du = -lu.solve(g)
        v = u + du
        h = v[:ns]
        if not (np.all(np.isfinite(v)) and np.all(h > 0) and np.all(h < disc.G)):
            dt *= 0.25
            if dt < 1e-12:
                raise SteadyFailed(f"steady_sheet: no step keeps 0 < h~ < {disc.G:g} at iteration {it} "
                                   f"(|G| = {np.linalg.norm(g):.3g})")
            continue
        gv = sheet_residual(disc, c, v)
        # the step grows with the sheet rows' residual, h_t (the pressure rows are met at every step)
        dt = min(dt * np.linalg.norm(g[:ns]) / max(np.linalg.norm(gv[:ns]), 1e-300), 1e14)
        u, g = v, gv
        # steady: h_t = du / dt under tol (a step under tol once dt >= 1), the pressure settled with it
        if (np.abs(du[:ns]).max() < tol * min(1.0, dt)
                and np.abs(du[ns:]).max() < tol * max(1.0, np.abs(u[ns:]).max())):
            return u, it
    raise SteadyFailed(f"steady_sheet: {max_iter} iterations without converging (|G| = {np.linalg.norm(g):.3g}, "
                       f"last step in h~ {np.abs(du[:ns]).max():.3g}, dt {dt:.3g})")


def chamber_field(disc, t: float, rtol: float = 1e-8, atol: float = 1e-11) -> np.ndarray:
    """c~ at time t from c~ = 0 (the plate's start), by the reactant's own equation c_t = D lap c + R(c)
    (every species with several; stiff BDF on its exact sparse Jacobian).  Returns (n_c,), the species in
    turn."""
    from scipy.integrate import solve_ivp

    def rhs(_t, c):
        return disc.chamber_rate(c)

    def jac(_t, c):
        return disc.chamber_jacobian(c)

    r = solve_ivp(rhs, (0.0, float(t)), np.zeros(disc.n_c), method="BDF", jac=jac, rtol=rtol, atol=atol,
                  t_eval=[float(t)])
    if not r.success:
        raise RuntimeError(f"chamber_field: the reactant's integration to t~ = {t:g} failed: {r.message}")
    return r.y[:, -1]


def loaded_sheet(disc, load, h0=None, tol: float = 1e-12, max_iter: int = 400) -> np.ndarray:
    """The sheet alone under a prescribed normal load (p^- - p^+ on the sheet cells, in the model's pressure
    units): B lap^2 h + w - Pi(h) = load, with the free edges' ghosts and the floor's contact, and no fluid.
    This is the plate's steady sheet wherever the load is the fluid's (the lower layer at rest holds p^-
    uniform).  Pseudo-transient Newton from h0 (default: the contact height); returns h (n_sheet,).  Raises
    SteadyFailed where it does not converge."""
    import scipy.sparse as sp

    m = disc.model
    L = (m.B * disc.L4).tocsc()
    load = np.asarray(load, dtype=float).ravel()
    h = np.full(disc.n_sheet, m.contact_range) if h0 is None else np.array(h0, dtype=float).ravel()
    eye = sp.identity(disc.n_sheet, format="csc")
    dt = 1e3
    for _ in range(max_iter):
        r = L @ h + m.sheet_weight - disc.contact_pressure(h) - load
        if np.abs(r).max() < tol * max(1.0, np.abs(load).max()):
            return h
        J = L - sp.diags(disc.contact_pressure(h, derivative=True))
        h = np.maximum(h + splu((eye / dt + J).tocsc()).solve(-r), 1e-3)
        dt *= 1.5
    raise SteadyFailed(f"loaded_sheet: {max_iter} iterations without converging (max residual {np.abs(r).max():.3g})")


@dataclass
class Branch:
    """A continued branch: the parameter and the sheet at each point (h (n_pts, nx, ny)), dlam/ds, the
    folds (the parameter where dlam/ds changes sign, and the point index after it), Newton's iterations,
    and the wall time."""

    param: str
    lam: np.ndarray
    h: np.ndarray
    dlam_ds: np.ndarray
    folds: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    wall_s: float = 0.0
    status: str = "completed"
    message: str = ""


def pseudo_arclength(G, J, u, lam0: float, lam_end: float, weights, valid=lambda u, lam: True,
                     ds: float = 0.05, ds_max: float = 0.5, max_points: int = 200, tol: float = 1e-9,
                     param: str = "lam") -> dict:
    """Pseudo-arclength continuation of G(u, lam) = 0 from a solution (u, lam0) towards lam_end.

    G(u, lam) -> residual; J(u, lam) -> dG/du (sparse); ``weights`` weigh u in the arclength (with lam over
    the range abs(lam_end - lam0)); ``valid(u, lam)`` refuses a corrector iterate (a shorter step follows),
    as does a ValueError from G.  The tangent solves J v = -dG/dlam (central differences in lam), oriented
    along the last one; each corrector is Newton on the bordered system.  A fold is where dlam/ds changes
    sign, placed linearly between the two points.  Stops past lam_end, or when ds falls under 1e-6.
    Returns lam, u, dlam_ds, iterations (per point), folds, status and message."""
    scale = abs(lam_end - lam0) or 1.0
    w = np.asarray(weights, dtype=float)
    direction = np.sign(lam_end - lam0)

    def G_lam(u, lam):
        e = 1e-6 * scale
        return (G(u, lam + e) - G(u, lam - e)) / (2 * e)

    def tangent(u, lam, prev=None):
        v = -splu(J(u, lam).tocsc(), permc_spec="MMD_AT_PLUS_A").solve(G_lam(u, lam)) * scale
        nrm = np.sqrt(np.sum(w * v * v) + 1.0)
        t_u, t_l = v / nrm, 1.0 / nrm
        sign = direction if prev is None else (np.sign(np.sum(w * t_u * prev[0]) + t_l * prev[1]) or 1.0)
        return sign * t_u, sign * t_l

    u = np.array(u, dtype=float)
    lam = float(lam0)
    lams, us, its, folds = [lam], [u.copy()], [0], []
    tan = tangent(u, lam)
    dls = [tan[1]]
    status, message = "completed", ""
    while len(lams) < max_points and (lam - lam_end) * direction < 0:
        ok = False
        while ds >= 1e-6 and not ok:
            up, lp = u + ds * tan[0], lam + ds * tan[1] * scale
            uk, lk = up.copy(), lp
            for it in range(1, 16):
                n_it = it
                try:
                    g = G(uk, lk)
                    lu = splu(J(uk, lk).tocsc(), permc_spec="MMD_AT_PLUS_A")
                    a, b = lu.solve(g), lu.solve(G_lam(uk, lk) * scale)
                except (ValueError, RuntimeError):   # outside the parameter's range, or singular: a shorter step
                    break
                r = np.sum(w * tan[0] * (uk - up)) + tan[1] * (lk - lp) / scale
                dl = (-r + np.sum(w * tan[0] * a)) / (tan[1] - np.sum(w * tan[0] * b))
                du = -a - b * dl
                uk, lk = uk + du, lk + dl * scale
                if not (np.all(np.isfinite(uk)) and valid(uk, lk)):
                    break
                if np.abs(du).max() < tol * max(1.0, np.abs(uk).max()) and abs(dl) < tol:
                    ok = True
                    break
            if not ok:
                ds *= 0.5
        if not ok:
            status, message = "failed", (f"continuation: the corrector did not converge at {param} = {lam:.6g} "
                                         f"with ds down to 1e-6")
            break
        new_tan = tangent(uk, lk, tan)
        if np.sign(new_tan[1]) != np.sign(tan[1]):
            folds.append({"lam": float(lam + (lk - lam) * tan[1] / (tan[1] - new_tan[1])), "after_point": len(lams)})
        u, lam, tan = uk, lk, new_tan
        lams.append(lam)
        us.append(u.copy())
        dls.append(tan[1])
        its.append(n_it)
        ds = min(ds_max, ds * (1.5 if n_it <= 3 else 0.7 if n_it > 6 else 1.0))
    return dict(lam=np.array(lams), u=np.array(us), dlam_ds=np.array(dls), iterations=its, folds=folds,
                status=status, message=message)


def continue_branch(problem, u0, lam0: float, lam_end: float, param: str = "lam", ds: float = 0.05,
                    ds_max: float = 0.5, max_points: int = 200, tol: float = 1e-9) -> Branch:
    """The plate's steady sheets continued in a parameter (pseudo_arclength) from the steady sheet near u0.

    ``problem(lam)`` returns (disc, c): the discretisation and the chamber field at lam.  The arclength is
    measured in h~ (the RMS over the sheet) and in lam; the pressure follows.  A corrector that leaves
    0 < h~ < H/h0 takes a shorter step."""
    t_start = time.perf_counter()
    disc, c = problem(lam0)
    u, _ = steady_sheet(disc, c, u0, tol=tol)
    ns = disc.n_sheet
    w = np.zeros(u.size)
    w[:ns] = 1.0 / ns                         # the arclength's weights: RMS of h~, P not counted

    def G(u, lam):
        d, cc = problem(lam)
        return sheet_residual(d, cc, u)

    def J(u, lam):
        d, cc = problem(lam)
        return sheet_jacobian(d, cc, u)

    def valid(u, lam):
        h = u[:ns]
        return bool(np.all(h > 0) and np.all(h < disc.G))

    r = pseudo_arclength(G, J, u, lam0, lam_end, w, valid, ds=ds, ds_max=ds_max, max_points=max_points, tol=tol,
                         param=param)
    return Branch(param=param, lam=r["lam"], h=r["u"][:, :ns].reshape(-1, disc.nx, disc.ny), dlam_ds=r["dlam_ds"],
                  folds=r["folds"], iterations=r["iterations"], wall_s=time.perf_counter() - t_start,
                  status=r["status"], message=r["message"])

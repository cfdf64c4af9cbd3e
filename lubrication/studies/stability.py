"""Stiff and extreme cases: every run ends in an honest outcome.

``python -m lubrication stability [--out DIR]`` runs the suite and writes ``DIR/table.md``,
``DIR/table.csv`` and, per case, ``DIR/<case>/solution.npz`` (partial results included).

An honest outcome is either

* ``completed``: finite heights with 0 < h~ < H/h0 at every output, and the integral
  balances of eqn (24) (integral of c~ against the time integral of the reaction term) and
  of eqn (23) (integral of h~ against the time integral of the end fluxes) held to
  ``C_BALANCE_TOL`` and ``H_BALANCE_TOL``; or
* a named terminal event (``touchdown`` or ``ceiling``) with its time and position, the
  outputs up to it kept.

Anything else (``failed``, a balance broken, a bad height) is reported as a bug.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import simpson, trapezoid

from chemomorph.trackers import Tracker

from ..discretisation import Discretisation
from ..model import SheetModel
from ..reference import sheet_flux_reference
from ..scene import load_scene
from ..solvers import solve

__all__ = ["CASES", "run_case", "main", "tracked_balance_errors",
           "BalanceTracker", "fastest_mode_growth"]

# Stated tolerances for the suite's solver settings (CVODE, rtol 1e-6, atol 1e-9); the
# right-hand sides are integrated by Simpson's rule over every accepted step.
C_BALANCE_TOL = 1e-4   # relative to the amount of reactant consumed
# relative to the time integral of |end fluxes|.  The end flux is dominated by B h_xxxxx at
# the sheet ends, i.e. the integrator's local error amplified by dx^-5; the balance error
# falls with rtol (B = 1e-3: 1.3e-3, 2.8e-4, 4.2e-7 at rtol 1e-6, 1e-8, 1e-10).
H_BALANCE_TOL = 1e-2
# a run against a second grid (256 or 512 cells), relative to the amplitude of h~ - 1: a few times the
# Richardson estimate of the 256-cell spatial error (1.9e-3 for fig6, lubrication bench)
GRID_CHECK_TOL = 1e-2


@dataclass(frozen=True)
class Case:
    name: str
    changes: dict
    t_end: float
    n_chamber: int = 256
    n_out: int = 100
    options: dict = field(default_factory=dict)
    slow: bool = False


CASES = [
    Case("fig6", {}, 0.012),
    Case("B=1e-9", {"B": 1e-9}, 0.05),
    Case("B=1e-3", {"B": 1e-3}, 0.05),
    Case("B=1", {"B": 1.0}, 0.05),
    Case("Ra=1e3", {"Ra": 1e3}, 0.01, n_chamber=512),
    Case("cini=0.01", {"cini_over_C0": 0.01}, 1.0),
    Case("cini=10", {"cini_over_C0": 10.0}, 1.0),
    Case("cini=100", {"cini_over_C0": 100.0}, 1.0),
    Case("KM=1e-6", {"KM_over_C0": 1e-6}, 10.0, n_out=200),
    Case("h0/H=0.01", {"h0_over_H": 0.01}, 0.012),
    Case("h0/H=0.5", {"h0_over_H": 0.5}, 1.0),
    Case("t=10", {}, 10.0, n_out=200, slow=True),
    Case("4104 sheet cells", {}, 0.012, n_chamber=7296, options={"linsolver": "sparse"},
         slow=True),
    Case("contact, cini=10", {"cini_over_C0": 10.0, "contact_strength": 1e-3}, 1.0),
    Case("contact, cini=100", {"cini_over_C0": 100.0, "contact_strength": 1e-3}, 1.0),
]


class BalanceTracker(Tracker):
    """Integrals over time of the reaction term of eqn (24) and of the end fluxes of
    eqn (23), the right-hand sides of the two balances: the rates are sampled at every
    accepted integrator step and integrated by Simpson's rule on the (uneven) step times."""

    def start(self, state, t):
        self.disc = disc = state.disc
        m = disc.model
        self.w = m.Q * disc.patch_fraction * disc.dx
        self.ci, self.kmci = m.cini_over_C0, m.KM_over_C0 + m.cini_over_C0
        self.t, self.rates = [], []
        self.handle(state, t)

    def handle(self, state, t):
        if self.t and t <= self.t[-1]:
            return
        h, c = self.disc.unpack(state.y)
        r = float(np.sum(self.w * (self.ci - c) / (self.kmci - c)))
        if self.disc.periodic:
            q = (0.0, 0.0)
        else:
            f = sheet_flux_reference(self.disc, h, c)
            q = (f[0], f[-1])
        self.t.append(t)
        self.rates.append((r, q[1] - q[0], abs(q[0]) + abs(q[1])))

    def finish(self, state, t) -> dict:
        t, r = np.array(self.t), np.array(self.rates).reshape(-1, 3)
        if t.size < 3:   # Simpson needs three samples; the trapezoid rule for two
            integ = trapezoid(r, t, axis=0) if t.size == 2 else np.zeros(3)
        else:
            integ = simpson(r, x=t, axis=0)
        return dict(reaction_integral=float(integ[0]), end_flux_integral=float(integ[1]),
                    end_flux_abs_integral=float(integ[2]), tracked_steps=int(t.size))


def tracked_balance_errors(sol, disc: Discretisation) -> tuple[float, float]:
    """Balance errors with the right-hand sides integrated over every accepted step."""
    s, dx = sol.stats, disc.dx
    gained = (sol.c[-1] - sol.c[0]).sum() * dx
    produced = s["reaction_integral"]
    ec = abs(gained - produced) / produced if produced > 0 else abs(gained)
    dv = (sol.h[-1] - sol.h[0]).sum() * dx
    scale = s["end_flux_abs_integral"]
    eh = abs(dv - s["end_flux_integral"]) / scale if scale > 0 else abs(dv)
    return ec, eh


def run_case(case: Case, out: Path | None = None) -> dict:
    base = load_scene("fig6")
    model = base.runs[0][1].replace(**case.changes)
    opts = base.solver.replace(**case.options)
    times = np.linspace(0, case.t_end, case.n_out + 1)[1:]
    t0 = time.perf_counter()
    sol = solve(model, case.n_chamber, times, opts, trackers=[BalanceTracker()])
    wall = time.perf_counter() - t0
    disc = Discretisation(model, case.n_chamber)
    ec, eh = tracked_balance_errors(sol, disc)
    finite = bool(np.all(np.isfinite(sol.h)) and np.all(np.isfinite(sol.c)))
    inside = bool(finite and sol.h.min() > 0 and sol.h.max() < model.ceiling)
    # The end flux holds B h_xxxxx: round-off in h (eps) is amplified by 32 B / dx^5.  When
    # that floor exceeds a hundredth of the mean end flux, the h~ balance cannot be
    # measured from the states; the run is then checked against a second grid instead
    # (256 cells, or 512 for a 256-cell case).
    floor = 32 * np.finfo(float).eps * model.B / disc.dx**5
    mean_flux = sol.stats["end_flux_abs_integral"] / max(sol.t[-1], 1e-300)
    measurable = floor < 0.01 * mean_flux
    grid_check = math.nan
    if not measurable and sol.status == "completed":
        coarse = solve(model, 256 if case.n_chamber != 256 else 512, times, opts)
        amp = np.abs(coarse.h[-1] - 1).max()
        grid_check = float(np.abs(np.interp(coarse.x, sol.x, sol.h[-1]) - coarse.h[-1]).max() / amp)
    if sol.status == "completed":
        balance_ok = eh < H_BALANCE_TOL if measurable else grid_check < GRID_CHECK_TOL
        honest = inside and ec < C_BALANCE_TOL and balance_ok
    else:
        honest = sol.status in ("touchdown", "ceiling") and inside and sol.event is not None
    if out is not None:
        d = out / case.name.replace(" ", "_").replace("/", "_").replace(",", "")
        d.mkdir(parents=True, exist_ok=True)
        np.savez(d / "solution.npz", **sol.arrays())
    return dict(case=case.name, outcome=sol.status, honest=honest, t_reached=float(sol.t[-1]),
                t_end=case.t_end, event=sol.event.describe() if sol.event else "",
                wall_seconds=wall, solve_seconds=sol.stats["solve_seconds"],
                steps=sol.stats["steps"], n_sheet=disc.n_sheet,
                h_min=float(sol.h.min()), h_max=float(sol.h.max()),
                c_balance_error=ec, h_balance_error=eh if measurable else math.nan,
                h_balance_floor=floor / mean_flux if mean_flux > 0 else math.nan,
                grid_check_error=grid_check,
                message=sol.message if sol.status == "failed" else "")


def fastest_mode_growth(cini: float = 10.0, n: int = 256, eps: float = 1e-6) -> dict:
    """Growth of the fastest linear mode on a periodic sheet against the dispersion relation.

    The mode with the integer wavenumber nearest k_max = (2 Ra e c_ini / (3B))^(1/4) starts
    at amplitude ``eps``; its amplitude is fitted over the time its linear growth takes to
    reach 1e3 eps (nonlinearity is then still ~1e-3 relative)."""
    model = SheetModel(sheet_start=0.0, sheet_end=1.0, sheet_ends="periodic", patches=(),
                       cini_over_C0=cini)
    mode = max(1, round(model.fastest_wavenumber() / (2 * np.pi)))
    k = 2 * np.pi * mode
    s_pred = model.growth_rate(k)
    t_end = math.log(1e3) / s_pred
    disc = Discretisation(model, n)
    import sksundae as sun

    from .. import kernels
    args = disc.arrays()
    y0 = disc.pack(1 + eps * np.cos(k * disc.x), np.zeros(n))
    ts = np.linspace(0, t_end, 21)
    r = sun.cvode.CVODE(lambda t, y, yp: kernels.rhs_ode(y, yp, *args), rtol=1e-12,
                        atol=1e-18, linsolver="dense", max_num_steps=100000).solve(ts, y0)
    amp = [2 * np.mean((yy[disc.h_index] - 1) * np.cos(k * disc.x)) for yy in r.y]
    s_fit = np.polyfit(ts, np.log(amp), 1)[0]
    dx = 1.0 / n
    k2 = (2 * np.sin(k * dx / 2) / dx) ** 2          # the grid's own wavenumber
    s_grid = model.growth_rate(np.sqrt(k2))
    return dict(cini=cini, mode=mode, k=k, k_max=model.fastest_wavenumber(), s_predicted=s_pred,
                s_grid=s_grid, s_measured=float(s_fit),
                relative_error=abs(s_fit - s_pred) / s_pred)


def main(out: Path, quick: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for case in CASES:
        if quick and case.slow:
            continue
        row = run_case(case, out)
        rows.append(row)
        print(f"{row['case']:>20}: {row['outcome']:9s} t~ {row['t_reached']:.4g}/{row['t_end']:g} "
              f"{row['wall_seconds']:7.2f} s steps {row['steps']} c-bal {row['c_balance_error']:.1e} "
              f"h-bal {row['h_balance_error']:.1e} {'ok' if row['honest'] else 'BUG'} {row['event']}"
              f"{row['message']}")
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    growth = [fastest_mode_growth(c) for c in (10.0, 100.0)]
    lines = ["# Stability suite", "",
             f"Balances: c~ within {C_BALANCE_TOL:g}, h~ within {H_BALANCE_TOL:g} (relative). "
             "CVODE, banded (sparse for the finest grid), rtol 1e-6, atol 1e-9.", "",
             "Where round-off in B h_xxxxx (32 eps B / dx^5) exceeds 1% of the mean end flux the h~ "
             f"balance is not measurable (n/m); such a run is compared with the 256-cell grid "
             "instead (grid check against 256 cells, or 512 for the 256-cell cases, "
             f"within {GRID_CHECK_TOL:g} of the amplitude of h~ - 1).", "",
             "| case | outcome | t~ reached / end | wall s | steps | sheet cells | h~ min | h~ max | "
             "c~ balance | h~ balance | grid check | honest | event |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['outcome']} | {r['t_reached']:.4g} / {r['t_end']:g} | "
                     f"{r['wall_seconds']:.2f} | {r['steps']} | {r['n_sheet']} | {r['h_min']:.3g} | "
                     f"{r['h_max']:.3g} | {r['c_balance_error']:.1e} | "
                     f"{'n/m' if math.isnan(r['h_balance_error']) else format(r['h_balance_error'], '.1e')} | "
                     f"{'' if math.isnan(r['grid_check_error']) else format(r['grid_check_error'], '.1e')} | "
                     f"{'yes' if r['honest'] else 'NO'} | {r['event'] or r['message']} |")
    lines += ["", "## Fastest linear mode against the dispersion relation (periodic sheet)", "",
              "| c_ini/C0 | mode | k | k_max | s predicted | s on the grid | s measured | rel. error |",
              "|---|---|---|---|---|---|---|---|"]
    for g in growth:
        lines.append(f"| {g['cini']:g} | {g['mode']} | {g['k']:.1f} | {g['k_max']:.1f} | "
                     f"{g['s_predicted']:.4g} | {g['s_grid']:.4g} | {g['s_measured']:.4g} | "
                     f"{g['relative_error']:.1e} |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0 if all(r["honest"] for r in rows) else 4

"""Typed, validated solver options; the one place that maps them onto scikit-sundae and scipy.

Deviations from the SUNDIALS defaults, and why:

* ``rtol`` 1e-6 (SUNDIALS 1e-5) and ``atol`` 1e-9 (SUNDIALS 1e-6): the signal in the
  paper's scenes is h~ - 1 ~ 1e-3, so an absolute tolerance of 1e-6 would leave it
  barely resolved.
* ``max_num_steps`` 100000 per output interval (SUNDIALS 500): the sixth-order term is
  stiff and long runs to t~ = 1 take thousands of steps between outputs.
* ``linsolver`` 'band' with the bandwidth of the interleaved layout (SUNDIALS 'dense'):
  the Jacobian has half-bandwidth 6, so a dense solve wastes O(N^3) work.
* no SUNDIALS inequality constraints (the default too, but on purpose): scikit-sundae 1.2
  allocates the constraints vector without zeroing it, so constraining only the h~ entries
  leaves garbage in the others ("Illegal values in constraints vector"), and type 0 cannot
  be passed.  Instead the touchdown event (h~ < touchdown_height) ends the run before the
  sheet reaches the wall, and every accepted step is checked for 0 < h~ < H/h0.
* plate scenes (2D, lubrication.plate_solver): ``linsolver`` 'gmres' with an exact block-triangular
  preconditioner (SUNDIALS: no preconditioner).  The chamber's reaction-diffusion does not depend on
  h or P, so the Jacobian is block lower-triangular and two sparse LU factors (the chamber block, the
  sheet's h-P block) invert it; GMRES then converges in about one iteration.  The two factors fill
  in less than the coupled matrix's (2.6-2.8 x faster than 'sparse' at n = 128, about even below
  n = 64: docs/results/2026-12-19-plate-model.md).
* the analytic Jacobian (SUNDIALS: internal difference quotients) for CVODE; IDA keeps the
  SUNDIALS banded difference-quotient Jacobian, which costs 2*bandwidth+1 residuals.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

__all__ = ["SolverOptions", "METHODS"]

METHODS = ("cvode", "ida", "cvode-plain", "scipy-bdf", "scipy-radau")
LINSOLVERS = ("band", "sparse", "dense", "gmres")   # gmres: plate scenes only (lubrication.plate_solver)


@dataclass(frozen=True)
class SolverOptions:
    method: str = "cvode"
    linsolver: str = "band"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_num_steps: int = 100_000
    max_step: float = 0.0          # 0: unbounded
    first_step: float = 0.0        # 0: SUNDIALS' own estimate
    max_order: int = 5
    touchdown_height: float = 0.05  # h~ below this ends the run with a 'touchdown' event
    ceiling_gap: float = 0.05       # H/h0 - h~ below this ends it with 'ceiling' contact
    max_total_steps: int = 2_000_000

    def __post_init__(self):
        def bad(name, allowed):
            raise ValueError(f"solver option {name} = {getattr(self, name)!r} is not allowed: "
                             f"{name} must be {allowed}")

        if self.method not in METHODS:
            bad("method", f"one of {METHODS}")
        if self.linsolver not in LINSOLVERS:
            bad("linsolver", f"one of {LINSOLVERS}")
        for n, lo, hi in (("rtol", 1e-15, 1e-1), ("atol", 1e-300, 1.0)):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                bad(n, f"a number in [{lo:g}, {hi:g}]")
        for n in ("max_num_steps", "max_total_steps"):
            v = getattr(self, n)
            if not (isinstance(v, int) and v >= 1):
                bad(n, "an integer >= 1")
        if not (isinstance(self.max_order, int) and 1 <= self.max_order <= 5):
            bad("max_order", "an integer in [1, 5] (BDF)")
        for n in ("max_step", "first_step"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                bad(n, "a finite number >= 0")
        if not (0 < self.touchdown_height < 1):
            bad("touchdown_height", "in (0, 1)")
        if not (self.ceiling_gap > 0):
            bad("ceiling_gap", "> 0")

    @classmethod
    def from_dict(cls, d: dict) -> SolverOptions:
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown solver option(s) {sorted(unknown)}; allowed: {sorted(names)}")
        return cls(**d)

    def replace(self, **changes) -> SolverOptions:
        d = asdict(self)
        d.update(changes)
        return self.from_dict(d)

    def sundials_kwargs(self) -> dict:
        """Options common to CVODE and IDA, as scikit-sundae keywords."""
        return dict(rtol=self.rtol, atol=self.atol, max_num_steps=self.max_num_steps,
                    max_step=self.max_step, first_step=self.first_step,
                    max_order=self.max_order)

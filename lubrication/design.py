"""Inverse design in the 1D lubrication model: the patch layout (and any free keys) whose sheet matches a
target h~(x) at the scene's t_end.

    python -m lubrication design SCENE --target FILE.npz --out DIR [--patches N] [--free KEY=LO:HI ...]

The unknowns: N patches, each a centre and a width on the sheet (overlaps are allowed: the enzyme covers
their union), and each free key within its bounds.  The objective is the RMS of h~ - h~_target over the
sheet's cells relative to the RMS of h~_target - 1: 0 is a perfect match, 1 is as far as a flat sheet.
A solve that fails (touchdown, the ceiling) scores FAILED.

The search: scipy's differential evolution over the bounded unknowns (a global method, seeded, with its
convergence history kept), then a bounded L-BFGS-B polish on finite-difference gradients.

The target: FILE.npz with ``h`` (the sheet's cells, or a stack (n_t, n_sheet) of which the last row is
taken) and ``x``, the sheet's cell centres, in the units that ``lubrication run`` writes to solution.npz.
Its grid must be the scene's; it must be finite and inside the chamber (0 < h~ < H/h0), and not flat.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["FAILED", "Design1D", "DesignResult", "load_target", "parse_free"]

FAILED = 10.0   # the objective of a layout whose solve fails: above any real mismatch of a sheet in the chamber
MIN_CELLS = 2   # a patch covers at least this many chamber cells (the discretisation's floor)


def load_target(path, x_sheet: np.ndarray, ceiling: float) -> np.ndarray:
    """The target's h~ on the scene's sheet cells x_sheet, checked by name before any solve."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--target {p}: no such file")
    with np.load(p) as z:
        missing = [k for k in ("h", "x") if k not in z.files]
        if missing:
            raise ValueError(f"--target {p}: it has no {missing} (it needs h and x, as solution.npz has)")
        h, x = np.asarray(z["h"], float), np.asarray(z["x"], float)
    if h.ndim == 2:
        h = h[-1]
    if h.ndim != 1 or h.shape != x.shape:
        raise ValueError(f"--target {p}: h has shape {h.shape} and x {x.shape}; they must be one row of the sheet's "
                         f"cells each")
    if x.shape != x_sheet.shape or not np.allclose(x, x_sheet, rtol=0, atol=1e-9):
        raise ValueError(f"--target {p}: its grid ({x.size} cells from x/L = {x[0]:.6g}) is not the scene's sheet "
                         f"grid ({x_sheet.size} cells from {x_sheet[0]:.6g}); write it on the scene's n")
    return check_target_h(p, h, ceiling)


def check_target_h(p, h: np.ndarray, ceiling: float) -> np.ndarray:
    """A target's h~ (1D or plate) refused by name where it is not finite, leaves the chamber or is flat."""
    if not np.all(np.isfinite(h)):
        raise ValueError(f"--target {p}: h has {int(np.sum(~np.isfinite(h)))} non-finite values")
    if not (h.min() > 0 and h.max() < ceiling):
        raise ValueError(f"--target {p}: h~ spans {h.min():.4g} .. {h.max():.4g}, outside the chamber: it must be "
                         f"in (0, {ceiling:.4g}) (floor to ceiling, in units of h0)")
    if not np.sqrt(np.mean((h - 1.0) ** 2)) > 1e-12:
        raise ValueError(f"--target {p}: h~ is flat (h~ = 1): there is no shape to design for")
    return h


def parse_free(items, model) -> dict:
    """--free KEY=LO:HI -> {KEY: (lo, hi)}, each a number of the model, lo < hi, both allowed by its checks."""
    out = {}
    for it in items or ():
        if "=" not in it or ":" not in it.split("=", 1)[1]:
            raise ValueError(f"--free {it!r}: write KEY=LO:HI (e.g. Ra=0.5:2)")
        key, rng = it.split("=", 1)
        lo, hi = (float(v) for v in rng.split(":", 1))
        if not hasattr(model, key) or key in ("patches", "sheet_start", "sheet_end", "sheet_ends"):
            raise ValueError(f"--free {key}: not a free number of the model (the patches are always free)")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"--free {key}={rng}: the bounds must be finite with LO < HI")
        for v in (lo, hi):
            model.replace(**{key: v})   # the model's own check names the allowed range
        out[key] = (lo, hi)
    return out


@dataclass
class DesignResult:
    patches: list
    free: dict
    rms: float
    wall_s: float
    evaluations: int
    history: list = field(default_factory=list)
    message: str = ""

    def as_json(self) -> dict:
        return dict(patches=self.patches, free=self.free, rms=self.rms, wall_s=self.wall_s,
                    evaluations=self.evaluations, history=self.history, message=self.message)


class Design1D:
    """The search for one scene's model, grid, time and target (see the module docstring)."""

    def __init__(self, model, n: int, t_end: float, target: np.ndarray, n_patches: int = 1, free=None,
                 options=None):
        if not (isinstance(n_patches, int) and 1 <= n_patches <= 8):
            raise ValueError(f"--patches = {n_patches!r}: allowed 1 .. 8")
        self.model, self.n, self.t_end, self.options = model, n, float(t_end), options
        self.target = np.asarray(target, float)
        self.free = dict(free or {})
        self.n_patches = n_patches
        self.s0, self.s1 = model.sheet_start, model.sheet_end
        self.w_min = MIN_CELLS / n + 1e-9
        self.signal = float(np.sqrt(np.mean((self.target - 1.0) ** 2)))
        self.evaluations = 0

    # unknowns z: per patch (u, w) in [0, 1]^2 -> width w_min + w (L_sheet - w_min), centre in the room it leaves;
    # then the free keys, each in [0, 1] of its bounds
    @property
    def size(self) -> int:
        return 2 * self.n_patches + len(self.free)

    def decode(self, z):
        z = np.clip(np.asarray(z, float), 0.0, 1.0)
        span = self.s1 - self.s0
        patches = []
        for k in range(self.n_patches):
            u, w = z[2 * k], z[2 * k + 1]
            width = self.w_min + w * (span - self.w_min)
            start = self.s0 + u * (span - width)
            patches.append((start, start + width))
        free = {key: lo + z[2 * self.n_patches + i] * (hi - lo) for i, (key, (lo, hi)) in enumerate(self.free.items())}
        return sorted(patches), free

    def _model_with(self, patches, free):
        from .model import Patch
        return self.model.replace(patches=tuple(Patch(a, b) for a, b in patches), **free)

    def model_for(self, z):
        return self._model_with(*self.decode(z))

    def model_for_result(self, result: DesignResult):
        """The scene's model with a result's patches and free values."""
        return self._model_with(result.patches, result.free)

    def sheet(self, z):
        """h~ at t_end of the layout z, or None if its solve fails."""
        from .api import solve
        self.evaluations += 1
        try:
            sol = solve(self.model_for(z), self.n, [self.t_end], self.options)
        except ValueError:
            return None
        return sol.h[-1] if sol.success else None

    def objective(self, z) -> float:
        """RMS of h~ - h~_target over the RMS of h~_target - 1 for the unknowns z (FAILED if the solve fails)."""
        h = self.sheet(z)
        if h is None:
            return FAILED
        return float(np.sqrt(np.mean((h - self.target) ** 2)) / self.signal)

    def run(self, seed: int = 0, maxiter: int = 60, popsize: int = 12, tol: float = 1e-3, polish: bool = True,
            goal: float = 1e-3, progress=None) -> DesignResult:
        """The search; it stops early once the best layout is within `goal` (relative rms) of the target."""
        from scipy.optimize import differential_evolution, minimize
        t0 = time.perf_counter()
        history = []

        def cb(intermediate_result):   # scipy passes the generation's best x and fun under this name
            f = float(intermediate_result.fun)
            history.append(f)
            if progress is not None:
                progress(len(history), f)
            return f < goal

        res = differential_evolution(self.objective, [(0.0, 1.0)] * self.size, seed=seed, maxiter=maxiter,
                                     popsize=popsize, tol=tol, polish=False, callback=cb, init="sobol")
        z, f = res.x, float(res.fun)
        message = f"differential evolution: {res.message}"
        if polish and f < FAILED:
            pol = minimize(self.objective, z, method="L-BFGS-B", bounds=[(0.0, 1.0)] * self.size,
                           options=dict(maxiter=60, eps=1e-6))
            if pol.fun < f:
                z, f = pol.x, float(pol.fun)
            message += f"; L-BFGS-B polish: {pol.message}"
            history.append(f)
        patches, free = self.decode(z)
        return DesignResult(patches=[[float(a), float(b)] for a, b in patches],
                            free={k: float(v) for k, v in free.items()}, rms=f, wall_s=time.perf_counter() - t0,
                            evaluations=self.evaluations, history=history, message=message)


def scene_toml(config: dict, result: DesignResult, name: str) -> str:
    """The scene `config` with the design's patches and free values: a scene `lubrication run` runs as it is."""
    from chemomorph.config import toml_value
    cfg = json.loads(json.dumps(config))
    cfg["name"] = name
    cfg["description"] = f"design: {len(result.patches)} patches, rms {result.rms:.3g} of the target's signal"
    model = cfg.setdefault("model", {})
    model["patches"] = result.patches
    model.update(result.free)
    lines = []
    for k, v in cfg.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {toml_value(v)}")
    for k, v in cfg.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {toml_value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"


def figure(x, target, design_h, result: DesignResult, path):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(x, target - 1.0, "k-", lw=2, label="target")
    if design_h is not None:
        ax.plot(x, design_h - 1.0, "C1--", lw=1.5, label=f"design (rms {result.rms:.2%})")
    for a, b in result.patches:
        ax.axvspan(a, b, color="C0", alpha=0.15)
    ax.set_xlabel("x / L")
    ax.set_ylabel("h~ - 1")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)

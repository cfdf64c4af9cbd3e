"""Inverse design in the plate model: which blocks of the sheet carry the enzyme (and which values of the
free keys) so that the sheet at the scene's t_end matches a target h~(x, y).

    python -m lubrication design PLATE_SCENE --target FILE.npz|NAME:... --out DIR [--blocks NB|NBXxNBY]
        [--free KEY=LO:HI ...] [--workers W] [--to-3d SCENE3D]

The unknowns: the sheet cut into NBX x NBY equal blocks, each with the enzyme or without, and the free keys
within their bounds.  Where the scene has a 3D layout each count divides the 3D sheet's nodes along its axis,
so a block is whole nodes and a design paints onto the 3D sheet node for node (--to-3d).  The objective is
the RMS of h~ - h~_target over the sheet's cells relative to the RMS of h~_target - 1, as in 1D
(lubrication.design).

The search, in three stages:

1. The relaxation: each block's enzyme a fraction f in [0, 1] of the scene's rate (one reaction per block,
   lubrication.plate.PlateReaction), fitted with the free keys by bounded Gauss-Newton: the sheet's Jacobian by
   forward differences (one solve an unknown, in parallel on Dask with --workers > 1), each step the bounded
   linear least-squares (scipy's lsq_linear) within the box, halved until the objective falls.
2. The layout: the blocks whose f passes a threshold painted (the best of 0.3-0.7), then single-block flips
   while one lowers the objective.  With --halftone a block may carry any whole number m of its ki x kj nodes
   (the relaxation's f rounded to m / (ki kj) is one more start, the moves then one node more or fewer in one
   block, HALFTONE_SWEEPS sweeps); on the 3D sheet the m nodes are painted in dither_order, in the plate the
   block carries m / (ki kj) of the rate (its cells do not resolve a node at the design's n).
3. The free keys refitted alone on the painted layout (the same Gauss-Newton).  For a dome (dome:A) the first
   free key is then set, alone, where the centre reaches A (Brent's method, where its bounds bracket A).

The target: FILE.npz with ``h`` (nx, ny) on the sheet's cells (or a stack of which the last is taken), with
``x`` and ``y`` the sheet's cell centres, in the units ``lubrication run`` writes to solution.npz; its grid
must be the scene's; it must be finite, inside the chamber (0 < h~ < H/h0) and not flat.  Or a named target
(named_target: dome:A, saddle:A, wave:N:A), each a field on the sheet's cells and its own measure of success.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .design import FAILED, check_target_h
from .plate import PlateModel, PlateReaction, PlateSpecies, Rect

__all__ = ["DesignPlate", "PlateDesignResult", "block_rects", "dither_order", "halftone_nodes", "load_plate_target",
           "centre_h", "named_target", "node_rects", "paint_3d", "parse_blocks", "target_success"]



def parse_blocks(text) -> tuple[int, int]:
    """--blocks NB (NB x NB) or NBXxNBY -> (nbx, nby)."""
    t = str(text).lower().split("x")
    try:
        nbx, nby = (int(t[0]), int(t[0])) if len(t) == 1 else (int(t[0]), int(t[1]))
    except ValueError:
        raise ValueError(f"--blocks = {text!r}: write NB or NBXxNBY (blocks along x and y), e.g. 4 or 12x1") from None
    if len(t) > 2 or nbx < 1 or nby < 1:
        raise ValueError(f"--blocks = {text!r}: write NB or NBXxNBY, each >= 1")
    return nbx, nby


def block_rects(sheet: Rect, nbx: int, nby: int | None = None, nodes=None) -> list[Rect]:
    """The sheet cut into nbx x nby equal blocks, row-major with x first; with the 3D sheet's `nodes`
    (n_i, n_j) each count must divide its axis' nodes, so a block is whole nodes."""
    nby = nbx if nby is None else nby
    for name, nb, nn in (("x", nbx, nodes[0] if nodes else None), ("y", nby, nodes[1] if nodes else None)):
        if not (isinstance(nb, int) and nb >= 1) or (nn is not None and nn % nb):
            allowed = f"a divisor of the 3D sheet's {nn} nodes along {name}" if nn else "an integer >= 1"
            raise ValueError(f"--blocks: {nb!r} along {name} is not allowed: {allowed}")
    xs = np.linspace(sheet.x0, sheet.x1, nbx + 1)
    ys = np.linspace(sheet.y0, sheet.y1, nby + 1)
    return [Rect(float(xs[i]), float(xs[i + 1]), float(ys[j]), float(ys[j + 1]))
            for i in range(nbx) for j in range(nby)]


def dither_order(ki: int, kj: int) -> list[tuple[int, int]]:
    """The ki x kj nodes of a block in the order a halftone paints them: each next node the one farthest
    from those already painted (ties by index), so that m of them spread over the block (2 x 2: a diagonal
    pair at 2 of 4)."""
    cells = [(a, b) for a in range(ki) for b in range(kj)]
    order = [cells[0]]
    rest = cells[1:]
    while rest:
        far = max(rest, key=lambda c: (min((c[0] - o[0]) ** 2 + (c[1] - o[1]) ** 2 for o in order), -cells.index(c)))
        order.append(far)
        rest.remove(far)
    return order


def halftone_nodes(levels, ki: int, kj: int) -> np.ndarray:
    """The (nbx ki) x (nby kj) node mask of blocks painted at levels[bx][by] in [0, 1]: in each block the
    first round(level ki kj) nodes of dither_order."""
    lv = np.asarray(levels, float)
    nbx, nby = lv.shape
    order = dither_order(ki, kj)
    mask = np.zeros((nbx * ki, nby * kj), int)
    for bx in range(nbx):
        for by in range(nby):
            for a, b in order[:int(round(lv[bx, by] * ki * kj))]:
                mask[bx * ki + a, by * kj + b] = 1
    return mask


def node_rects(sheet: Rect, mask, blocks=None) -> list[Rect]:
    """The painted nodes of a node mask as rectangles of the sheet (node (i, j) of n_i x n_j owns the i-th and
    j-th equal strips, as lubrication.plate_scene reads a 3D layout); with blocks (nbx, nby) a wholly painted
    block is one rectangle."""
    mask = np.asarray(mask, int)
    n_i, n_j = mask.shape
    xs = np.linspace(sheet.x0, sheet.x1, n_i + 1)
    ys = np.linspace(sheet.y0, sheet.y1, n_j + 1)
    done = np.zeros_like(mask)
    out = []
    if blocks is not None:
        ki, kj = n_i // blocks[0], n_j // blocks[1]
        for bx in range(blocks[0]):
            for by in range(blocks[1]):
                sl = (slice(bx * ki, bx * ki + ki), slice(by * kj, by * kj + kj))
                if mask[sl].all():
                    out.append(Rect(float(xs[bx * ki]), float(xs[bx * ki + ki]), float(ys[by * kj]),
                                    float(ys[by * kj + kj])))
                    done[sl] = 1
    for i in range(n_i):
        for j in range(n_j):
            if mask[i, j] and not done[i, j]:
                out.append(Rect(float(xs[i]), float(xs[i + 1]), float(ys[j]), float(ys[j + 1])))
    return out


def named_target(spec: str, x: np.ndarray, y: np.ndarray, sheet: Rect, ceiling: float = np.inf
                 ) -> tuple[np.ndarray, dict]:
    """A designer's target as h~ on the sheet's cells (x, y) and how its success is measured:

    * ``dome:A``: h~ = 1 + (A - 1) cos^2(pi rho / 2) inside the ellipse rho < 1 of the sheet's half sides (1
      beyond), A the centre's h~; success: the design's centre h~ within 2 % of the rise A - 1;
    * ``saddle:A``: h~ = 1 + A (X^2 - Y^2), X, Y over the half sides; success: the design's h~ - 1 correlates
      with the target's by >= 0.9 and its centre curves up along x and down along y;
    * ``wave:N:A``: along x, h~ = 1 - A cos(2 pi N s), s in [0, 1] over the sheet (N interior crests), uniform in
      y; success: N peaks on the sheet's middle line (lubrication.sweeps.count_peaks).

    The objective is the RMS of h~ - h~_target as for a file target.  A target that leaves the chamber
    (0 < h~ < ceiling) is refused."""
    h, info = _named_field(spec, x, y, sheet)
    return check_target_h(repr(spec), h, ceiling), info


def _named_field(spec, x, y, sheet):
    parts = spec.split(":")
    kind = parts[0]
    X, Y = np.meshgrid((x - 0.5 * (sheet.x0 + sheet.x1)) / (0.5 * (sheet.x1 - sheet.x0)),
                       (y - 0.5 * (sheet.y0 + sheet.y1)) / (0.5 * (sheet.y1 - sheet.y0)), indexing="ij")
    try:
        nums = [float(v) for v in parts[1:]]
    except ValueError:
        nums = None
    if kind == "dome" and nums and len(nums) == 1 and nums[0] > 0 and nums[0] != 1:
        rho = np.sqrt(X**2 + Y**2)
        return 1 + (nums[0] - 1) * np.where(rho < 1, np.cos(0.5 * np.pi * rho) ** 2, 0.0), {"kind": "dome",
                                                                                          "height": nums[0]}
    if kind == "saddle" and nums and len(nums) == 1 and 0 < abs(nums[0]) < 1:
        return 1 + nums[0] * (X**2 - Y**2), {"kind": "saddle", "amplitude": nums[0]}
    if kind == "wave" and nums and len(nums) == 2 and nums[0] >= 1 and nums[0] == int(nums[0]) and 0 < nums[1] < 1:
        s_ = (x - sheet.x0) / (sheet.x1 - sheet.x0)
        h = 1 - nums[1] * np.cos(2 * np.pi * nums[0] * s_)
        return np.repeat(h[:, None], y.size, axis=1), {"kind": "wave", "peaks": int(nums[0]), "amplitude": nums[1]}
    raise ValueError(f"--target {spec!r}: a named target is dome:A (A the centre's h~, > 0, not 1), saddle:A "
                     f"(0 < |A| < 1) or wave:N:A (N >= 1 crests, 0 < A < 1), or give FILE.npz")


def centre_h(h: np.ndarray) -> float:
    """The sheet's centre: the mean of its 4 middle cells."""
    i, j = h.shape[0] // 2, h.shape[1] // 2
    return float(h[i - 1:i + 1, j - 1:j + 1].mean())


def target_success(info: dict, h: np.ndarray, target: np.ndarray) -> dict:
    """How close a design comes to a named target, by the measure named_target gives."""
    i, j = h.shape[0] // 2, h.shape[1] // 2
    if info["kind"] == "dome":
        centre = centre_h(h)
        err = abs(centre - info["height"]) / abs(info["height"] - 1)
        return {"centre_h": centre, "rise_error": err, "met": bool(err <= 0.02)}
    if info["kind"] == "saddle":
        a, b = (h - 1).ravel(), (target - 1).ravel()
        norm = np.linalg.norm(a - a.mean()) * np.linalg.norm(b - b.mean())
        corr = float(np.dot(a - a.mean(), b - b.mean()) / norm) if norm > 0 else 0.0   # a flat sheet: none
        cx = float(h[i + 1, j] + h[i - 2, j] - h[i, j] - h[i - 1, j])     # along x at the centre: > 0 curves up
        cy = float(h[i, j + 1] + h[i, j - 2] - h[i, j] - h[i, j - 1])
        sign = np.sign(info["amplitude"])
        return {"correlation": corr, "curvature_x": cx, "curvature_y": cy,
                "met": bool(corr >= 0.9 and sign * cx > 0 and sign * cy < 0)}
    from .sweeps import count_peaks
    n = count_peaks(h[:, j])
    return {"peaks": n, "met": bool(n == info["peaks"])}


def load_plate_target(path, x_sheet: np.ndarray, y_sheet: np.ndarray, ceiling: float) -> np.ndarray:
    """The target's h~ on the scene's sheet cells (nx, ny), checked by name before any solve."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--target {p}: no such file")
    with np.load(p) as z:
        missing = [k for k in ("h", "x", "y") if k not in z.files]
        if missing:
            raise ValueError(f"--target {p}: it has no {missing} (a plate target needs h, x and y, as a plate "
                             f"run's solution.npz has)")
        h, x, y = (np.asarray(z[k], float) for k in ("h", "x", "y"))
    if h.ndim == 3:
        h = h[-1]
    if h.shape != (x.size, y.size):
        raise ValueError(f"--target {p}: h has shape {h.shape}; it must be (x.size, y.size) = ({x.size}, {y.size})")
    for name, a, b in (("x", x, x_sheet), ("y", y, y_sheet)):
        if a.shape != b.shape or not np.allclose(a, b, rtol=0, atol=1e-9):
            raise ValueError(f"--target {p}: its {name} grid ({a.size} cells) is not the scene's sheet grid "
                             f"({b.size} cells from {name}/L = {b[0]:.6g}); write it on the scene's n")
    return check_target_h(p, h, ceiling)


@dataclass
class PlateDesignResult:
    blocks: list            # nbx x nby of 0 / 1 (a halftone: m / (ki kj)): the painted layout, rows along x
    fractions: list         # nb x nb: the relaxation's fractions
    patches: list           # the painted blocks as [x0, x1, y0, y1]
    rms: float
    rms_relaxed: float
    wall_s: float
    evaluations: int
    history: list = field(default_factory=list)
    message: str = ""
    free: dict = field(default_factory=dict)    # the free keys' values (scene_toml writes them into [model])

    def as_json(self) -> dict:
        return {k: getattr(self, k) for k in ("blocks", "fractions", "patches", "free", "rms", "rms_relaxed", "wall_s",
                                              "evaluations", "history", "message")}


# the relaxation's fractions are painted where they pass one of these (the best start of the flips): 1/2 for
# a relaxation that lands on whole blocks, the others for a graded one
PAINT_THRESHOLDS = (0.5, 0.3, 0.4, 0.6, 0.7)
HALFTONE_SWEEPS = 3     # sweeps of the halftone's single-node moves (2 nb solves a sweep)


def _solve_h(args):
    """One solve (a Dask task): the sheet at t_end of a plate model, or None where the solve fails."""
    model, n, t_end, options = args
    from .plate_solver import solve_plate
    sol = solve_plate(model, n, [t_end], options)
    return sol.h[-1] if sol.success else None


class DesignPlate:
    """The block search for one plate scene's model (one reactant), grid, time and target; ``free`` {key: (lo,
    hi)} are model numbers searched with the blocks (parse_free's, lubrication.design)."""

    def __init__(self, model: PlateModel, n: int, t_end: float, target: np.ndarray, blocks=(4, 4), options=None,
                 workers: int = 1, free=None, nodes=None, halftone: bool = False):
        if model.species:
            raise ValueError("design: the plate scene has several species; the block design takes a scene with one "
                             "reactant (its D, Q, c_ini and K_M)")
        if not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"--workers = {workers!r}: allowed an integer >= 1")
        self.model, self.n, self.t_end, self.options, self.workers = model, n, float(t_end), options, workers
        self.nbx, self.nby = (blocks, blocks) if isinstance(blocks, int) else tuple(blocks)
        self.rects = block_rects(model.sheet, self.nbx, self.nby, nodes)
        self.nodes = nodes
        if halftone and nodes is None:
            raise ValueError("--halftone: the plate scene has no 3D layout, so its blocks have no nodes to paint")
        self.halftone = bool(halftone)
        self.kij = (nodes[0] // self.nbx, nodes[1] // self.nby) if nodes is not None else (1, 1)
        self.free = dict(free or {})
        self.target = np.asarray(target, float)
        self.signal = float(np.sqrt(np.mean((self.target - 1.0) ** 2)))
        self.evaluations = 0

    @property
    def nb(self) -> int:
        return self.nbx * self.nby

    def free_values(self, u) -> dict:
        return {k: float(lo + np.clip(v, 0, 1) * (hi - lo)) for v, (k, (lo, hi)) in zip(u, self.free.items())}

    def relaxed_model(self, f, u=()) -> PlateModel:
        """Each block a reaction at f_k x the scene's rate on the one reactant (the free keys at u)."""
        m = self.model.replace(**self.free_values(u))
        species = (PlateSpecies("reactant", D=m.D, weight=1.0, cini_over_C0=m.cini_over_C0),)
        reactions = tuple(PlateReaction(substrate=0, Q=float(m.Q * fk), KM_over_C0=m.KM_over_C0, patches=(r,),
                                        masks=m.masks, name=f"block{k}")     # the scene's masks on every block
                          for k, (fk, r) in enumerate(zip(f, self.rects)))
        return m.replace(species=species, reactions=reactions, patches=(), masks=())

    def painted_model(self, b, u=()) -> PlateModel:
        """The blocks with b_k = 1 as the scene's patches (the one-reactant model; the free keys at u).  With
        halftone a block at a level m / (ki kj) carries m of its nodes (dither_order's on the 3D sheet); the
        plate, whose cells do not resolve a node at the design's n, takes it as the block at m / (ki kj) of the
        rate (relaxed_model)."""
        b = np.asarray(b, float)
        if self.halftone and np.any((b > 0) & (b < 1)):
            return self.relaxed_model(b, u)
        return self.model.replace(patches=tuple(r for bk, r in zip(b, self.rects) if bk >= 0.5),
                                  **self.free_values(u))

    def node_patches(self, b) -> list[Rect]:
        """The painted nodes of layout b as the sheet's rectangles (whole blocks as one)."""
        mask = halftone_nodes(np.asarray(b, float).reshape(self.nbx, self.nby), *self.kij)
        return node_rects(self.model.sheet, mask, (self.nbx, self.nby))

    def rms(self, h) -> float:
        if h is None:
            return FAILED
        return float(np.sqrt(np.mean((h - self.target) ** 2)) / self.signal)

    def _solve_all(self, models) -> list:
        tasks = [(m, self.n, self.t_end, self.options) for m in models]
        self.evaluations += len(tasks)
        if self.workers == 1 or len(tasks) == 1:
            return [_solve_h(t) for t in tasks]
        import dask
        return list(dask.compute(*[dask.delayed(_solve_h)(t) for t in tasks], scheduler="processes",
                                 num_workers=self.workers))

    def _gauss_newton(self, model_of, z, h, best, stage, iterations, step, history, goal=0.0, progress=None,
                      label=None, record_stall=False):
        """Bounded Gauss-Newton on z in [0, 1]^k from (z, h, best): the Jacobian by forward differences (each step
        into the box), each step scipy's lsq_linear in the box, halved until the objective falls.  Each iteration
        goes into `history` as `stage` (with record_stall the one where no step lowers the objective too).
        Returns z, h, best and why it stopped (its `label`, default the stage)."""
        label = label or stage
        from scipy.optimize import lsq_linear

        eye = np.eye(z.size)
        message = f"{label}: {iterations} iterations"
        for it in range(1, iterations + 1):
            if best <= goal:
                return z, h, best, f"{label}: at the goal {goal:g} after {it - 1} iterations"
            dz = np.where(z + step <= 1.0, step, -step)
            cols = self._solve_all([model_of(z + dz[k] * eye[k]) for k in range(z.size)])
            if any(c is None for c in cols):
                return z, h, best, f"{label}: a difference solve failed at iteration {it}"
            J = np.column_stack([(c - h).ravel() / dz[k] for k, c in enumerate(cols)])
            d = lsq_linear(J, (self.target - h).ravel(), bounds=(-z, 1.0 - z)).x
            for _ in range(6):   # halve until the objective falls
                trial = np.clip(z + d, 0.0, 1.0)
                ht = self._solve_all([model_of(trial)])[0]
                if ht is not None and self.rms(ht) < best:
                    z, h, best = trial, ht, self.rms(ht)
                    break
                d *= 0.5
            else:
                if record_stall:
                    history.append({"stage": stage, "iteration": it, "rms": best})
                return z, h, best, f"{label}: no step lowers the objective at iteration {it}"
            history.append({"stage": stage, "iteration": it, "rms": best})
            if progress:
                progress(stage, it, best)
        return z, h, best, message

    def _node_moves(self, b) -> list:
        """Every layout one node more or fewer in one block than b (levels in whole nodes of ki kj)."""
        levels = self.kij[0] * self.kij[1]
        m = np.round(np.asarray(b) * levels).astype(int)
        out = []
        for k in range(m.size):
            for d in (1, -1):
                if 0 <= m[k] + d <= levels:
                    mm = m.copy()
                    mm[k] += d
                    out.append(mm / levels)
        return out

    def _to_height(self, b, u, score, height, history, message):
        """The first free key alone on [0, 1] of its bounds, by Brent's method on centre(h) - height (the
        painted layout b): returns (u, rms, message); u unchanged where the bounds do not bracket it."""
        from scipy.optimize import brentq

        solved = {}     # v -> h: brentq evaluates the two ends again, and the root is taken from here

        def gap(v):
            if v not in solved:
                uu = np.array(u, float)
                uu[0] = v
                solved[v] = self._solve_all([self.painted_model(b, uu)])[0]
            if solved[v] is None:
                raise RuntimeError(f"design: the painted layout does not solve at the free key's {v:.4g} of its "
                                   "bounds")
            return centre_h(solved[v]) - height, solved[v]

        lo, hi = gap(0.0)[0], gap(1.0)[0]
        key = next(iter(self.free))
        if lo * hi > 0:
            history.append({"stage": "height", "iteration": 0, "rms": score, "bracketed": False})
            return u, score, message + f"; height: {key} within its bounds does not bring the centre to {height:g}"
        v = brentq(lambda vv: gap(vv)[0], 0.0, 1.0, xtol=1e-6)
        uu = np.array(u, float)
        uu[0] = v
        rms = self.rms(gap(v)[1])
        history.append({"stage": "height", "iteration": 1, "rms": rms, "bracketed": True})
        return uu, rms, message + f"; height: {key} set so that the centre is at {height:g}"

    def run(self, maxiter: int = 8, goal: float = 1e-3, step: float = 0.05, progress=None,
            centre_height: float | None = None) -> PlateDesignResult:
        """The three stages (module docstring).  centre_height: a dome's asked centre h~ (dome:A): after the
        free keys' refit the first free key is moved, alone, to the value at which the painted layout's centre
        (target_success's, the mean of the 4 middle cells) is at that height, where its bounds bracket it
        (the layout makes the shape, the drive its height); the rms is then the sheet's at that value."""
        t0 = time.perf_counter()
        nb, nf = self.nb, len(self.free)
        z = np.full(nb + nf, 0.5)         # [block fractions, free keys on [0, 1] of their bounds]

        def relaxed(zz):
            return self.relaxed_model(zz[:nb], zz[nb:])

        h = self._solve_all([relaxed(z)])[0]
        if h is None:
            raise RuntimeError("design: the start (every block at half the rate, the free keys mid-range) does not "
                               "solve to t_end")
        best = self.rms(h)
        history = [{"stage": "relax", "iteration": 0, "rms": best}]
        z, h, best, message = self._gauss_newton(relaxed, z, h, best, "relax", maxiter, step, history, goal, progress,
                                                 label="relaxation", record_stall=True)
        rms_relaxed = best
        f, u = z[:nb], z[nb:]
        # the layout: paint the blocks whose f passes a threshold (the best of PAINT_THRESHOLDS), then flip single
        # blocks while one lowers the objective
        starts = [(f >= th).astype(float) for th in PAINT_THRESHOLDS]
        if self.halftone:    # and the relaxation's own fractions, each to the nearest whole number of nodes
            levels = self.kij[0] * self.kij[1]
            starts.append(np.round(f * levels) / levels)
        scores = [self.rms(hk) for hk in self._solve_all([self.painted_model(bk, u) for bk in starts])]
        k = int(np.argmin(scores))
        b, score = starts[k], scores[k]
        history.append({"stage": "paint", "iteration": 0, "rms": score,
                        "threshold": PAINT_THRESHOLDS[k] if k < len(PAINT_THRESHOLDS) else "halftone"})
        for sweep in range(1, (HALFTONE_SWEEPS if self.halftone else nb) + 1):
            # single-block moves: a flip (0 / 1), or with halftone one node more or fewer in a block
            flips = [np.where(np.arange(nb) == k, 1 - b, b) for k in range(nb)] if not self.halftone else \
                self._node_moves(b)
            scores = [self.rms(hk) for hk in self._solve_all([self.painted_model(fb, u) for fb in flips])]
            k = int(np.argmin(scores))
            if scores[k] >= score:
                break
            b, score = flips[k], scores[k]
            history.append({"stage": "paint", "iteration": sweep, "rms": score})
            if progress:
                progress("paint", sweep, score)
        if nf:   # the free keys alone on the painted layout
            hb = self._solve_all([self.painted_model(b, u)])[0]
            if hb is not None:
                u, _, score, _ = self._gauss_newton(lambda uu: self.painted_model(b, uu), u, hb, score, "free", 6,
                                                    0.02, history)
            if centre_height is not None and hb is not None:
                u, score, message = self._to_height(b, u, score, centre_height, history, message)
        return PlateDesignResult(
            blocks=(b if self.halftone else b.astype(int)).reshape(self.nbx, self.nby).tolist(),
            fractions=np.round(f, 6).reshape(self.nbx, self.nby).tolist(),
            patches=[[r.x0, r.x1, r.y0, r.y1] for r in (self.node_patches(b) if self.halftone else
                                                          self.painted_model(b, u).patches)], rms=score,
            rms_relaxed=rms_relaxed, wall_s=time.perf_counter() - t0, evaluations=self.evaluations,
            history=history, message=message, free=self.free_values(u))


def plate_scene_toml(config: dict, res: PlateDesignResult, name: str) -> str:
    """The scene with the painted blocks as its patches: a plate scene `lubrication run` runs as it is."""
    from .design import scene_toml
    return scene_toml({k: v for k, v in config.items() if k != "physical_from_3d"}, res, name)


def paint_3d(scene3d: str, res: PlateDesignResult, enzyme: str) -> str:
    """The 3D scene `scene3d` (a built-in name or a TOML path) with its sheet's patches replaced by the design's
    painted blocks of `enzyme`, each (n_i / nbx) x (n_j / nby) of the sheet's nodes (a halftone's block at a level
    m / (ki kj): its first m nodes of dither_order, one patch each): the scene's text otherwise as it is."""
    import re

    from fullsim.scene import load_scene as load_3d
    from fullsim.scene import resolve_path

    cfg = load_3d(scene3d)
    n_i, n_j = (int(v) for v in cfg["sheet"]["nodes"])
    nbx, nby = len(res.blocks), len(res.blocks[0])
    if n_i % nbx or n_j % nby:
        raise ValueError(f"--to-3d {scene3d}: its sheet's {n_i} x {n_j} nodes do not split into the design's "
                         f"{nbx} x {nby} blocks")
    ki, kj = n_i // nbx, n_j // nby
    text = resolve_path(scene3d).read_text()
    # drop every [[sheet.patch]] table: from its header to the next table header or the end
    kept = re.sub(r"^\[\[sheet\.patch\]\][^\n]*\n(?:(?!\[)[^\n]*\n?)*", "", text, flags=re.M).rstrip() + "\n"
    lv = np.asarray(res.blocks, float)
    whole = [(i, j) for i in range(nbx) for j in range(nby) if lv[i, j] >= 1.0 - 1e-9]
    order = dither_order(ki, kj)
    partial = [(i * ki + a, j * kj + b) for i in range(nbx) for j in range(nby) if (i, j) not in whole
               for a, b in order[:int(round(lv[i, j] * ki * kj))]]
    head = (f"# {scene3d} with its sheet's patches replaced by a design (python -m lubrication design --to-3d): "
            f"the comments below describe the scene's own layout\n")
    lines = [head + kept, f"# the design's {len(whole)} whole blocks of {nbx} x {nby} ({ki} x {kj} nodes each)"
                          + (f" and {len(partial)} single nodes of its halftone" if partial else "")
                          + ", painted by python -m lubrication design --to-3d"]
    for i, j in whole:
        lines += ["", "[[sheet.patch]]", f'enzyme = "{enzyme}"', f"i = [{i * ki}, {i * ki + ki - 1}]",
                  f"j = [{j * kj}, {j * kj + kj - 1}]"]
    for a, b in partial:
        lines += ["", "[[sheet.patch]]", f'enzyme = "{enzyme}"', f"i = [{a}, {a}]", f"j = [{b}, {b}]"]
    return "\n".join(lines) + "\n"


def plate_figure(x, y, target, h, res: PlateDesignResult, path) -> None:
    """Target, design and their difference over the sheet, and the painted blocks."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.2), layout="constrained")
    axs = fig.subplots(1, 3)
    ext = (x[0], x[-1], y[0], y[-1])
    lo, hi = float(min(target.min(), h.min() if h is not None else target.min())), float(target.max())
    for ax, field_, title in ((axs[0], target, "target h~"), (axs[1], h, f"design h~ (rms {res.rms:.2%})")):
        if field_ is not None:
            im = ax.imshow(field_.T, origin="lower", extent=ext, vmin=lo, vmax=hi, cmap="viridis")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x / L")
    fig.colorbar(im, ax=axs[:2], shrink=0.8)
    axs[2].imshow(np.array(res.blocks).T, origin="lower", cmap="Greys", vmin=0, vmax=1.5)
    axs[2].set_title("painted blocks (enzyme: dark)", fontsize=9)
    axs[2].set_xticks([])
    axs[2].set_yticks([])
    fig.savefig(path, dpi=110)

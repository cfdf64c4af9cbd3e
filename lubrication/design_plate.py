"""Inverse design in the plate model: which blocks of the sheet carry the enzyme so that the sheet at the
scene's t_end matches a target h~(x, y).

    python -m lubrication design PLATE_SCENE --target FILE.npz --out DIR [--blocks NB] [--workers W]

The unknowns: the sheet cut into NB x NB equal blocks, each with the enzyme or without (NB dividing the 3D
sheet's 16 nodes a side, a block is 16/NB x 16/NB nodes, so a design paints onto the 3D sheet node for
node).  The objective is the RMS of h~ - h~_target over the sheet's cells relative to the RMS of
h~_target - 1, as in 1D (lubrication.design).

The search, in two stages:

1. The relaxation: each block's enzyme a fraction f in [0, 1] of the scene's rate (one reaction per block,
   lubrication.plate.PlateReaction), fitted by bounded Gauss-Newton: the sheet's Jacobian in f by forward
   differences (one solve a block, in parallel on Dask with --workers > 1), each step the bounded linear
   least-squares (scipy's lsq_linear) within the box, halved until the objective falls.
2. The layout: blocks with f >= 1/2 painted, then single-block flips while one lowers the objective.

The target: FILE.npz with ``h`` (nx, ny) on the sheet's cells (or a stack of which the last is taken), with
``x`` and ``y`` the sheet's cell centres, in the units ``lubrication run`` writes to solution.npz.  Its grid
must be the scene's; it must be finite, inside the chamber (0 < h~ < H/h0) and not flat.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .design import FAILED
from .plate import PlateModel, PlateReaction, PlateSpecies, Rect

__all__ = ["DesignPlate", "PlateDesignResult", "block_rects", "load_plate_target", "paint_3d"]

NODES_3D = 16     # the 3D sheet's nodes a side: a block is a whole number of them


def block_rects(sheet: Rect, nb: int) -> list[Rect]:
    """The sheet cut into nb x nb equal blocks, row-major with x first."""
    if not (isinstance(nb, int) and nb >= 1 and NODES_3D % nb == 0):
        raise ValueError(f"--blocks = {nb!r}: allowed a divisor of the 3D sheet's {NODES_3D} nodes a side "
                         f"(1, 2, 4, 8, 16)")
    xs = np.linspace(sheet.x0, sheet.x1, nb + 1)
    ys = np.linspace(sheet.y0, sheet.y1, nb + 1)
    return [Rect(float(xs[i]), float(xs[i + 1]), float(ys[j]), float(ys[j + 1])) for i in range(nb) for j in range(nb)]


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
    if not np.all(np.isfinite(h)):
        raise ValueError(f"--target {p}: h has {int(np.sum(~np.isfinite(h)))} non-finite values")
    if not (h.min() > 0 and h.max() < ceiling):
        raise ValueError(f"--target {p}: h~ spans {h.min():.4g} .. {h.max():.4g}, outside the chamber: it must be "
                         f"in (0, {ceiling:.4g}) (floor to ceiling, in units of h0)")
    if not np.sqrt(np.mean((h - 1.0) ** 2)) > 1e-12:
        raise ValueError(f"--target {p}: h~ is flat (h~ = 1): there is no shape to design for")
    return h


@dataclass
class PlateDesignResult:
    blocks: list            # nb x nb of 0 / 1: the painted layout, rows along x
    fractions: list         # nb x nb: the relaxation's fractions
    patches: list           # the painted blocks as [x0, x1, y0, y1]
    rms: float
    rms_relaxed: float
    wall_s: float
    evaluations: int
    history: list = field(default_factory=list)
    message: str = ""
    free: dict = field(default_factory=dict)    # no free keys in the block design (scene_toml reads it)

    def as_json(self) -> dict:
        return {k: getattr(self, k) for k in ("blocks", "fractions", "patches", "rms", "rms_relaxed", "wall_s",
                                              "evaluations", "history", "message")}


def _solve_h(args):
    """One solve (a Dask task): the sheet at t_end of a plate model, or None where the solve fails."""
    model, n, t_end, options = args
    from .plate_solver import solve_plate
    sol = solve_plate(model, n, [t_end], options)
    return sol.h[-1] if sol.success else None


class DesignPlate:
    """The block search for one plate scene's model (one reactant), grid, time and target."""

    def __init__(self, model: PlateModel, n: int, t_end: float, target: np.ndarray, nb: int = 4, options=None,
                 workers: int = 1):
        if model.species:
            raise ValueError("design: the plate scene has several species; the block design takes a scene with one "
                             "reactant (its D, Q, c_ini and K_M)")
        if not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"--workers = {workers!r}: allowed an integer >= 1")
        self.model, self.n, self.t_end, self.options, self.workers = model, n, float(t_end), options, workers
        self.rects = block_rects(model.sheet, nb)
        self.nb = nb
        self.target = np.asarray(target, float)
        self.signal = float(np.sqrt(np.mean((self.target - 1.0) ** 2)))
        self.evaluations = 0

    def relaxed_model(self, f) -> PlateModel:
        """Each block a reaction at f_k x the scene's rate on the one reactant."""
        m = self.model
        species = (PlateSpecies("reactant", D=m.D, weight=1.0, cini_over_C0=m.cini_over_C0),)
        reactions = tuple(PlateReaction(substrate=0, Q=float(m.Q * fk), KM_over_C0=m.KM_over_C0, patches=(r,),
                                        name=f"block{k}") for k, (fk, r) in enumerate(zip(f, self.rects)))
        return m.replace(species=species, reactions=reactions, patches=())

    def painted_model(self, b) -> PlateModel:
        """The blocks with b_k = 1 as the scene's patches (the one-reactant model)."""
        return self.model.replace(patches=tuple(r for bk, r in zip(b, self.rects) if bk))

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

    def run(self, maxiter: int = 8, goal: float = 1e-3, step: float = 0.05, progress=None) -> PlateDesignResult:
        from scipy.optimize import lsq_linear

        t0 = time.perf_counter()
        nb2 = self.nb * self.nb
        f = np.full(nb2, 0.5)
        h = self._solve_all([self.relaxed_model(f)])[0]
        if h is None:
            raise RuntimeError("design: the start (every block at half the rate) does not solve to t_end")
        best = self.rms(h)
        history = [{"stage": "relax", "iteration": 0, "rms": best}]
        message = f"relaxation: {maxiter} iterations"
        for it in range(1, maxiter + 1):
            if best <= goal:
                message = f"relaxation: at the goal {goal:g} after {it - 1} iterations"
                break
            # forward differences, each step into the box
            dz = np.where(f + step <= 1.0, step, -step)
            cols = self._solve_all([self.relaxed_model(f + dz[k] * np.eye(nb2)[k]) for k in range(nb2)])
            if any(c is None for c in cols):
                message = f"relaxation: a difference solve failed at iteration {it}"
                break
            J = np.column_stack([(c - h).ravel() / dz[k] for k, c in enumerate(cols)])
            d = lsq_linear(J, (self.target - h).ravel(), bounds=(-f, 1.0 - f)).x
            for _ in range(6):   # halve until the objective falls
                trial = np.clip(f + d, 0.0, 1.0)
                ht = self._solve_all([self.relaxed_model(trial)])[0]
                if ht is not None and self.rms(ht) < best:
                    f, h, best = trial, ht, self.rms(ht)
                    break
                d *= 0.5
            else:
                message = f"relaxation: no step lowers the objective at iteration {it}"
                history.append({"stage": "relax", "iteration": it, "rms": best})
                break
            history.append({"stage": "relax", "iteration": it, "rms": best})
            if progress:
                progress("relax", it, best)
        rms_relaxed = best
        # the layout: paint f >= 1/2, then flip single blocks while one lowers the objective
        b = (f >= 0.5).astype(int)
        score = self.rms(self._solve_all([self.painted_model(b)])[0])
        history.append({"stage": "paint", "iteration": 0, "rms": score})
        for sweep in range(1, nb2 + 1):
            flips = [np.where(np.arange(nb2) == k, 1 - b, b) for k in range(nb2)]
            scores = [self.rms(hk) for hk in self._solve_all([self.painted_model(fb) for fb in flips])]
            k = int(np.argmin(scores))
            if scores[k] >= score:
                break
            b, score = flips[k], scores[k]
            history.append({"stage": "paint", "iteration": sweep, "rms": score})
            if progress:
                progress("paint", sweep, score)
        return PlateDesignResult(
            blocks=b.reshape(self.nb, self.nb).tolist(), fractions=np.round(f, 6).reshape(self.nb, self.nb).tolist(),
            patches=[[r.x0, r.x1, r.y0, r.y1] for bk, r in zip(b, self.rects) if bk], rms=score,
            rms_relaxed=rms_relaxed, wall_s=time.perf_counter() - t0, evaluations=self.evaluations,
            history=history, message=message)


def plate_scene_toml(config: dict, res: PlateDesignResult, name: str) -> str:
    """The scene with the painted blocks as its patches: a plate scene `lubrication run` runs as it is."""
    from .design import scene_toml
    return scene_toml({k: v for k, v in config.items() if k != "physical_from_3d"}, res, name)


def paint_3d(scene3d: str, res: PlateDesignResult, enzyme: str) -> str:
    """The 3D scene `scene3d` (a built-in name or a TOML path) with its sheet's patches replaced by the design's
    painted blocks, each 16/NB x 16/NB nodes of `enzyme`: the scene's text otherwise as it is."""
    import re

    from fullsim.scene import load_scene as load_3d
    from fullsim.scene import resolve_path

    cfg = load_3d(scene3d)
    nodes = tuple(int(v) for v in cfg["sheet"]["nodes"])
    nb = len(res.blocks)
    if nodes != (NODES_3D, NODES_3D):
        raise ValueError(f"--to-3d {scene3d}: its sheet has {nodes[0]} x {nodes[1]} nodes; the blocks paint a "
                         f"{NODES_3D} x {NODES_3D} sheet")
    k = NODES_3D // nb
    text = resolve_path(scene3d).read_text()
    # drop every [[sheet.patch]] table: from its header to the next table header or the end
    kept = re.sub(r"^\[\[sheet\.patch\]\][^\n]*\n(?:(?!\[)[^\n]*\n?)*", "", text, flags=re.M).rstrip() + "\n"
    painted = [(i, j) for i in range(nb) for j in range(nb) if res.blocks[i][j]]
    head = (f"# {scene3d} with its sheet's patches replaced by a design (python -m lubrication design --to-3d): "
            f"the comments below describe the scene's own layout\n")
    lines = [head + kept, f"# the design's {len(painted)} of {nb} x {nb} blocks ({k} x {k} nodes each), painted by "
                          f"python -m lubrication design --to-3d"]
    for i, j in painted:
        lines += ["", "[[sheet.patch]]", f'enzyme = "{enzyme}"', f"i = [{i * k}, {i * k + k - 1}]",
                  f"j = [{j * k}, {j * k + k - 1}]"]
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

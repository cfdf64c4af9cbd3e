"""``python -m lubrication design``: the command around lubrication.design (checks, the search, the outputs)."""
from __future__ import annotations

import json
import sys

import numpy as np

from chemomorph.io import check_out_dir, write_text_atomic


def main(args) -> int:
    from .api import solve
    from .design import Design1D, figure, load_target, parse_free, scene_toml
    from .discretisation import Discretisation
    from .scene import load_scene

    check_out_dir(args.out)
    scene = load_scene(str(args.scene), args.set)
    from .plate_scene import PlateScene
    if isinstance(scene, PlateScene):
        return _plate(args, scene)
    if getattr(scene, "runs", None) and len(scene.runs) > 1:
        raise ValueError(f"scene {args.scene}: it has {len(scene.runs)} models; design takes a scene with one")
    model, n, t_end = scene.model, scene.n_chamber, float(scene.times[-1])
    x = Discretisation(model, n).x
    target = load_target(args.target, x, 1.0 / model.h0_over_H)
    free = parse_free(args.free, model)
    if args.maxiter < 1:
        raise ValueError(f"--maxiter = {args.maxiter}: must be >= 1")
    problem = Design1D(model, n, t_end, target, args.patches, free, scene.solver)

    def progress(gen, best):
        print(f"\rgeneration {gen}: best rms {best:.4%}", end="", file=sys.stderr, flush=True)

    if not 0 <= args.goal < 1:
        raise ValueError(f"--goal = {args.goal}: allowed 0 <= goal < 1 (rms relative to the target's signal)")
    res = problem.run(seed=args.seed, maxiter=args.maxiter, goal=args.goal, progress=progress)
    print(file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "design.json", json.dumps(
        dict(scene=str(args.scene), target=str(args.target), n=n, t_end=t_end, **res.as_json()), indent=1) + "\n")
    write_text_atomic(args.out / "design.toml", scene_toml(scene.config, res, f"{scene.name}-design"))
    sol = solve(problem.model_for_result(res), n, [t_end], scene.solver)
    figure(x, target, sol.h[-1] if sol.success else None, res, args.out / "design.png")
    print(f"patches {res.patches}" + (f", {res.free}" if res.free else "") +
          f": rms {res.rms:.3%} of the target's signal in {res.wall_s:.1f} s ({res.evaluations} solves)")
    print(f"wrote {args.out / 'design.json'}, design.toml, design.png")
    return 0 if res.rms < 1.0 else 3


def _plate(args, scene) -> int:
    """The block design of a plate scene (lubrication.design_plate)."""
    from .design import parse_free
    from .design_plate import (
        DesignPlate,
        load_plate_target,
        named_target,
        parse_blocks,
        plate_figure,
        plate_scene_toml,
        target_success,
    )
    from .plate_discretisation import PlateDiscretisation
    from .plate_solver import solve_plate

    if len(scene.runs) > 1:
        raise ValueError(f"scene {args.scene}: it has {len(scene.runs)} models; design takes a scene with one")
    if args.patches != 1:
        raise ValueError("design of a plate scene: its unknowns are the blocks (--blocks NB or NBXxNBY); --patches "
                         "is the 1D design's")
    if args.to_3d:
        from fullsim.scene import resolve_path
        resolve_path(args.to_3d)          # a 3D scene that exists, named before any solve
    model, n, t_end = scene.model, scene.n, float(scene.times[-1])
    nbx, nby = parse_blocks(args.blocks)
    nodes = None
    if scene.config.get("layout"):
        from .plate_shape import _sheet_nodes
        nodes = _sheet_nodes(scene.config["layout"])[4]
    d = PlateDiscretisation(model, n)
    info = None
    if str(args.target).endswith(".npz") or ":" not in str(args.target):
        target = load_plate_target(args.target, d.x, d.y, model.ceiling)
    else:
        target, info = named_target(str(args.target), d.x, d.y, model.sheet, model.ceiling)
    free = parse_free(args.free, model)
    if args.maxiter < 1:
        raise ValueError(f"--maxiter = {args.maxiter}: must be >= 1")
    if not 0 <= args.goal < 1:
        raise ValueError(f"--goal = {args.goal}: allowed 0 <= goal < 1 (rms relative to the target's signal)")
    problem = DesignPlate(model, n, t_end, target, (nbx, nby), scene.solver, args.workers, free, nodes,
                          halftone=getattr(args, "halftone", False))

    def progress(stage, it, best):
        print(f"\r{stage} {it}: best rms {best:.4%}", end="", file=sys.stderr, flush=True)

    height = info["height"] if (info and info["kind"] == "dome" and free) else None
    res = problem.run(maxiter=args.maxiter, goal=args.goal, progress=progress, centre_height=height)
    print(file=sys.stderr)
    sol = solve_plate(problem.painted_model(sum(res.blocks, []), [
        (res.free[k] - lo) / (hi - lo) for k, (lo, hi) in free.items()]), n, [t_end], scene.solver)
    h = sol.h[-1] if sol.success else None
    success = target_success(info, h, target) if (info and h is not None) else None
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "design.json", json.dumps(
        dict(scene=str(args.scene), target=str(args.target), n=n, t_end=t_end, blocks_shape=[nbx, nby],
             **res.as_json(), **({"named": info, "success": success} if info else {})), indent=1) + "\n")
    config = scene.config
    if problem.halftone and any(0 < v < 1 for row in res.blocks for v in row):
        # the painted nodes as patches: a grid fine enough to carry a node (two cells a side, the model's rule)
        side = min(min(p[1] - p[0], p[3] - p[2]) for p in res.patches)
        config = {**config, "n": max(n, int(np.ceil(2.0 / side / 16.0)) * 16)}
    write_text_atomic(args.out / "design.toml", plate_scene_toml(config, res, f"{scene.name}-design"))
    plate_figure(d.x, d.y, target, h, res, args.out / "design.png")
    if h is not None:     # for python -m lubrication design-check (the 3D run of the design against it)
        np.savez(args.out / "design.npz", x=d.x, y=d.y, h=h, target=target,
                 layout=str(scene.config.get("layout") or ""),
                 t_end_minutes=float(scene.config.get("t_end_minutes", np.nan)), ceiling=float(model.ceiling))
    painted = (f"{len(res.patches)} of {nbx * nby} blocks painted" if not problem.halftone else
               f"a halftone of {sum(map(sum, res.blocks)):.4g} of {nbx * nby} blocks in {len(res.patches)} patches")
    print(painted + (f", {res.free}" if res.free else "") +
          f": rms {res.rms:.3%} of the target's signal (relaxed {res.rms_relaxed:.3%}) in {res.wall_s:.1f} s "
          f"({res.evaluations} solves)" + (f"; {success}" if success else ""))
    written = "design.toml, design.png"
    if args.to_3d:
        from .design_plate import paint_3d
        enzyme = scene.config.get("enzyme")
        if not enzyme:
            raise ValueError(f"--to-3d: the plate scene {args.scene} names no enzyme (give enzyme = ... or a layout)")
        write_text_atomic(args.out / "design-3d.toml", paint_3d(args.to_3d, res, enzyme))
        written += ", design-3d.toml"
    print(f"wrote {args.out / 'design.json'}, {written}")
    return 0 if res.rms < 1.0 else 3

"""``python -m lubrication design``: the command around lubrication.design (checks, the search, the outputs)."""
from __future__ import annotations

import json
import sys

from chemomorph.io import check_out_dir, write_text_atomic


def main(args) -> int:
    from .api import solve
    from .design import Design1D, figure, load_target, parse_free, scene_toml
    from .discretisation import Discretisation
    from .scene import load_scene

    check_out_dir(args.out)
    scene = load_scene(str(args.scene), args.set)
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

"""A plate design checked in 3D, and the target re-aimed by the 3D's mismatch (output space mapping).

    python -m lubrication design PLATE_SCENE --target T.npz --to-3d SCENE3D --out D0
    python -m fullsim run D0/design-3d.toml --out D0/3d
    python -m lubrication design-check D0 D0/3d            # D0/check-3d.json, target-next.npz, check-3d.png
    python -m lubrication design PLATE_SCENE --target D0/target-next.npz --to-3d SCENE3D --out D1
    python -m fullsim run D1/design-3d.toml --out D1/3d
    python -m lubrication design-check D1 D1/3d --target T.npz

The 3D sheet at the design's time is read as the plate's h~ (lubrication.plate_shape.plate_h_from_nodes).
With c the plate's sheet of the design and f the 3D's, the mismatch is d = f - c, and the next design aims
the plate at t - d, t the user's target: where the mismatch of the next layout is the same, its 3D sheet is
then t (Bandler's output space mapping).  Every rms is relative to the RMS of t - 1, as the design's own.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from chemomorph.io import write_text_atomic

__all__ = ["check_3d", "rms_rel"]


def rms_rel(h, target) -> float:
    """RMS of h - target over the sheet's cells, relative to the RMS of target - 1."""
    return float(np.sqrt(np.mean((np.asarray(h) - target) ** 2)) / np.sqrt(np.mean((np.asarray(target) - 1.0) ** 2)))


def _snapshot(run_dir: Path, minutes: float) -> Path:
    path = Path(run_dir) / f"snapshot_{minutes:08.2f}min.npz"
    if not path.exists():
        have = sorted(p.name for p in Path(run_dir).glob("snapshot_*min.npz"))
        raise ValueError(f"design-check: the 3D run {run_dir} has no snapshot at the design's {minutes:g} min "
                         f"({path.name}); it has {have or 'none'}")
    return path


def check_3d(design_dir, run_dir, original=None) -> dict:
    """Compare the 3D run of a design (DIR/design.npz, written by ``lubrication design``) with the target,
    write DIR/check-3d.json, DIR/target-next.npz (t - d) and DIR/check-3d.png; returns the json's dict.
    original: the user's target (an .npz with h on the same cells); default the design's own target (the
    first round, where they are one)."""
    design_dir = Path(design_dir)
    path = design_dir / "design.npz"
    if not path.exists():
        raise ValueError(f"design-check: {path} is missing (run python -m lubrication design ... --to-3d first)")
    d = np.load(path)
    x, y, c, aimed = d["x"], d["y"], d["h"], d["target"]
    layout, minutes, ceiling = str(d["layout"]), float(d["t_end_minutes"]), float(d["ceiling"])
    if not layout or not np.isfinite(minutes):
        raise ValueError(f"design-check: the design's plate scene has no 3D layout or no t_end_minutes ({path}): "
                         "there is no 3D sheet to compare with")
    t = aimed if original is None else np.load(original)["h"]
    if t.shape != c.shape:
        raise ValueError(f"design-check --target {original}: h of shape {t.shape}, the design's cells are {c.shape}")
    snap = _snapshot(run_dir, minutes)
    from .design_plate import centre_h
    from .plate_shape import plate_h_from_nodes
    f = plate_h_from_nodes(np.load(snap)["positions"], layout, x, y)
    mismatch = f - c
    nxt = t - mismatch
    clipped = int(np.sum((nxt <= 0.02) | (nxt >= ceiling - 0.02)))
    nxt = np.clip(nxt, 0.02, ceiling - 0.02)       # the next target must lie in the chamber
    out = {"design": str(design_dir), "run_3d": str(run_dir), "snapshot": snap.name, "minutes": minutes,
           "target": str(original) if original is not None else "the design's own",
           "rms_3d": rms_rel(f, t), "rms_plate": rms_rel(c, t), "rms_plate_to_aim": rms_rel(c, aimed),
           "rms_mismatch": float(np.sqrt(np.mean(mismatch ** 2)) / np.sqrt(np.mean((t - 1.0) ** 2))),
           "centre_3d": centre_h(f), "centre_target": centre_h(t), "centre_plate": centre_h(c),
           "next_target_cells_clipped": clipped}
    np.savez(design_dir / "target-next.npz", h=nxt, x=x, y=y)
    write_text_atomic(design_dir / "check-3d.json", json.dumps(out, indent=1) + "\n")
    _figure(x, y, t, c, f, out, design_dir / "check-3d.png")
    return out


def _figure(x, y, t, c, f, info, path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.0), layout="constrained")
    axs = fig.subplots(1, 4)
    ext = (x[0], x[-1], y[0], y[-1])
    lo, hi = float(min(t.min(), c.min(), f.min())), float(max(t.max(), c.max(), f.max()))
    for ax, v, title in ((axs[0], t, "target h~"), (axs[1], c, f"plate (rms {info['rms_plate']:.1%})"),
                         (axs[2], f, f"3D (rms {info['rms_3d']:.1%})")):
        im = ax.imshow(v.T, origin="lower", extent=ext, vmin=lo, vmax=hi, cmap="viridis")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x / L")
    fig.colorbar(im, ax=axs[:3], shrink=0.8)
    j = t.shape[1] // 2
    for v, lab in ((t, "target"), (c, "plate"), (f, "3D")):
        axs[3].plot(x, v[:, j], label=lab)
    axs[3].set_title("centre line", fontsize=9)
    axs[3].set_xlabel("x / L")
    axs[3].legend(fontsize=8)
    fig.savefig(path, dpi=110)

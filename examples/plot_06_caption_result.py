"""
Reading a committed 3D caption result
=====================================

Every caption scene's 3D run is in the repository (``docs/results/<scene>/``): its sheet at the
snapshot times, classified in the paper's words. Here fig2b's dome at 390 minutes.
"""
from pathlib import Path

from matplotlib.figure import Figure

import fullsim
from fullsim.sheet import shape

run = Path(fullsim.__file__).resolve().parents[1] / "docs" / "results" / "fig2b"   # in a checkout
snap = sorted(run.glob("snapshot_*min.npz"))[-1]
pos, nodes, r0, b0, _ = shape.load(snap)
c = shape.classify(pos, nodes, r0=r0, b0=b0)
print(snap.name, "->", c["label"], f"(centre {c['max_h']:.2f} dx over its rest)")

P = pos.reshape(*nodes, 3)
fig = Figure(figsize=(5, 3.5), layout="constrained")
ax = fig.subplots()
im = ax.pcolormesh(P[..., 0], P[..., 1], P[..., 2] - r0, shading="gouraud")
fig.colorbar(im, ax=ax, label="height above rest (dx)")
ax.set_aspect("equal")
ax.set_title(f"fig2b at {snap.stem.split('_')[1]}: {c['label']}")

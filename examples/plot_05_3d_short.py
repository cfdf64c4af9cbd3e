"""
A short 3D run and its shape
============================

The lift scene (a prescribed upward force on the sheet, no chemistry) on a small box for a few
hundred steps: the jitted 3D step, the sheet's nodes, and the shape classifier's word for them.
The first run on a machine compiles the step (about a minute); later runs load it from the cache.
"""
from matplotlib.figure import Figure

import fullsim

cfg = fullsim.load_scene("lift", {"domain.shape": [24, 24, 12], "sheet.nodes": [8, 8], "sheet.snapshots": [],
                                  "scene.duration": 20.0, "scene.progress": False, "lift.weights": 6.0})
sim, meta = fullsim.run(cfg)
shape = fullsim.shape_of(sim)
print(f"{sim.time_step} steps, {meta['timing']['mlups']:.1f} MLUPS; shape: {shape['label']}")

P = sim.couplers[0].positions.reshape(8, 8, 3)
fig = Figure(figsize=(5, 3.5), layout="constrained")
ax = fig.subplots()
im = ax.pcolormesh(P[..., 0], P[..., 1], P[..., 2] - shape["r0"], shading="gouraud")
fig.colorbar(im, ax=ax, label="height above rest (dx)")
ax.set_aspect("equal")
ax.set_title(f"the sheet after {sim.units.time_si(sim.time_step):.0f} s: {shape['label']}")

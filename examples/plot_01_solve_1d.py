"""
A first lubrication solve
=========================

The Fig 6 scene: a catalase patch on the middle 40 % of the sheet. The reactant is used up over the
patch, the lighter fluid rises above it, and the rolls of that flow lift the sheet at x/L ~ 0.3 and
0.7 while its middle and edges sink.
"""
import lubrication as lub

scene = lub.load_scene("fig6")
sol = lub.solve(scene.model, scene.n, scene.times)
print(sol.summary())
fig = sol.plot(title="Fig 6: a central catalase patch")

# %%
# The same solution with physical units beside the dimensionless ones:
ds = sol.to_xarray(physical=scene.physical, time_scale=scene.time_scale)
print(ds["time_s"].values, "s")
print(f"largest rise {float((ds['h_m'] - scene.physical.h0).max()) * 1e9:.2f} nm")

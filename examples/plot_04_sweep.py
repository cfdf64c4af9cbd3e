"""
A parameter sweep
=================

The Rayleigh number of Fig 6 at five values: the sweep runs on threads in this process and returns a
pandas table, one row per point.
"""
from matplotlib.figure import Figure

import lubrication as lub

df = lub.sweep("fig6", {"Ra": [0.25, 0.5, 1.0, 2.0, 4.0]}, sets={"n_chamber": 128}, out="out/gallery-sweep",
               workers=2)
print(df.columns.tolist())
print(df[["Ra", "status", "max_abs_h_minus_1", "n_peaks"]])

fig = Figure(figsize=(5, 3.5), layout="constrained")
ax = fig.subplots()
ax.loglog(df["Ra"], df["max_abs_h_minus_1"], "o-")
ax.set_xlabel("Ra")
ax.set_ylabel("max |h~ - 1| at t_end")

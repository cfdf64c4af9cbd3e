"""
The paper's Fig 8 from the lubrication model
============================================

Four catalase stripes: the sheet rises between them, four peaks at the same x/L as the paper's.
``python -m paper_figs`` draws every figure of the paper; this is its 1D part for Fig 8.
"""
import lubrication as lub

scene = lub.load_scene("fig8")
sol = lub.solve(scene.model, scene.n, scene.times)
print(sol.summary())
fig = sol.plot(title="Fig 8: four catalase stripes")

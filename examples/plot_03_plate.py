"""
The plate: a 2D run
===================

The 2D model h(x, y, t) of the Fig 2b layout (catalase centre, alkaline-phosphatase rim), through
the same ``lub.solve`` as the 1D strip, on a coarse grid so that it runs in seconds.
"""
import lubrication as lub

scene = lub.load_scene("fig2b-2d", {"n": 32})
sol = lub.solve(scene.model, scene.n, [0.002, 0.004])
print(sol.summary())
fig = sol.plot(title="fig2b-2d, n = 32")

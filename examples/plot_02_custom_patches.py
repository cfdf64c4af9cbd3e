"""
Your own patch layout
=====================

Two catalase patches instead of one, as a model built in Python and as the Fig 6 scene with an
override; both give the same sheet.
"""
from dataclasses import replace

import numpy as np

import lubrication as lub

base = lub.load_scene("fig6").model
model = replace(base, patches=(lub.Patch(0.3, 0.42), lub.Patch(0.58, 0.7)))
a = lub.solve(model, 256, [0.004, 0.008, 0.012])
b = lub.solve(lub.load_scene("fig6", {"patches": [[0.3, 0.42], [0.58, 0.7]]}).model, 256, [0.004, 0.008, 0.012])
print("the two ways agree:", np.array_equal(a.h, b.h))
fig = a.plot(title="two catalase patches")

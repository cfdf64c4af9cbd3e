"""The lubrication model of the sheet (eqns 23-24 of Manna et al. 2020): h(x, t) over a 1D strip or
h(x, y, t) over a 2D plate, coupled to the reactant depletion c, on SUNDIALS CVODE and IDA.

    import lubrication as lub

    scene = lub.load_scene("fig6")
    sol = lub.solve(scene.model, scene.n, scene.times)
    sol.plot()

The layers: models (:class:`SheetModel`, :class:`PlateModel`, with :class:`Patch` and :class:`Rect`),
their discretisations (``lubrication.discretisation``, ``lubrication.plate_discretisation``: the state
vector's layout), the solvers (:func:`solve`, :class:`SolverOptions`) and the results
(:class:`Solution`, :class:`PlateSolution`).
"""
from .api import as_options, load_scene, run_scene, solve, sweep
from .model import Patch, SheetModel, mobility
from .options import SolverOptions
from .params import PhysicalParameters
from .plate import PlateModel, Rect
from .plate_scene import PlateScene
from .plate_solver import PlateSolution
from .scene import Scene, builtin_scenes
from .solution import Solution, TerminalEvent

__all__ = ["Patch", "PhysicalParameters", "PlateModel", "PlateScene", "PlateSolution", "Rect", "Scene", "SheetModel",
           "Solution", "SolverOptions", "TerminalEvent", "as_options", "builtin_scenes", "load_scene", "mobility",
           "run_scene", "solve", "sweep"]

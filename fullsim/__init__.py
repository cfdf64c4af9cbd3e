"""The 3D reference: a D3Q19 lattice-Boltzmann fluid, an immersed-boundary sheet and reacting species.

    import fullsim

    cfg = fullsim.load_scene("fig2b", {"scene.duration": 600.0})   # 10 simulated minutes
    sim, meta = fullsim.run(cfg, outdir="out/fig2b")
    print(fullsim.shape_of(sim))                                     # the sheet's shape in the paper's words

The layers: the scene (``fullsim.scene``: TOML tables, every check before a step), the engine
(:class:`Simulation`: fluid, species, couplers; ``Simulation.step`` runs compiled steps) and the sheet
(``fullsim.sheet``: network, immersed-boundary coupler, node reactions, the shape classifier).
"""
from .api import builtin_scenes, load_scene, shape_of
from .engine import Simulation
from .scene import run, setup_run

__all__ = ["Simulation", "builtin_scenes", "classify", "label", "load_scene", "run", "setup_run", "shape_of"]


def __getattr__(name):
    """classify and label of fullsim.sheet.shape, imported on first use (not with the package, so that
    `python -m fullsim.sheet.shape` runs its module once)."""
    if name in ("classify", "label"):
        from .sheet import shape
        return getattr(shape, name)
    raise AttributeError(f"module 'fullsim' has no attribute {name!r}")

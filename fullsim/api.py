"""Python entry points of the 3D model beside the command line (``python -m fullsim``)."""
from __future__ import annotations

from chemomorph.config import as_sets

from .scene import SCENE_DIR
from .scene import load_scene as _load

__all__ = ["builtin_scenes", "load_scene", "shape_of"]


def builtin_scenes() -> list[str]:
    """The names of the built-in scenes (fullsim/scenes/*.toml)."""
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def load_scene(scene, sets=()):
    """A validated scene configuration (a built-in name or a TOML path) with overrides as a list of
    'KEY=VALUE', a dict {KEY: value} or one string; every check runs here, before any step.

    >>> load_scene("fig2b", {"scene.duration": 60.0})["scene"]["duration"]
    60.0
    """
    return _load(str(scene), as_sets(sets))


def shape_of(sim) -> dict:
    """The sheet's shape now, in the paper's words (fullsim.sheet.shape.classify on the nodes of the
    run's sheet, with its rest height and node spacing); raises ValueError for a run without a sheet.

    Example::

        sim, meta = fullsim.run(fullsim.load_scene("fig2b", {"scene.duration": 600.0}))
        fullsim.shape_of(sim)["label"]       # 'flat' after 10 minutes
    """
    from .sheet.shape import classify
    sheet = next((cp for cp in sim.couplers if hasattr(cp, "positions") and hasattr(cp, "spec")), None)
    if sheet is None:
        raise ValueError("this simulation has no sheet: nothing to classify")
    return classify(sheet.positions, tuple(sheet.spec.nodes), r0=sheet.lat.r0_wall, b0=sheet.lat.b0)

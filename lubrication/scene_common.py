"""What the strip (1D) and the plate (2D) scenes share: the one model of a plain scene and its time scale."""
from __future__ import annotations

__all__ = ["SceneRuns", "only_model"]


def only_model(scene):
    """The model of a scene with one run (a scene with a [sweep] has several: take one from scene.runs)."""
    if len(scene.runs) != 1:
        raise ValueError(f"scene {scene.name!r} has {len(scene.runs)} runs ({[r[0] for r in scene.runs]}): "
                         f"take one from scene.runs")
    return scene.runs[0][1]


class SceneRuns:
    """Mixin of Scene and PlateScene (dataclasses with ``runs`` and ``config``)."""

    @property
    def model(self):
        """The scene's model (lubrication.solve's first argument)."""
        return only_model(self)

    @property
    def time_scale(self) -> str:
        """The time scale of the scene's numbers (Table 3): the t~ of its outputs."""
        return str(self.config.get("time_scale", "Ra"))

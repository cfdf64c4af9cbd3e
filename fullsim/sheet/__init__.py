"""Immersed-boundary elastic sheet with catalytic patches (Manna et al. 2020, eqns 1, 4-6).

kernel: IB interpolation/spreading; network: rod energy and forces; diagnostics:
curvatures and heights; reactions: node chemistry; spec: the [sheet] scene table;
coupler: the engine coupler; section: the scene extension SCENE_SECTION.
"""


def __getattr__(name):
    # the scene loader looks up fullsim.sheet.SCENE_SECTION; import it only then
    if name == "SCENE_SECTION":
        from .section import SCENE_SECTION
        return SCENE_SECTION
    raise AttributeError(name)

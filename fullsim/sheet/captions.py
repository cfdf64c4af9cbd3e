"""The paper's words for the shapes of Figs 1-4 at their caption times, and whether a classified
shape (fullsim.sheet.shape.classify) says the same.

``CAPTIONS[scene]`` is a ``Caption``: the paper's phrase, the caption time (simulated minutes) and
what fullsim.sheet.shape must report for it: a label and, for the strips, the number of humps or
rolled ends where the caption names them.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Caption", "CAPTIONS", "matches"]


@dataclass(frozen=True)
class Caption:
    words: str                      # the paper's phrase
    minutes: float                  # caption time T, simulated minutes
    label: str                      # fullsim.sheet.shape label that means the same
    peaks: int | None = None        # strips: number of humps, where the caption counts them
    ends_rolled: bool | None = None  # strips: both ends folded over, where the caption says so


CAPTIONS = {
    "fig1c": Caption("envelope", 390.0, "envelope"),
    "fig1d": Caption("dome", 320.0, "dome"),
    "fig2b": Caption("dome", 390.0, "dome"),
    "fig2c": Caption("bowl", 390.0, "bowl"),
    "fig2d": Caption("roll", 390.0, "roll"),
    "fig3b": Caption("wing", 490.0, "wing"),
    "fig3c": Caption("dome", 420.0, "dome"),
    "fig3d": Caption("saddle", 236.0, "saddle"),
    "fig4b": Caption("wave with two peaks", 530.0, "wave", peaks=2),
    "fig4c": Caption("wave", 530.0, "wave"),
    "fig4d": Caption("central dome with rolled ends", 530.0, "dome", ends_rolled=True),
}


def matches(shape: dict, caption: Caption) -> bool:
    """True when the classified shape (a dict of fullsim.sheet.shape.classify) is the caption's."""
    if shape.get("label") != caption.label:
        return False
    if caption.peaks is not None and shape.get("peaks") != caption.peaks:
        return False
    return caption.ends_rolled is None or bool(shape.get("ends_rolled")) == caption.ends_rolled

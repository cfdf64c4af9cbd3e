"""Cross-model comparisons: the lubrication model against the 3D reference, with numbers.

    from validation import compare_pair, run_comparison

    report = run_comparison("out/validation", quick=True)     # Figs 6 and 8: both models, the ratios, the plots

``compare_pair`` runs one pair (the 3D strip and the lubrication scene of the same inputs) and returns
the curves and their ratio; ``validation.aspect`` and ``validation.depth`` hold the studies of what the
ratio is made of (stripe wavelength, the depletion's depth).
"""
from .compare import compare_pair, run_comparison, write_report

__all__ = ["compare_pair", "run_comparison", "write_report"]

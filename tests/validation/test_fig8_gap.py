"""The Fig 8 gap study's inputs: the consistent lubrication set and the widened 3D strip."""
import pytest

from fullsim.scene import load_scene
from fullsim.sheet.section import _spec
from fullsim.sheet.spec import enzyme_map
from validation import fig8_gap


def test_consistent_set_reproduces_table4_for_the_fig6_sheet():
    # the Fig 6 sheet (kappa_b 0.22 pN mm^2, L = 4 mm) on Table 4's tau_Ra row: Ra 1, B 2.1e-7, D~ 0.19
    ra, b, tau = fig8_gap.consistent_set(kappa_b=0.22e-18, L=4e-3, D_tilde=0.185)
    assert ra == pytest.approx(1.0, rel=0.01)
    assert b == pytest.approx(2.1e-7, rel=0.03)
    assert tau == pytest.approx(2.07e3, rel=0.01)


def test_wide_strip_has_every_stripe_across_the_whole_width():
    cfg = load_scene("fig4b")
    n_j = 28
    wide = load_scene("fig4b", [f"sheet.nodes=[60, {n_j}]", fig8_gap._patch_sets(cfg, n_j)])
    spec = _spec(wide["sheet"])
    enz = enzyme_map(spec).reshape(60, n_j)
    narrow = enzyme_map(_spec(cfg["sheet"])).reshape(60, 8)
    assert (enz == enz[:, :1]).all()                 # the same enzyme along every row across
    assert (enz[:, 0] == narrow[:, 0]).all()         # and the stripes of fig4b along x

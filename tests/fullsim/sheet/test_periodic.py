"""A sheet across a periodic axis: the system is invariant under a shift along it."""
import numpy as np
import pytest

from fullsim.scene import load_scene, run
from fullsim.units import SetupError

STRIP = ["domain.shape=[16, 6, 10]", "domain.periodic=[false, true, false]", "sheet.nodes=[6, 4]",
         'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [0, 3]}]', "sheet.wall_r0_dx=3.0", "scene.steps=300",
         "domain.dt=1.67e-2", "species.H2O2.C_init=400.0", "sheet.excess_density=0.002"]


def _run(y_centre_dx):
    cfg = load_scene("fig2b", STRIP + [f"sheet.centre_xy=[8.0e-4, {y_centre_dx * 1e-4!r}]"])
    sim, _ = run(cfg, None, progress=False)
    return sim


def test_shifting_the_sheet_along_the_periodic_axis_shifts_the_solution():
    """The sheet (4 nodes x 1.5 dx = the 6-cell period) centred at y = 3 dx, and at y = 1 dx, where
    it crosses the seam: after 300 steps of the catalase drive the nodes have the same heights and
    the reactant is the same field shifted by 2 cells.  A kernel clamped at the seam, or a wall
    there, breaks the symmetry."""
    a, b = _run(3.0), _run(1.0)
    pa, pb = a.couplers[0].positions, b.couplers[0].positions
    dz = pa[:, 2] - pa[:, 2].min()
    assert dz.max() > 1e-6                                   # the drive moved the sheet
    np.testing.assert_allclose(pb[:, 2], pa[:, 2], rtol=0, atol=1e-6 * dz.max())   # round-off, not the drive
    np.testing.assert_allclose(np.mod(pb[:, 1] + 2.0, 6.0), np.mod(pa[:, 1], 6.0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.roll(b.conc, 2, axis=2), a.conc, rtol=1e-10, atol=1e-12)


def test_a_sheet_wider_than_the_period_is_refused():
    cfg = load_scene("fig2b", STRIP + ["sheet.nodes=[6, 5]", 'sheet.patch=[{enzyme = "CAT", i = [1, 4], j = [0, 4]}]'])
    with pytest.raises(SetupError, match=r"5 nodes x spacing 1.5 dx = 7.5 dx is wider than the periodic y axis"):
        run(cfg, None, progress=False)


def test_a_sheet_spanning_the_period_is_closed_there():
    """4 node rows x 1.5 dx = the 6-cell period: the sheet's width is the period, 6 dx, not the 4.5 dx
    from its first row to its last, so the catalase on rows 0..3 covers the whole width.  The first
    step's catalase rate (the reactant still at C_init everywhere) is then
    2 faces x (4 of 6 columns of the 7.5 dx length) x 6 dx x dx^2 x r_m C / (K_M + C)."""
    from fullsim.chemistry import enzyme

    cfg = load_scene("fig2b", STRIP + ["scene.steps=1"])
    sim, _ = run(cfg, None, progress=False)
    C, r_m, K_M = 400.0, cfg["sheet"]["rates"]["CAT"], enzyme("CAT").K_M_si
    dx = cfg["domain"]["dx"]
    area = 2 * (4 / 6) * (5 * 1.5 * dx) * (6 * dx)
    got = sim.couplers[0].last_rates["CAT"]
    assert got == pytest.approx(area * r_m * C / (K_M + C), rel=1e-12)

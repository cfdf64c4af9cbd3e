"""The floor contact (spec.wall_r0_dx): a sheet resting within the kernel's reach of the no-slip floor is
glued to it; resting clear of it, the same sheet rises under a lift of a few of its weights."""
import numpy as np
import pytest

from fullsim.scene import load_scene, setup_run
from fullsim.sheet import kernel

# the lift scene (fig2b's sheet, no chemistry) on a small box: 8 x 8 nodes, 20 x the paper's dt, 20 min
SMALL = ["domain.shape=[24, 24, 16]", "sheet.nodes=[8, 8]", "scene.threads=1", "sheet.snapshots=[]",
         "domain.dt=3.34e-2", "sheet.initial_height_r0=1.0", "lift.weights=4.0"]
STEPS = 36000


def _lifted(wall_r0):
    sets = SMALL + ([f"sheet.wall_r0_dx={wall_r0}"] if wall_r0 is not None else [])
    sim, _ = setup_run(load_scene("lift", sets))
    cp = sim.couplers[0]
    sim.step(STEPS)
    centre, corners = cp.heights()
    return centre - cp.lat.r0_wall, np.asarray(corners) - cp.lat.r0_wall


def test_kernel_clear_of_the_floor_from_its_clearance():
    for z in (kernel.WALL_CLEAR_DX, 3.0):
        i0, w = kernel.weights_1d(z, 15)
        assert i0 >= 1 and w.sum() == pytest.approx(1.0)   # the cell next to the floor is not drawn on
    i0, w = kernel.weights_1d(1.3, 15)
    assert i0 == -1 and w[0] == 0.0                          # at the paper's r0: ghost dropped, floor cell used


def test_resolved_contact_rises_into_a_dome_under_a_lift():
    centre, corners = _lifted(3.0)
    assert centre > 1.0, centre                  # measured 1.67 dx
    assert np.all(np.abs(corners) < 0.05), corners   # the rim stays on the floor


def test_glued_contact_does_not_rise_under_the_same_lift():
    # the paper's r0 = 1.3 dx for the walls too: the kernel reaches the no-slip floor
    centre, corners = _lifted(None)
    assert centre < 0.05, centre                 # measured -0.07 dx: pressed in

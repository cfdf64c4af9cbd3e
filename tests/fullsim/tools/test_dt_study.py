"""dt_study --from: every run starts from a checkpoint's sheet and concentrations, fluid at rest."""
import json

import numpy as np
import pytest

from fullsim.scene import load_scene, setup_run
from fullsim.tools.dt_study import apply_seed, load_seed


def _sim(dt=3.34e-2):
    cfg = load_scene("fig1c", [f"domain.dt={dt!r}"])
    sim, _ = setup_run(cfg)
    return sim, sim.couplers[0]


def _write_run(tmp_path, positions, conc, dt):
    (tmp_path / "meta.json").write_text(json.dumps({"units": {"dt": dt}}))
    np.savez(tmp_path / "checkpoint.npz", conc=conc, time_step=np.array(1000),
             **{"coupler0.positions": positions})


def test_seed_puts_sheet_and_concentrations_and_rests_the_fluid(tmp_path):
    sim, cp = _sim()
    rng = np.random.default_rng(0)
    pos = cp.positions + rng.uniform(-0.2, 0.2, cp.positions.shape)
    conc = 13.9 - rng.uniform(0, 4, sim.conc.shape)
    _write_run(tmp_path, pos, conc, 1.67e-2)
    seed = load_seed(tmp_path)
    assert seed["dt"] == 1.67e-2 and seed["time_s"] == pytest.approx(16.7)
    sim.u[:] = 1e-3                       # whatever the fluid was doing is dropped
    apply_seed(sim, cp, seed)
    np.testing.assert_array_equal(cp.positions, pos)
    np.testing.assert_array_equal(sim.conc, conc)
    assert not sim.u.any() and np.all(sim.rho == 1.0)


def test_seed_of_another_sheet_is_refused(tmp_path):
    sim, cp = _sim()
    _write_run(tmp_path, np.zeros((60 * 8, 3)), sim.conc.copy(), 1.67e-2)
    with pytest.raises(ValueError, match="--from: checkpoint sheet has 480 nodes, scene has 256"):
        apply_seed(sim, cp, load_seed(tmp_path))

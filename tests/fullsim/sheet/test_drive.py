"""The drive at t = 0: the predicted molar rate of each source against the substrate a short run
actually loses (a mass balance), and the buoyancy flux from Table 1."""
import numpy as np
import pytest

from fullsim import chemistry
from fullsim.scene import load_scene, run
from fullsim.sheet import drive


def _lost_per_second(name, sets, steps=20):
    cfg = load_scene(name, [f"scene.steps={steps}", "sheet.snapshots=[]"] + sets)
    dx, dt = float(cfg["domain"]["dx"]), float(cfg["domain"]["dt"])
    sim, _ = run(cfg, None, progress=False)
    sub = {s["substrate"] for s in drive.sources(cfg)}
    (s,) = sub
    k = list(sim.species).index(chemistry.chemical(s).name)
    C0 = float(cfg["species"][[n for n in cfg["species"] if chemistry.chemical(n).name == s][0]]["C_init"])
    lost = (C0 * np.prod(cfg["domain"]["shape"]) - float(sim.conc[k].sum())) * dx ** 3
    return cfg, lost / (steps * dt)


@pytest.mark.parametrize("name, sets", [("fig2d", []), ("fig2b", []), ("fig2b", ["species.H2O2.C_init=500"])])
def test_predicted_rate_is_what_a_short_run_consumes(name, sets):
    cfg, measured = _lost_per_second(name, sets)
    predicted = sum(s["rate_mol_s"] for s in drive.sources(cfg))
    assert measured == pytest.approx(predicted, rel=2e-3)


def test_buoyancy_flux_of_the_urease_walls_by_hand():
    cfg = load_scene("fig2d")
    s = drive.summary(cfg)
    ur = chemistry.enzyme("UR")
    C = 55.6
    wall = 1.8e-6 * (40 * 15 * 1e-4 ** 2) * C / (ur.K_M_si + C)
    dbeta = chemistry.chemical("NH4HCO3").beta_si - chemistry.chemical("(NH2)2CO").beta_si
    assert s["buoyancy_flux_m3_s"] == pytest.approx(2 * wall * dbeta, rel=1e-12)
    assert s["buoyancy_flux_m3_s"] > 0                     # denser fluid at the walls


def test_only_working_sources_count():
    # fig2d under urea: the sheet's CAT and AP have no substrate, so only the two walls drive
    assert [x["where"] for x in drive.sources(load_scene("fig2d"))] == ["wall x_lo", "wall x_hi"]
    assert [x["enzyme"] for x in drive.sources(load_scene("fig2c"))] == ["AP"]

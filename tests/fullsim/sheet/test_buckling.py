import numpy as np
import pytest

from fullsim.scene import load_scene
from fullsim.sheet import buckling

NO_RODS = ["sheet.shear_bonds=false", "sheet.excess_density=0.0016"]   # a sheet the loads below leave flat


def test_unloaded_sheet_returns_flat_from_a_bump():
    """No load: every node back at the floor's rest height under its weight, where the Morse wall force
    2 eps om (1 - e) e = -W, e = exp(-om (d - r0)), and no bond strained."""
    cfg = load_scene("fig2b")
    r = buckling.equilibrium(cfg, 0.0, bump=3.0)
    _, lat, _, _ = buckling._sheet(cfg)
    e = 0.5 * (1.0 + np.sqrt(1.0 + 2.0 * lat.weight / (lat.epsilon * lat.omega)))
    d_rest = lat.r0_wall - np.log(e) / lat.omega     # the node-wall Morse r0 (sheet.wall_r0_dx)
    assert r["converged"] and r["label"] == "flat"
    assert np.abs(r["positions"][:, 2] - d_rest).max() < 1e-6
    assert max(abs(r["strain_min"]), abs(r["strain_mean"])) < 1e-6


def test_each_row_balances_the_load_on_its_outer_nodes():
    """Without diagonal rods the rows carry the x-load alone: the bond between nodes i and i+1 (outer
    side of the centre) pushes with kappa_s |strain| = the sum of k (x_m - x_c) over the nodes beyond it,
    k = s W / (L/2), in the relaxed positions (statics of a chain, independent of the minimiser)."""
    cfg = load_scene("fig2b", NO_RODS)
    s = 2.0
    r = buckling.equilibrium(cfg, s, bump=0.0)
    assert r["converged"]
    spec, lat, _, _ = buckling._sheet(cfg)
    n_i, n_j = spec.nodes
    P = r["positions"].reshape(n_i, n_j, 3)
    half = 0.5 * (n_i - 1) * lat.b0
    k = s * lat.weight / half
    xc = P[..., 0].mean()
    row = P[:, n_j // 2]                                   # one row along i
    for i in range(n_i // 2, n_i - 1):
        length = np.linalg.norm(row[i + 1] - row[i])
        push = lat.kappa_s * (1.0 - length / lat.b0)
        outer = k * (row[i + 1:, 0] - xc).sum()
        assert push == pytest.approx(outer, rel=1e-4)


def test_the_gradient_is_the_energy_s():
    """Central differences of E against the analytic gradient on a bumped, loaded, jittered sheet."""
    energy, x0, _, _ = buckling.problem(load_scene("fig2b"), 6.0, bump=3.0)
    x = x0 + 0.05 * np.random.default_rng(1).standard_normal(x0.size)
    _, g = energy(x)
    h = 1e-5
    for k in np.random.default_rng(2).choice(x.size, 24, replace=False):
        e = np.zeros_like(x)
        e[k] = h
        fd = (energy(x + e)[0] - energy(x - e)[0]) / (2 * h)
        assert fd == pytest.approx(g[k], rel=1e-5, abs=1e-7 * np.abs(g).max())


def test_a_heavy_load_buckles_the_sheet_off_the_floor():
    r = buckling.equilibrium(load_scene("fig2b"), 16.0)
    assert r["converged"] and r["label"] != "flat" and r["centre_h"] > 3.0


def test_cli_refuses_a_negative_load(capsys):
    with pytest.raises(SystemExit):
        buckling.main(["fig2b", "--load", "1,-2"])
    assert "--load" in capsys.readouterr().err

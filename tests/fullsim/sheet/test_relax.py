import numpy as np

from fullsim.sheet import network as nw
from fullsim.sheet.relax import relax, stable_step

KS, KB, EPS, OM, R0, B0 = 0.05, 0.02, 0.01, 2.0, 1.3, 1.5


def test_prebent_sheet_relaxes_monotonically_to_flat():
    net = nw.square_network(10, 10, B0)
    pos = nw.flat_positions(net, (5.0, 5.0, 8.0))
    x = pos[:, 0] - pos[:, 0].mean()
    pos[:, 2] += 0.02 * x ** 2                                  # pre-bent (parabolic) sheet
    box = (30.0, 30.0, 30.0)
    forces = nw.make_sheet_forces(net, KS, KB, EPS, OM, R0, box, 0.0)
    mu = 1.0
    dt = stable_step(mu, KS, KB, B0, EPS, OM)
    _, h = relax(pos, forces, mu, dt, 20000, every=50)
    e = h[:, 1]
    assert e[0] > 1e-3
    assert np.all(np.diff(e) <= 1e-15 * e[0]), "elastic energy must fall monotonically"
    assert e[-1] < 1e-3 * e[0]


def test_sheet_settles_near_r0_and_stays_flat():
    net = nw.square_network(8, 8, B0)
    box = (20.0, 20.0, 10.0)
    pos = nw.flat_positions(net, (4.75, 4.75, 1.2 * R0))       # initial height 1.2 r0
    weight = 1e-3
    forces = nw.make_sheet_forces(net, KS, KB, EPS, OM, R0, box, weight)
    mu = 1.0
    dt = stable_step(mu, KS, KB, B0, EPS, OM)
    final, _ = relax(pos, forces, mu, dt, 20000, every=1000)
    z = final[:, 2]
    # rest height from the node-wall Morse force balance 2 eps om (1 - e) e = -weight, e = exp(-om(d - r0))
    e = 0.5 * (1.0 + np.sqrt(1.0 + 2.0 * weight / (EPS * OM)))
    d_rest = R0 - np.log(e) / OM
    assert abs(d_rest - R0) < 0.05 * R0                        # "near r0"
    assert np.max(np.abs(z - d_rest)) < 1e-6                   # every node there: flat
    assert np.max(np.abs(final[:, :2] - pos[:, :2])) < 1e-9    # no lateral drift

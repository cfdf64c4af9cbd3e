"""The sheet's buoyancy models (spec.buoyancy): a solid sheet settles where the solution is as dense
as it is; a permeated one (eqn 3 as printed) feels only its excess over rho0 and sinks."""
import numpy as np

from fullsim.engine import Simulation, SpeciesSpec
from fullsim.sheet.coupler import SheetCoupler
from fullsim.sheet.spec import SheetSpec
from fullsim.units import Units

UNITS = Units(dx=1e-4, dt=1.67e-3)
NZ = 16
C_FLOOR = 100.0          # mol/m^3 at the floor, 0 at the lid: rho = rho0 (1 + beta C(z)), linear in z
BETA = 1e-4              # m^3/mol
EXCESS = 5.0             # kg/m^3: the solution is as dense as the sheet where 1000 beta C = 5, C = 50, z = 8


def _stratified(buoyancy):
    # D_lu = 0.05: fixed values at floor and lid hold the linear profile against the sheet's stirring
    sp = SpeciesSpec("S", 0.05, BETA, 0.0, 0.0, "central", {"z_lo": C_FLOOR, "z_hi": 0.0})
    sim = Simulation((14, 14, NZ), UNITS, tau=1.0, collision="trt", gravity_lu=UNITS.acceleration(9.81),
                     species=[sp], check_every=0, buoyancy_reference="plane_mean")
    sim.set_equilibrium()
    z = np.arange(NZ) + 0.5
    sim.conc[0] = C_FLOOR * (1.0 - z / NZ)
    # a stiff plate (100 x the paper's kappa_b): it settles flat instead of cupping in the drag
    spec = SheetSpec(nodes=(4, 4), excess_density=EXCESS, kappa_b=0.22e-16, initial_height_r0=11.0 / 1.3,
                     buoyancy=buoyancy)
    cp = SheetCoupler(spec, sim)
    sim.couplers.append(cp)
    return sim, cp


def test_solid_sheet_settles_where_the_solution_is_as_dense():
    sim, cp = _stratified("displaced")
    z_star = NZ * (1.0 - EXCESS / (1000.0 * BETA * C_FLOOR))    # 8 dx
    zs = []
    for _ in range(32):   # overdamped approach, e-folding ~ 5500 steps
        sim.step(1000)
        zs.append(cp.positions[:, 2].mean())
    assert abs(zs[-1] - z_star) < 0.02, zs
    assert 0.0 < zs[-2] - zs[-1] < 0.005, zs          # from above, nearly at rest
    assert np.ptp(cp.positions[:, 2]) < 0.01          # and flat


def test_permeated_sheet_sinks_through_the_stratification():
    sim, cp = _stratified("printed")
    sim.step(8000)
    # only its excess over rho0 counts: it sinks past the level of equal density (8 dx) to the floor
    # (rest height 1.3 dx; still draining the film under it)
    assert cp.positions[:, 2].max() < 2.0, cp.positions[:, 2]


def test_without_species_the_two_models_are_one():
    # the lift scene has no solute: displaced adds nothing, so its branch is the same in both models
    runs = {}
    for b in ("printed", "displaced"):
        sim = Simulation((14, 14, NZ), UNITS, tau=1.0, collision="trt", gravity_lu=UNITS.acceleration(9.81),
                         check_every=0)
        sim.set_equilibrium()
        cp = SheetCoupler(SheetSpec(nodes=(4, 4), excess_density=EXCESS, initial_height_r0=4.0, buoyancy=b), sim)
        sim.couplers.append(cp)
        sim.step(300)
        runs[b] = cp.positions.copy()
    assert runs["printed"][:, 2].mean() < 4.0 * 1.3 - 0.01          # it moved (sinking under its weight)
    np.testing.assert_array_equal(runs["printed"], runs["displaced"])

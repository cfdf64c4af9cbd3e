"""Advect the solutes as in an incompressible fluid: remove the C div(u) artefact.

The engine's ADR update is in flux form, dC/dt = -div(u C) + ..., with the face velocity
u_f = (u_l + u_r)/2 (zero on walls).  The lattice-Boltzmann fluid is weakly compressible:
a pressure p in lattice units is a density change 3 p, and wherever that density changes
(the hydrostatic pressure of the buoyancy force building up, the sheet's weight) div(u) != 0
and the flux form changes a uniform C by -C div(u) dt, i.e. C follows the lattice density.
The relative size of that artefact against the buoyancy-driving depletion dC is
~ 3 C g_lu beta H_lu, which grows as dt^2: for H2O2 at C = 55.6 mol/m^3 in the 17-cell box it
is 0.8 % at the paper's dt, 80 % at 10 x dt; for PNPP (14 x larger beta) it feeds back
through the buoyancy and blows up at 20 x dt.

The correction adds C div_h(u) to the source, div_h being exactly the discrete divergence
of the ADR's face velocities, so a uniform C stays uniform to round-off and the update becomes
the advective form dC/dt = -u.grad C + ...  Total moles then change by sum C div_h(u) per step
(sum div_h(u) = 0 in a closed box, so only the correlation of C with div(u) remains).
Applied by the [sheet] section when ``incompressible_advection = true`` (the paper's scenes).
"""
import numba
import numpy as np

from ..adr import div_h


def divergence_reference(u, periodic=(False, False, False)):
    """Discrete divergence of the face velocities (u_l + u_r)/2, walls 0 (numpy reference)."""
    div = np.zeros(u.shape[1:])
    for a in range(3):
        ua = u[a]
        if periodic[a]:
            uf = 0.5 * (ua + np.roll(ua, -1, axis=a))          # face a+1/2 of every cell
            div += uf - np.roll(uf, 1, axis=a)
        else:
            n = ua.shape[a]
            sl = [slice(None)] * 3
            hi = [slice(None)] * 3
            sl[a], hi[a] = slice(0, n - 1), slice(1, n)
            uf = 0.5 * (ua[tuple(sl)] + ua[tuple(hi)])          # interior faces
            pad = [(0, 0)] * 3
            pad[a] = (1, 1)
            uf = np.pad(uf, pad)                                # wall faces: 0
            lo_f = [slice(None)] * 3
            hi_f = [slice(None)] * 3
            lo_f[a], hi_f[a] = slice(0, n), slice(1, n + 1)
            div += uf[tuple(hi_f)] - uf[tuple(lo_f)]
    return div


@numba.njit(cache=True)
def _add_correction(conc, u, source, px, py, pz):
    ns, nx, ny, nz = conc.shape
    for x in range(nx):
        for y in range(ny):
            for z in range(nz):
                d = div_h(u, x, y, z, nx, ny, nz, px, py, pz)
                for k in range(ns):
                    source[k, x, y, z] += conc[k, x, y, z] * d


class IncompressibleAdvection:
    """Engine coupler: source += C div_h(u) for every species (see the module docstring)."""

    def apply(self, sim):
        # with species_every = k the correction belongs to the update, by k dt (k u)
        if sim.species_due():
            _add_correction(sim.conc, sim.species_velocity(), sim.source, *sim.periodic)

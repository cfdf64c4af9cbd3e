"""The jitted driver: `Simulation.step(n)` advances n coupled steps in one compiled call.

No Python runs between the steps: the wall reactions, the sheet coupler (node motion, elastic /
steric / gravity forces, spreading, node chemistry), the incompressible correction, the ADR of
every species, the buoyancy and the fluid kernel of every step are called from `advance`.  It does
exactly what `Simulation._one_step` does with the same couplers, in the same order and with the
same arithmetic, so both give bit-identical results (tests/fullsim/test_stepper.py); what changes:

* the sheet's kernel weights are computed once per node and step (kernel.node_weights) and used
  for the spreading, the node reactions and the next step's interpolation (same positions);
* the buoyancy, the external force, the incompressible correction and the ADR of all species are
  one pass over the cells (adr.species_pass), which also sums the planes of the new concentrations
  for the next step's plane-mean buoyancy; the sheet's force is spread into `body_force` after it
  (the order of _one_step: buoyancy, then the couplers), so `body_force` holds the total force;
* `source` is consumed by that pass: it is zero after a jitted step (on the Python path it holds
  the last step's source).

`Simulation.step` uses it whenever every coupler is of a kind it knows (sheet.SheetCoupler,
followed by at most one sheet.IncompressibleAdvection); any other coupler, or `sim.jitted = False`,
runs the Python step.  The step returns to Python at every multiple of `check_every` (the run-time
checks) and when a node leaves the box or is not finite (the same errors as the Python coupler).
"""
import hashlib
from pathlib import Path

import numpy as np
from numba import njit, types
from numba.core.caching import FunctionCache
from numba.extending import overload

from . import _d3q19_kernels as K
from . import adr, lbm
from .sheet import kernel, network, reactions

OK, NODE_NOT_FINITE, NODE_OUTSIDE = 0, 1, 2
CHECK_INSIDE_EVERY = 500     # the coupler's check_inside stride (time steps)
lbm.allow_kernel_vectorization()   # before anything here is compiled (the row loops of adr.species_pass)


def fluid_kernel(fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock):
    """Stub: the fused stream-collide kernel of the arrays' precision (resolved when compiled)."""


@overload(fluid_kernel, jit_options={"cache": True})
def _fluid_kernel(fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock):
    if fs.dtype == types.float32:
        return lambda fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock: K.fused_step_f32(
            fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock)
    return lambda fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock: K.fused_step_f64(
        fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock)


@njit(cache=True)
def _all_finite(pos):
    for p in range(pos.shape[0]):
        for q in range(3):
            if not np.isfinite(pos[p, q]):
                return False
    return True


@njit(cache=True)
def _inside(pos, nx, ny, nz, periodic):
    """kernel.check_inside without the message: False if a node is outside (0, n) along a non-periodic
    axis or not finite."""
    n = (nx, ny, nz)
    for p in range(pos.shape[0]):
        for q in range(3):
            v = pos[p, q]
            if not np.isfinite(v) or (not periodic[q] and not 0.0 < v < n[q]):
                return False
    return True


@njit(cache=True)
def advance(nsteps, t0,
            # fluid
            fs, fd, rho, u, F, wp, wm, nblock, ext, has_ext,
            # species
            C, Cn, src, D, scheme, kinds, cw, incompressible, px, py, pz,
            buoyancy, beta, C_ref, g, P, mean,
            # wall reactions
            wr_face, wr_sub, wr_prod, wr_yield, wr_nprod, wr_rmax, wr_KM, wr_first,
            # sheet (n = 0 nodes: no sheet)
            pos, started, mobility, node_forces, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0,
            r0w, weight, nbr_ref, nbr_keys, I0, W, fnode, es_node, eb_node, energies,
            r_nodes, r_ptr, r_species, r_nspec, r_coeffs, r_rmax, r_KM, area, to_conc, rates,
            offset, n_i, n_j, where, I0r, Wr, d_gV, d_beta, d_Cref, cnode,
            # a fixed force field added after the buoyancy (the [lift] table); has_field False: none
            field, has_field,
            # the species every `every` steps (D above is then every x D_lu): uk, the velocity x every, and
            # fbase, F's shape: the force of the last species pass, without the sheet's (both unused at every = 1)
            every, uk, fbase):
    """Advance nsteps steps from time step t0.  Returns (steps done, status, f parity, C parity): status
    OK or NODE_NOT_FINITE / NODE_OUTSIDE (the step it stopped in is not done); f parity 1 when the last
    step left the populations in fd, C parity 1 when the concentrations are in Cn (the caller swaps).

    nblock: the fluid kernel's parallel blocks of x-slabs (the thread count, read by the caller).
    I0, W must hold the kernel weights of pos on entry (they are kept current); P the plane row
    sums of C (adr.plane_row_sums) if buoyancy is the plane mean; src must be zero.

    every > 1 (domain.species_every): the wall and node reactions and the species pass run at the
    steps t with t % every == 0, by every x dt (every x the reactions' amounts, D = every x D_lu,
    the velocity every x u); the sheet moves every step.  F then holds the buoyancy (+ ext,
    + field) of the last pass at the start of every step: fbase keeps that base, F is reset to it
    before the sheet's force is spread (one contiguous copy a step, cheaper than saving and
    restoring the sheet's support cells), and F holds it again on return."""
    ns, nx, ny, nz = C.shape
    N = nx * ny * nz
    nn = pos.shape[0]
    rho1 = rho.reshape(N)
    u1 = u.reshape((3, N))
    F1 = F.reshape((3, N))
    parity = 0
    cparity = 0
    hold = every > 1 and ns > 0 and nn > 0   # the sheet's force is taken back out of F after each step
    if hold:
        copy_into(F, fbase)                  # F is the base on entry
    for i in range(nsteps):
        t = t0 + i
        species_now = ns > 0 and t % every == 0
        # 2. wall reactions (at the species updates, by every x dt)
        if species_now:
            for r in range(wr_face.shape[0]):
                adr.wall_reaction(C, src, wr_face[r], wr_sub[r], wr_prod[r, :wr_nprod[r]],
                                  wr_yield[r, :wr_nprod[r]], wr_rmax[r] * every, wr_KM[r], wr_first[r])
        # 1. + 3. without species: F = 0 + external force (with species: in adr.species_pass below)
        if ns == 0:
            F[:] = 0.0
            if has_ext:
                for q in range(3):
                    F[q] += ext[q]
        # 4. the sheet coupler (SheetCoupler.apply); its force is spread after the buoyancy below
        if nn > 0:
            if started[0]:
                kernel.interpolate_weighted(u, I0, W, fnode)        # u(n) at X^{n-1}
                for p in range(nn):
                    for q in range(3):
                        pos[p, q] += fnode[p, q]
                if mobility != 0.0:
                    for p in range(nn):
                        for q in range(3):
                            pos[p, q] += mobility * node_forces[p, q]
                if not _all_finite(pos):
                    if hold:
                        copy_into(fbase, F)
                    return i, NODE_NOT_FINITE, parity, cparity
            started[0] = True
            if t % CHECK_INSIDE_EVERY == 0 and not _inside(pos, nx, ny, nz, periodic):
                if hold:
                    copy_into(fbase, F)
                return i, NODE_OUTSIDE, parity, cparity
            kernel.node_weights(pos, nx, ny, nz, periodic, I0, W)
            network.sheet_forces(pos, bonds, rest, kappa_s, triplets, cbend, box, periodic, eps, omega, r0, r0w, weight,
                                 nbr_ref, nbr_keys, fnode, es_node, eb_node, energies)
            if d_gV != 0.0:   # the solid sheet's buoyancy (SheetCoupler.apply)
                kernel.interpolate_weighted(C, I0, W, cnode)
                network.add_displaced_buoyancy(fnode, cnode, d_beta, d_Cref, d_gV)
            if mobility != 0.0:
                node_forces[:] = fnode
            if r_ptr.shape[0] > 1 and species_now:
                if offset != 0.0:
                    network.face_points_into(pos, n_i, n_j, offset, box, where)
                    kernel.node_weights(where, nx, ny, nz, periodic, I0r, Wr)
                    Iu, Wu = I0r, Wr
                else:
                    Iu, Wu = I0, W
                for r in range(r_ptr.shape[0] - 1):
                    rates[r] = reactions.react_weighted(C, Iu, Wu, r_nodes[r_ptr[r]:r_ptr[r + 1]], r_species[r, 0],
                                                        r_species[r, :r_nspec[r]], r_coeffs[r, :r_nspec[r]], area,
                                                        r_rmax[r], r_KM[r], to_conc * every, src)
        # 1. + 3. + the incompressible correction + 5. ADR, one pass
        if species_now:
            if buoyancy == adr.BUOYANCY_PLANE_MEAN:
                adr.plane_means(P, ny, mean)
            ua = u
            if every > 1:
                scale_into(u, uk, every)
                ua = uk
            adr.species_pass(C, Cn, ua, src, D, scheme, kinds, cw, incompressible, px, py, pz,
                             buoyancy, beta, C_ref, g, mean, F, ext, has_ext, P)
            C, Cn = Cn, C
            cparity = 1 - cparity
        if has_field and (ns == 0 or species_now):
            for q in range(3):
                F[q] += field[q]
        if nn > 0:
            if hold:
                if species_now:
                    copy_into(F, fbase)
                else:
                    copy_into(fbase, F)
            kernel.spread_weighted(fnode, I0, W, F, nblock)       # the sheet's force
        # 6. fluid
        fluid_kernel(fs, fd, rho1, u1, F1, nx, ny, nz, wp, wm, px, py, pz, nblock)
        fs, fd = fd, fs
        parity = 1 - parity
    if hold:
        copy_into(fbase, F)
    return nsteps, OK, parity, cparity


@njit(cache=True)
def copy_into(a, b):
    """b[...] = a (same shape), one contiguous pass."""
    x = a.reshape(a.size)
    y = b.reshape(b.size)
    for i in range(x.size):
        y[i] = x[i]


@njit(cache=True)
def scale_into(u, uk, every):
    """uk = every x u (the species' velocity over `every` steps; numpy's u * every, elementwise)."""
    a = u.reshape(u.size)
    b = uk.reshape(uk.size)
    m = a.dtype.type(every)
    for i in range(a.size):
        b[i] = a[i] * m


class _DependentCache(FunctionCache):
    """Numba's cache, keyed also on the source of every module the driver calls into: Numba itself
    only watches the file of the cached function, so an edit of adr.py or of a sheet kernel would
    otherwise leave the driver running the old (compiled-in) code."""

    DEPENDENCIES = ("stepper.py", "adr.py", "_d3q19_kernels.py", "sheet/kernel.py", "sheet/network.py",
                    "sheet/reactions.py")

    def __init__(self, py_func):
        root = Path(__file__).parent
        h = hashlib.sha256()
        for name in self.DEPENDENCIES:
            h.update((root / name).read_bytes())
        self._deps = h.hexdigest()
        super().__init__(py_func)

    def _index_key(self, sig, codegen):
        return super()._index_key(sig, codegen) + (self._deps,)


advance._cache = _DependentCache(advance.py_func)


def no_sheet():
    """The sheet arguments of advance for a run without a sheet (0 nodes, no reactions)."""
    i2 = lambda m: np.zeros((0, m), np.int64)  # noqa: E731
    return (np.zeros((0, 3)), np.zeros(1, np.bool_), 0.0, np.zeros((0, 3)), i2(2), np.zeros(0), 0.0, i2(3), 0.0,
            np.ones(3), np.zeros(3, np.bool_), 0.0, 0.0, 0.0, 0.0, 0.0, *network.steric_list(0),
            np.zeros((0, 3, kernel.SUPPORT), np.int64),
            np.zeros((0, 3, kernel.SUPPORT)), np.zeros((0, 3)), np.zeros(0),
            np.zeros(0), np.zeros(3),
            np.zeros(0, np.int64), np.zeros(1, np.int64), i2(1), np.zeros(0, np.int64), np.zeros((0, 1)),
            np.zeros(0), np.zeros(0), 1.0, 1.0, np.zeros(0),
            0.0, 0, 0, np.zeros((0, 3)), np.zeros((0, 3, kernel.SUPPORT), np.int64), np.zeros((0, 3, kernel.SUPPORT)),
            0.0, np.zeros(0), np.zeros(0),
            np.zeros((0, 0)))

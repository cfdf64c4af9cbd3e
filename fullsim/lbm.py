"""D3Q19 lattice Boltzmann: BGK / TRT collision, Guo forcing, halfway bounce-back.

Storage: structure of arrays f[q, x, y, z] of deviations f_i - w_i, padded by one
ghost layer on every side (shape (19, nx+2, ny+2, nz+2)); cell (i, j, k) sits at
padded index (i+1, j+1, k+1) and has its centre at (i+0.5, j+0.5, k+0.5), so the
bounce-back walls lie at x = 0 and x = nx (same for y, z).

The stored populations are post-collision. One step = the fused kernel fills the
ghost entries each x-slab pulls (bounce-back and periodic links, the set build_links
lists), pulls, takes moments, collides and stores. The numpy reference
(`reference_step`) does the same on unpadded arrays with the plain textbook formulas.
"""
import functools

import numba
import numpy as np

from . import _d3q19_kernels as K
from ._cache import clear_stale
from .lattice import CS2, d3q19

MAGIC_TRT = 3.0 / 16.0
COLLISIONS = ("bgk", "trt")
PRECISIONS = {"double": np.float64, "single": np.float32}


def relaxation_rates(tau, collision="trt", magic=MAGIC_TRT):
    """(omega+, omega-): BGK has both 1/tau; TRT fixes Lambda = (tau+ - 1/2)(tau- - 1/2) = magic."""
    if collision not in COLLISIONS:
        raise ValueError(f"collision = {collision!r}; allowed {COLLISIONS}")
    wp = 1.0 / tau
    if collision == "bgk":
        return wp, wp
    if not magic > 0:
        raise ValueError(f"TRT magic parameter = {magic}; must be > 0")
    tau_m = magic / (tau - 0.5) + 0.5
    return wp, 1.0 / tau_m


# ---------------------------------------------------------------- geometry
def padded_shape(shape):
    return (19,) + tuple(n + 2 for n in shape)


def interior(fp):
    """View of the fluid cells of a padded population array."""
    return fp[:, 1:-1, 1:-1, 1:-1]


def build_links(shape, periodic=(False, False, False)):
    """Ghost-layer links: for each ghost cell g and population i whose pull source is g,
    the value to put there. Wall: f_opp(i) of the fluid cell g + c_i (halfway bounce-back).
    Periodic (all out-of-range axes periodic): f_i of the wrapped cell."""
    vs = d3q19()
    n = np.array(shape)
    P = n + 2
    flat = lambda idx: (idx[..., 0] * P[1] + idx[..., 1]) * P[2] + idx[..., 2]  # noqa: E731
    out = [[], [], [], []]
    grid = np.stack(np.meshgrid(*[np.arange(m) for m in shape], indexing="ij"), axis=-1).reshape(-1, 3)
    per = np.array(periodic, dtype=bool)
    for i in range(1, vs.q):
        src = grid - vs.c[i]  # pull source of each fluid cell, unpadded coords
        outside = (src < 0) | (src >= n)
        sel = outside.any(axis=1)
        cells, s, o = grid[sel], src[sel], outside[sel]
        wall = (o & ~per).any(axis=1)
        dst_p = flat(s + 1)
        # bounce-back
        out[0].append(np.full(wall.sum(), i))
        out[1].append(dst_p[wall])
        out[2].append(np.full(wall.sum(), vs.opp[i]))
        out[3].append(flat(cells[wall] + 1))
        # periodic wrap
        pw = ~wall
        out[0].append(np.full(pw.sum(), i))
        out[1].append(dst_p[pw])
        out[2].append(np.full(pw.sum(), i))
        out[3].append(flat(np.mod(s[pw], n) + 1))
    links = [np.concatenate(a) for a in out]
    order = np.lexsort((links[1], links[0]))  # by population, then address: contiguous sweeps
    return tuple(a[order].astype(np.int64) for a in links)


# ---------------------------------------------------------------- numba step
LLVM_VECTORIZE_OPTIONS = ("-vectorize-memory-check-threshold=4096", "-runtime-memory-check-threshold=4096")


@functools.cache
def allow_kernel_vectorization():
    """The fused kernel reads 19 + 3 rows and writes 19 + 4; vectorising its cell loop needs more runtime
    alias checks than LLVM's default limit (8), so it stays scalar (measured: 3-5x slower). Raising the
    limit only allows more checks, it never changes results. Process-wide LLVM option, set once, before
    the kernel is first compiled (the kernel file's Numba cache then holds the vectorised code)."""
    import llvmlite.binding as llvm

    for opt in LLVM_VECTORIZE_OPTIONS:
        llvm.set_option("", opt)
    return True


def make_fused_step(shape, precision="double", periodic=(False, False, False)):
    """Factory: returns step(fs, fd, rho, u, F, wp, wm) for padded fs/fd, unpadded rho (nx,ny,nz),
    u and F (3,nx,ny,nz). The kernel writes the ghost entries of fs it pulls (bounce-back or periodic
    wrap), then fd receives the new post-collision state."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision = {precision!r}; allowed {tuple(PRECISIONS)}")
    dtype = PRECISIONS[precision]
    clear_stale()        # before anything jitted is loaded from the cache
    allow_kernel_vectorization()
    kernel = K.fused_step_f64 if dtype == np.float64 else K.fused_step_f32
    nx, ny, nz = shape
    px, py, pz = (bool(p) for p in periodic)
    NP = int(np.prod(np.array(shape) + 2))
    N = nx * ny * nz

    def step(fs, fd, rho, u, F, wp, wm):
        kernel(fs.reshape(19, NP), fd.reshape(19, NP), rho.reshape(N), u.reshape(3, N), F.reshape(3, N),
               nx, ny, nz, dtype(wp), dtype(wm), px, py, pz, numba.get_num_threads())

    step.dtype = dtype
    step.periodic = (px, py, pz)
    return step


# ---------------------------------------------------------------- numpy reference
def equilibrium(rho, u):
    """Second-order equilibrium minus the weights, f_i^eq - w_i, for rho (..), u (3, ..)."""
    vs = d3q19()
    cu = np.einsum("qd,d...->q...", vs.c.astype(float), u)
    usq = (u * u).sum(axis=0)
    w = vs.w.reshape((-1,) + (1,) * rho.ndim)
    return w * ((rho - 1.0) + rho * (cu / CS2 + 0.5 * cu**2 / CS2**2 - 0.5 * usq / CS2))


def guo_source(u, F):
    """Guo et al. (2002) forcing term S_i = w_i [ (c_i - u)/cs^2 + (c_i.u) c_i/cs^4 ] . F."""
    vs = d3q19()
    c = vs.c.astype(float)
    cu = np.einsum("qd,d...->q...", c, u)
    cF = np.einsum("qd,d...->q...", c, F)
    uF = (u * F).sum(axis=0)
    w = vs.w.reshape((-1,) + (1,) * uF.ndim)
    return w * ((cF - uF) / CS2 + cu * cF / CS2**2)


def reference_stream(fpost, periodic=(False, False, False)):
    """Pull streaming with halfway bounce-back: f_i(x) = f*_i(x - c_i), or f*_opp(i)(x) at a wall."""
    vs = d3q19()
    shape = fpost.shape[1:]
    coords = np.meshgrid(*[np.arange(n) for n in shape], indexing="ij")
    out = np.empty_like(fpost)
    for i in range(vs.q):
        ci = vs.c[i]
        out[i] = np.roll(fpost[i], shift=tuple(ci), axis=(0, 1, 2))
        wall = np.zeros(shape, dtype=bool)
        for a in range(3):
            if ci[a] != 0 and not periodic[a]:
                s = coords[a] - ci[a]
                wall |= (s < 0) | (s >= shape[a])
        out[i][wall] = fpost[vs.opp[i]][wall]
    return out


def reference_collide(f, F, wp, wm):
    """TRT collision with Guo forcing (BGK when wp == wm) on unpadded deviations f - w."""
    vs = d3q19()
    c = vs.c.astype(float)
    drho = f.sum(axis=0)
    rho = 1.0 + drho
    u = (np.einsum("qd,q...->d...", c, f) + 0.5 * F) / rho
    feq = equilibrium(rho, u)
    S = guo_source(u, F)
    opp = vs.opp
    fp, fm = 0.5 * (f + f[opp]), 0.5 * (f - f[opp])
    ep, em = 0.5 * (feq + feq[opp]), 0.5 * (feq - feq[opp])
    sp, sm = 0.5 * (S + S[opp]), 0.5 * (S - S[opp])
    fout = f - wp * (fp - ep) - wm * (fm - em) + (1 - 0.5 * wp) * sp + (1 - 0.5 * wm) * sm
    return fout, rho, u


def reference_step(fpost, F, wp, wm, periodic=(False, False, False)):
    """One step on unpadded post-collision deviations; returns (new post-collision f, rho, u)."""
    return reference_collide(reference_stream(fpost, periodic), F, wp, wm)

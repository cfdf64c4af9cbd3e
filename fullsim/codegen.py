"""Generate the fused D3Q19 stream-collide kernels from the velocity set.

The kernel source is written out as a Python module (`_d3q19_kernels.py`) so
Numba can cache it; `tests/fullsim/test_codegen.py` checks the committed file
is what this generator produces. Regenerate with `python -m fullsim.codegen`.

Populations are stored as deviations from the rest weights, f_i - w_i, which
keeps single precision accurate at the small velocities of the paper
(u ~ 1e-4 in lattice units).
"""
from pathlib import Path

from .lattice import d3q19

TARGET = Path(__file__).with_name("_d3q19_kernels.py")
DTYPES = {"f64": "float64", "f32": "float32"}


def _num(v):
    return repr(float(v))


def _dot(c, names):
    terms = []
    for ci, n in zip(c, names):
        if ci == 1:
            terms.append(f"+ {n}")
        elif ci == -1:
            terms.append(f"- {n}")
    s = " ".join(terms).lstrip("+ ").strip()
    return s if s else "0"


def _kernel(sfx):
    vs = d3q19()
    c, w, opp = vs.c, vs.w, vs.opp
    shell_name = {round(1 / 3, 12): "W0", round(1 / 18, 12): "W1", round(1 / 36, 12): "W2"}
    L = []
    a = L.append
    a("@njit(parallel=True, fastmath=_FM, cache=True)")
    a(f"def fused_step_{sfx}(fs, fd, rho, u, F, nx, ny, nz, wp, wm, px, py, pz, nblock):")
    a('    """Pull-stream from fs (post-collision, padded), collide with Guo forcing, store in fd.')
    a("")
    a("    Writes rho and the half-force-corrected velocity u of the streamed state.")
    a("    wp, wm: TRT rates omega+ and omega- (BGK: wp == wm); px, py, pz: the periodic axes; nblock:")
    a("    the blocks of slabs run in parallel (the thread count; read by the caller, since a kernel that")
    a("    calls numba.get_num_threads cannot be cached).")
    a("")
    a("    Before its cells, each x-slab writes the ghost entries they pull (halo: bounce-back or")
    a("    periodic wrap); every ghost entry is pulled by one fluid cell, so the slabs run in parallel.")
    a("    The cell loop runs over one x-slab at a time as a single contiguous run of the padded")
    a("    array (every y row with its two z ghost cells): on the paper's boxes (nz = 15) a loop over")
    a("    one z row is too short to vectorise well.  The force comes in and rho, u go out through")
    a("    slab-sized temporaries in the padded layout, allocated once per thread's block of slabs;")
    a('    the z ghost cells are computed too and their results multiplied by zero."""')
    a("    sy = nz + 2")
    a("    sx = (ny + 2) * (nz + 2)")
    a("    nsl = ny * sy")
    a(f"    ap = ONE_{sfx} - HALF_{sfx} * wp")
    a(f"    am = ONE_{sfx} - HALF_{sfx} * wm")
    a(f"    live = np.zeros(nsl, np.{DTYPES[sfx]})   # 1 on fluid cells, 0 on the z ghosts of the slab")
    a("    for y in range(ny):")
    a("        for z in range(nz):")
    a(f"            live[y * sy + z + 1] = ONE_{sfx}")
    a("    nblock = max(1, min(nx, nblock))")
    a("    for blk in prange(nblock):")
    a(f"        Ft = np.zeros((3, nsl), np.{DTYPES[sfx]})   # its z ghost entries stay 0")
    a(f"        rt = np.empty(nsl, np.{DTYPES[sfx]})")
    a(f"        ut = np.empty((3, nsl), np.{DTYPES[sfx]})")
    a("        for x in range(blk * nx // nblock, (blk + 1) * nx // nblock):")
    a("            halo(fs, x, nx, ny, nz, px, py, pz)")
    a("            for y in range(ny):")
    a("                for z in range(nz):")
    a("                    c = (x * ny + y) * nz + z")
    a("                    k = y * sy + z + 1")
    a("                    Ft[0, k] = F[0, c]")
    a("                    Ft[1, k] = F[1, c]")
    a("                    Ft[2, k] = F[2, c]")
    a("            pb = (x + 1) * sx + sy")
    a("            for k in range(nsl):")
    a("                # unsigned indices: no negative-index wraparound test, so LLVM sees affine addresses")
    a("                uc = uint64(k)")
    a("                up = uint64(pb + k)")
    a("                p = pb + k")
    a("                m = live[uc]")
    for i in range(vs.q):
        parts = (_dot([c[i][0]], ["sx"]), _dot([c[i][1]], ["sy"]), _dot([c[i][2]], ["1"]))
        off = " ".join(t for t in parts if t != "0")
        # pull from p - c_i
        if off:
            off = off.replace("+ ", "+").replace("- ", "-")
            parts = []
            for tok in off.split():
                sign = tok[0] if tok[0] in "+-" else "+"
                name = tok.lstrip("+-")
                parts.append(("-" if sign == "+" else "+") + " " + name)
            idx = "p " + " ".join(parts)
        else:
            idx = "p"
        a(f"                f{i} = fs[{i}, uint64({idx})]")
    a("                drho = " + " + ".join(f"f{i}" for i in range(vs.q)))
    names = [f"f{i}" for i in range(vs.q)]
    for d, comp in enumerate("xyz"):
        terms = [(("+ " if c[i][d] > 0 else "- ") + names[i]) for i in range(vs.q) if c[i][d] != 0]
        a(f"                m{comp} = " + " ".join(terms).lstrip("+ "))
    a("                Fx = Ft[0, uc]")
    a("                Fy = Ft[1, uc]")
    a("                Fz = Ft[2, uc]")
    a(f"                r = ONE_{sfx} + drho")
    a(f"                ir = ONE_{sfx} / r")
    a(f"                ux = (mx + HALF_{sfx} * Fx) * ir")
    a(f"                uy = (my + HALF_{sfx} * Fy) * ir")
    a(f"                uz = (mz + HALF_{sfx} * Fz) * ir")
    a("                rt[uc] = r")
    a("                ut[0, uc] = ux")
    a("                ut[1, uc] = uy")
    a("                ut[2, uc] = uz")
    a("                usq = ux * ux + uy * uy + uz * uz")
    a("                uF = ux * Fx + uy * Fy + uz * Fz")
    a(f"                eq0 = W0_{sfx} * (drho - C1_5_{sfx} * r * usq)")
    a(f"                fd[0, up] = (f0 - wp * (f0 - eq0) - ap * C3_{sfx} * W0_{sfx} * uF) * m")
    done = {0}
    for i in range(1, vs.q):
        if i in done:
            continue
        j = int(opp[i])
        done.update({i, j})
        W = shell_name[round(float(w[i]), 12)] + "_" + sfx
        cu = _dot(c[i], ["ux", "uy", "uz"])
        cF = _dot(c[i], ["Fx", "Fy", "Fz"])
        a(f"                cu = {cu}")
        a(f"                cF = {cF}")
        a(f"                gp = wp * (HALF_{sfx} * (f{i} + f{j}) - {W} * (drho + r * (C4_5_{sfx} * cu * cu"
          f" - C1_5_{sfx} * usq))) - ap * {W} * (C9_{sfx} * cu * cF - C3_{sfx} * uF)")
        a(f"                gm = wm * (HALF_{sfx} * (f{i} - f{j}) - {W} * C3_{sfx} * r * cu)"
          f" - am * {W} * C3_{sfx} * cF")
        a(f"                fd[{i}, up] = (f{i} - gp - gm) * m")
        a(f"                fd[{j}, up] = (f{j} - gp + gm) * m")
    a("            for y in range(ny):")
    a("                for z in range(nz):")
    a("                    c = (x * ny + y) * nz + z")
    a("                    k = y * sy + z + 1")
    a("                    rho[c] = rt[k]")
    a("                    u[0, c] = ut[0, k]")
    a("                    u[1, c] = ut[1, k]")
    a("                    u[2, c] = ut[2, k]")
    return "\n".join(L)


def generate():
    vs = d3q19()
    head = [
        '"""GENERATED by fullsim/codegen.py from the D3Q19 velocity set -- do not edit.',
        "",
        "Call through fullsim.lbm.make_fused_step, which lets LLVM vectorise the cell loop",
        '(lbm.allow_kernel_vectorization) before the first compilation."""',
        "import numpy as np",
        "from numba import njit, prange, uint64",
        "",
        '_FM = {"nsz", "arcp", "contract", "reassoc"}  # no nnan/ninf: NaN checks must keep working',
        f"Q = {vs.q}",
        f"C = {vs.c.tolist()!r}",
        f"W = {vs.w.tolist()!r}",
        f"OPP = {vs.opp.tolist()!r}",
    ]
    for sfx, dt in DTYPES.items():
        for name, val in (("ONE", 1.0), ("HALF", 0.5), ("C1_5", 1.5), ("C3", 3.0), ("C4_5", 4.5), ("C9", 9.0),
                          ("W0", 1 / 3), ("W1", 1 / 18), ("W2", 1 / 36)):
            head.append(f"{name}_{sfx} = np.{dt}({_num(val)})")
    body = [_kernel(s) for s in DTYPES]
    tail = [
        "",
        "CX = " + repr(tuple(int(v) for v in vs.c[:, 0])),
        "CY = " + repr(tuple(int(v) for v in vs.c[:, 1])),
        "CZ = " + repr(tuple(int(v) for v in vs.c[:, 2])),
        "OPPT = " + repr(tuple(int(v) for v in vs.opp)),
        "",
        "",
        "@njit(cache=True)",
        "def halo(fs, x, nx, ny, nz, px, py, pz):",
        '    """The ghost entries that the fluid cells of slab x pull: population i of cell r pulls from',
        "    r - c_i; where that is outside the box it is the bounce-back value f_opp(i)(r) (a wall on any",
        "    axis it leaves the box by) or f_i of the wrapped cell (periodic on all of them).  A slab's",
        "    cells pull from ghosts only through the faces y, z = 0, n - 1 of the slab (all of it at",
        "    x = 0 and nx - 1), so these runs write every ghost entry the slab pulls; an entry on an edge",
        "    is written by both runs with the same value.  Each ghost entry is pulled by exactly one",
        "    cell, so slabs written in parallel never touch an entry another slab pulls (the same set as",
        '    lbm.build_links, tests/fullsim/test_lbm.py)."""',
        "    sy = nz + 2",
        "    sx = (ny + 2) * sy",
        "    if not (px or py or pz):",
        "        _halo_walls(fs, x, nx, ny, nz, sx, sy)",
        "        return",
        "    for i in range(1, 19):",
        "        cx, cy, cz = CX[i], CY[i], CZ[i]",
        "        if (cx == 1 and x == 0) or (cx == -1 and x == nx - 1):",
        "            for y in range(ny):",
        "                for z in range(nz):",
        "                    _ghost(fs, i, x, y, z, nx, ny, nz, px, py, pz, sx, sy)",
        "            continue",
        "        if cy != 0:",
        "            y = 0 if cy == 1 else ny - 1",
        "            for z in range(nz):",
        "                _ghost(fs, i, x, y, z, nx, ny, nz, px, py, pz, sx, sy)",
        "        if cz != 0:",
        "            z = 0 if cz == 1 else nz - 1",
        "            for y in range(ny):",
        "                _ghost(fs, i, x, y, z, nx, ny, nz, px, py, pz, sx, sy)",
        "",
        "",
        "@njit(cache=True)",
        "def _halo_walls(fs, x, nx, ny, nz, sx, sy):",
        '    """halo in a box with walls on every side: every ghost entry is the bounce-back value, copied',
        '    in runs along z (the faces y = 0, ny - 1 and the planes x = 0, nx - 1) or along y (z = 0, nz - 1)."""',
        "    for i in range(1, 19):",
        "        o = OPPT[i]",
        "        off = CX[i] * sx + CY[i] * sy + CZ[i]",
        "        r0 = (x + 1) * sx + sy + 1                     # cell (x, 0, 0)",
        "        if (CX[i] == 1 and x == 0) or (CX[i] == -1 and x == nx - 1):",
        "            for y in range(ny):",
        "                r = r0 + y * sy",
        "                for z in range(nz):",
        "                    fs[i, uint64(r + z - off)] = fs[o, uint64(r + z)]",
        "            continue",
        "        if CY[i] != 0:",
        "            r = r0 + (0 if CY[i] == 1 else ny - 1) * sy",
        "            for z in range(nz):",
        "                fs[i, uint64(r + z - off)] = fs[o, uint64(r + z)]",
        "        if CZ[i] != 0:",
        "            r = r0 + (0 if CZ[i] == 1 else nz - 1)",
        "            for y in range(ny):",
        "                fs[i, uint64(r + y * sy - off)] = fs[o, uint64(r + y * sy)]",
        "",
        "",
        '@njit(cache=True, inline="always")',
        "def _ghost(fs, i, x, y, z, nx, ny, nz, px, py, pz, sx, sy):",
        '    """The pull source of population i of fluid cell (x, y, z), if it is a ghost entry."""',
        "    r = (x + 1) * sx + (y + 1) * sy + z + 1",
        "    g = r - CX[i] * sx - CY[i] * sy - CZ[i]",
        "    gx, gy, gz = x - CX[i], y - CY[i], z - CZ[i]",
        "    ox, oy, oz = not 0 <= gx < nx, not 0 <= gy < ny, not 0 <= gz < nz",
        "    if not (ox or oy or oz):",
        "        return",
        "    if (ox and not px) or (oy and not py) or (oz and not pz):",
        "        fs[i, g] = fs[OPPT[i], r]",
        "    else:",
        "        fs[i, g] = fs[i, ((gx % nx) + 1) * sx + ((gy % ny) + 1) * sy + (gz % nz) + 1]",
        "",
    ]
    return "\n".join(head) + "\n\n\n" + "\n\n\n".join(body) + "\n\n" + "\n".join(tail)


def main():
    TARGET.write_text(generate())
    print(f"wrote {TARGET}")


if __name__ == "__main__":
    main()

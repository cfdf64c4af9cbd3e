"""python -m fullsim bench [--out DIR] [--quick] [--lbmpy]
python -m fullsim.tools.bench [--out DIR] [--quick] [--lbmpy] [--shapes 40x40x15,100x15x15,...]

MLUPS of the fluid step the engine runs (ghost-layer fill + fused stream-collide with
Guo forcing, writing rho and u), for the paper's boxes 40 x 40 x 15 and 100 x 15 x 15 and the
earlier scenes' 42 x 42 x 17 (128^3 with --shapes), double and single, 1 and 2 threads (and the 1 -> 2
thread scaling), next to the memory roofline measured in the same run: a Numba stream copy
over the same working set (the two population arrays), bandwidth = 2 x bytes / time,
roofline = bandwidth / bytes moved per cell update, with
bytes per cell = (19 read + 19 written populations + 3 force + 4 rho, u) x itemsize.
Median of several timed runs after a warm-up; Numba compile time reported apart.
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange

from .. import lbm

SHAPES = [(40, 40, 15), (100, 15, 15), (42, 42, 17)]
PRECISIONS = ["double", "single"]
THREADS = [1, 2]
VALUES_PER_CELL = 2 * 19 + 3 + 4


@njit(parallel=True, cache=True)
def stream_copy(src, dst):
    for i in prange(src.size):
        dst[i] = src[i]


def _median_time(fn, reps, inner):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        ts.append((time.perf_counter() - t) / inner)
    return float(np.median(ts))


def bench_case(shape, precision, threads, reps=9):
    numba.set_num_threads(threads)
    dtype = lbm.PRECISIONS[precision]
    fs = np.zeros(lbm.padded_shape(shape), dtype)
    fd = np.zeros_like(fs)
    rho = np.ones(shape, dtype)
    u = np.zeros((3,) + shape, dtype)
    F = np.full((3,) + shape, 1e-6, dtype)
    step = lbm.make_fused_step(shape, precision)
    wp, wm = lbm.relaxation_rates(0.8, "trt")
    t0 = time.perf_counter()
    step(fs, fd, rho, u, F, wp, wm)
    compile_s = time.perf_counter() - t0
    ncell = int(np.prod(shape))
    inner = max(2, int(3e6 // ncell))
    state = [fs, fd]

    def one():
        step(state[0], state[1], rho, u, F, wp, wm)
        state.reverse()

    fa, fb = fs.reshape(-1), fd.reshape(-1)
    stream_copy(fa, fb)
    inner_copy = max(1, int(2e8 // fs.nbytes))
    tk, tc = [], []
    for _ in range(reps):  # interleaved, so the kernel and the copy see the same machine load
        tk.append(_median_time(one, 1, inner))
        tc.append(_median_time(lambda: stream_copy(fa, fb), 1, inner_copy))
    t = float(np.median(tk))
    bw = 2.0 * fs.nbytes / float(np.median(tc))
    mlups = ncell / t / 1e6
    roof = bw / (VALUES_PER_CELL * np.dtype(dtype).itemsize) / 1e6
    rec = {"nx": shape[0], "ny": shape[1], "nz": shape[2], "precision": precision, "threads": threads,
           "mlups": mlups, "roofline_mlups": roof, "ratio": mlups / roof}
    extra = {"best_mlups": ncell / min(tk) / 1e6, "best_bandwidth_GBs": 2.0 * fs.nbytes / min(tc) / 1e9,
             "bandwidth_GBs": bw / 1e9, "bytes_per_cell": VALUES_PER_CELL * np.dtype(dtype).itemsize,
             "first_call_s": compile_s, "steps_per_timing": inner, "repeats": reps}
    return rec, extra


LBMPY_SCRIPT = r"""
import json, sys, time
import numpy as np
import pystencils as ps
from lbmpy import LBMConfig, LBMOptimisation, LBStencil, Stencil, Method, ForceModel, create_lb_function
shape = tuple(json.loads(sys.argv[1])); dtype = {"double": np.float64, "single": np.float32}[sys.argv[2]]
P = tuple(n + 2 for n in shape)
w = np.array([1/3] + [1/18]*6 + [1/36]*12, dtype)
A = np.empty((19,) + P, dtype); A[:] = w[:, None, None, None]; B = A.copy()
R = np.zeros(P, dtype); U = np.zeros((3,) + P, dtype); F = np.full((3,) + P, 1e-6, dtype)
mk = lambda n, a: ps.Field.create_from_numpy_array(n, a.transpose(1, 2, 3, 0), index_dimensions=1)
src, dst, vel, frc = mk("src", A), mk("dst", B), mk("u", U), mk("F", F)
rho = ps.Field.create_from_numpy_array("rho", R)
method = {"bgk": Method.SRT, "trt": Method.TRT}[sys.argv[3]]
rr = [1/0.8] if method == Method.SRT else [1/0.8, 1/(3/16/(0.8-0.5)+0.5)]
cfg = LBMConfig(stencil=LBStencil(Stencil.D3Q19), method=method, relaxation_rates=rr, compressible=True,
                force_model=ForceModel.GUO, force=frc.center_vector, output={"density": rho, "velocity": vel})
opt = LBMOptimisation(symbolic_field=src, symbolic_temporary_field=dst, cse_global=True, cse_pdfs=True)
vec = sys.argv[5] != "scalar"
target = {"avx512": ps.Target.X86_AVX512, "avx": ps.Target.X86_AVX, "scalar": ps.Target.CPU}[sys.argv[5]]
kc = ps.CreateKernelConfig(target=target); kc.cpu.openmp.enable = True
if vec:  # explicit SIMD of pystencils (the z rows are contiguous: inner stride one)
    kc.cpu.vectorize.enable = True
    kc.cpu.vectorize.assume_inner_stride_one = True
t0 = time.perf_counter(); kern = create_lb_function(lbm_config=cfg, lbm_optimisation=opt, config=kc)
compile_s = time.perf_counter() - t0
kw = dict(src=A.transpose(1, 2, 3, 0), dst=B.transpose(1, 2, 3, 0), u=U.transpose(1, 2, 3, 0),
          F=F.transpose(1, 2, 3, 0), rho=R)
kern(**kw)
n = int(np.prod(shape)); inner = max(2, int(3e6 // n)); ts = []
U[:] = 0.0; R[:] = 0.0
for _ in range(5):
    t = time.perf_counter()
    for _ in range(inner):
        kern(**kw); kw["src"], kw["dst"] = kw["dst"], kw["src"]
    ts.append((time.perf_counter() - t) / inner)
written = bool(np.abs(U).max() > 0 and np.abs(R).max() > 0)  # did the kernel store rho and u as asked?
print(json.dumps({"mlups": n / float(np.median(ts)) / 1e6, "compile_s": compile_s, "outputs_written": written}))
"""


FULLSIM_SCRIPT = r"""
import json, sys
import numba
from fullsim.tools import bench
numba.set_num_threads(int(sys.argv[3]))
rec, extra = bench.bench_case(tuple(json.loads(sys.argv[1])), sys.argv[2], int(sys.argv[3]), reps=5)
print(json.dumps({"mlups": rec["mlups"]}))
"""


def simd_target() -> str:
    """The widest x86 SIMD instruction set of this CPU that pystencils can target: 'avx512' (AVX-512F),
    'avx' (AVX2) or 'scalar', from LLVM's host feature list (what Numba compiles for)."""
    import llvmlite.binding as ll
    features = ll.get_host_cpu_features()
    if features.get("avx512f"):
        return "avx512"
    return "avx" if features.get("avx2") else "scalar"


def _failure(stderr: str) -> str:
    """The lines of a failed subprocess's stderr that say what failed (compiler errors, the exception), not
    only its last line (a compiler's caret line says nothing)."""
    lines = [s.strip() for s in stderr.strip().splitlines() if s.strip()]
    said = [s for s in lines if "error" in s.lower()]
    return "; ".join((said or lines)[-3:])[:2000] if lines else "no output"


def _subprocess_json(script, args, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    r = subprocess.run([sys.executable, "-c", script, *args], env=env, capture_output=True, text=True, timeout=900)
    if r.returncode:
        raise RuntimeError(f"subprocess {' '.join(args)} failed (exit {r.returncode}): {_failure(r.stderr)}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def bench_lbmpy(shape, precision, threads, collision="trt", simd=False, rounds=3):
    """An lbmpy-generated D3Q19 kernel (same forcing, asked for the same rho, u outputs, bulk kernel without
    boundary handling) and our step, each in its own subprocess (two OpenMP pools in one process slowed
    lbmpy down several times), alternated `rounds` times so both see the same load; medians."""
    lb, ours, info = [], [], {}
    for _ in range(rounds):
        r = _subprocess_json(LBMPY_SCRIPT, [json.dumps(list(shape)), precision, collision, str(threads),
                                            simd_target() if simd else "scalar"], threads)
        lb.append(r["mlups"])
        info = r
        args = [json.dumps(list(shape)), precision, str(threads)]
        ours.append(_subprocess_json(FULLSIM_SCRIPT, args, threads)["mlups"])
    return {"mlups": float(np.median(lb)), "fullsim_mlups": float(np.median(ours)), "compile_s": info["compile_s"],
            "outputs_written": info["outputs_written"]}


def markdown_table(details, load):
    rows = ["| box | precision | threads | kernel | MLUPS | copy GB/s | roofline MLUPS | ratio |",
            "|---|---|---|---|---|---|---|---|"]
    for r in details:
        if "error" in r:
            rows.append(f"| | | | lbmpy | failed: {r['error']} | | | |")
            continue
        bw = f"{r['bandwidth_GBs']:.1f}" if "bandwidth_GBs" in r else "(same run)"
        extra = (f" (ours alternated: {r['fullsim_mlups_same_process']:.1f}; rho, u written: "
                 f"{r['lbmpy_outputs_written']})") if r["kernel"] == "lbmpy" else ""
        rows.append(f"| {r['nx']}x{r['ny']}x{r['nz']} | {r['precision']} | {r['threads']} | {r['kernel']} | "
                    f"{r['mlups']:.1f}{extra} | {bw} | {r['roofline_mlups']:.1f} | {r['ratio']:.2f} |")
    rows.append(f"\nload average (1 min) before / after the run: {load[0]:.2f} / {load[1]:.2f} "
                f"on {os.cpu_count()} cores")
    return "\n".join(rows)


def scaling_table(details):
    """MLUPS with 2 threads / with 1 thread, per box, precision and kernel."""
    rows = ["| box | precision | kernel | 1 thread MLUPS | 2 threads MLUPS | 2 / 1 |", "|---|---|---|---|---|---|"]
    by = {}
    for r in details:
        if "error" not in r:
            by[(r["nx"], r["ny"], r["nz"], r["precision"], r["kernel"], r["threads"])] = r["mlups"]
    for (nx, ny, nz, prec, kern, th), m1 in by.items():
        m2 = by.get((nx, ny, nz, prec, kern, 2))
        if th == 1 and m2 is not None:
            rows.append(f"| {nx}x{ny}x{nz} | {prec} | {kern} | {m1:.1f} | {m2:.1f} | {m2 / m1:.2f} |")
    return "\n".join(rows)


def main(out=None, quick=False, with_lbmpy=False, shapes=None):
    shapes = [(12, 10, 8)] if quick else (shapes or SHAPES)
    reps = 3 if quick else 9
    records, details = [], []
    load0 = os.getloadavg()
    print(f"{'nx x ny x nz':>14} {'prec':>6} {'thr':>3} {'MLUPS':>8} {'BW GB/s':>8} {'roof':>8} {'ratio':>6}")
    for shape in shapes:
        for prec in PRECISIONS:
            for th in THREADS:
                rec, extra = bench_case(shape, prec, th, reps)
                records.append(rec)
                details.append(dict(rec, **extra, kernel="fullsim"))
                print(f"{'x'.join(map(str, shape)):>14} {prec:>6} {th:>3} {rec['mlups']:8.1f} "
                      f"{extra['bandwidth_GBs']:8.1f} {rec['roofline_mlups']:8.1f} {rec['ratio']:6.2f}")
                if with_lbmpy and prec == "double":
                    try:
                        lb = bench_lbmpy(shape, prec, th)
                        details.append(dict(rec, kernel="lbmpy", mlups=lb["mlups"],
                                            ratio=lb["mlups"] / rec["roofline_mlups"], first_call_s=lb["compile_s"],
                                            fullsim_mlups_same_process=lb["fullsim_mlups"],
                                            lbmpy_outputs_written=lb["outputs_written"]))
                        print(f"{'lbmpy TRT':>14} {prec:>6} {th:>3} {lb['mlups']:8.1f} {'':>8} "
                              f"{rec['roofline_mlups']:8.1f} {lb['mlups'] / rec['roofline_mlups']:6.2f}"
                              f"   (fullsim alternated with it: {lb['fullsim_mlups']:.1f} MLUPS;"
                              f" lbmpy wrote rho, u: {lb['outputs_written']})")
                    except Exception as e:  # optional comparison: report and go on
                        print(f"lbmpy comparison failed: {e}")
                        details.append({"kernel": "lbmpy", "error": str(e)})
    load1 = os.getloadavg()
    print(f"load average (1 min) before/after: {load0[0]:.2f} / {load1[0]:.2f} on {os.cpu_count()} cores")
    table = markdown_table(details, (load0[0], load1[0])) + "\n\n" + scaling_table(details)
    print(scaling_table(details))
    if out:
        p = Path(out)
        p.mkdir(parents=True, exist_ok=True)
        (p / "bench.md").write_text(table + "\n")
        (p / "bench.json").write_text(json.dumps(records, indent=1))
        (p / "bench_details.json").write_text(json.dumps({"records": details, "loadavg_before": load0,
                                                          "loadavg_after": load1, "cpu_count": os.cpu_count()},
                                                         indent=1))
    return 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.bench")
    ap.add_argument("--out")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--lbmpy", action="store_true")
    ap.add_argument("--shapes", help="comma-separated boxes, e.g. 40x40x15,100x15x15,42x42x17,128x128x128")
    a = ap.parse_args()
    shp = [tuple(int(v) for v in t.split("x")) for t in a.shapes.split(",")] if a.shapes else None
    raise SystemExit(main(a.out, quick=a.quick, with_lbmpy=a.lbmpy, shapes=shp))

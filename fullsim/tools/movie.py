"""A movie of a sheet run: the sheet in 3D coloured by Gaussian curvature, one frame per snapshot.

python -m fullsim.tools.movie RUN --out FILE.mp4 [--fps N]     (H.264)
python -m fullsim.tools.movie RUN --out FILE.gif [--fps N]     (GIF)

Frames: every sheet snapshot of RUN (snapshot_*.npz, the final one included), sorted by
simulated time, each titled with that time.  The axes and the colour scale are the same in
every frame: the box holds the sheet at all times (x, y centred on the sheet's mean over
the run, z from the floor), and the colour is K / max|K| with max|K| over the whole run
(edge nodes show their inner neighbour, as fullsim.sheet.plots.sheet_png).  Lengths in mm
when RUN says its dx (meta.json or the checkpoint's configuration), else in dx.

H.264 through imageio-ffmpeg's own ffmpeg binary (no system ffmpeg), yuv420p, 640 x 480;
GIF through imageio's Pillow plugin.
"""
import argparse
from pathlib import Path

import numpy as np

from ..export import SNAPSHOT_PREFIX
from ..sheet.plots import face_curvature, node_curvature

SIZE_IN, DPI = (8.0, 6.0), 80          # 640 x 480 pixels: a multiple of H.264's 16-pixel blocks


def load_snapshots(run_dir):
    """The sheet snapshots of RUN, one per time step, sorted by time."""
    by_step = {}
    for p in sorted(Path(run_dir).glob(f"{SNAPSHOT_PREFIX}*.npz")):
        with np.load(p) as z:
            step = int(z["time_step"])
            if step not in by_step:            # snapshot_final repeats a timed snapshot
                by_step[step] = {"time_s": float(z["time_s"]), "time_step": step, "file": p.name,
                                 "positions": z["positions"], "gaussian_curvature": z["gaussian_curvature"]}
    return [by_step[k] for k in sorted(by_step)]


def _run_geometry(run_dir, n_nodes):
    """(nodes, dx or None): from the run's configuration, else a square sheet in lattice units."""
    from ..export import run_info
    from ..units import SetupError
    try:
        info = run_info(run_dir)
        if info.nodes is not None:
            return info.nodes, info.units.dx
    except SetupError:
        pass
    n = int(round(np.sqrt(n_nodes)))
    if n * n != n_nodes:
        raise SystemExit(f"error: {run_dir} says nothing of its sheet (no meta.json) and {n_nodes} nodes "
                         "are not a square sheet")
    return (n, n), None


def _interior_kmax(K, nodes):
    """max|K| with the edge nodes showing their inner neighbour (as face_curvature); 0 for a flat sheet."""
    return float(np.abs(node_curvature(K, nodes)).max())


def frame_limits(snaps, nodes):
    """Axis limits (lattice units) holding the sheet in every snapshot, and max|K| over the run."""
    P = np.stack([s["positions"] for s in snaps])          # (frames, nodes, 3)
    cx, cy = P[..., 0].mean(), P[..., 1].mean()
    half = 0.5 * max(max(np.ptp(p[:, 0]) for p in P), max(np.ptp(p[:, 1]) for p in P))
    half = max(half, np.abs(P[..., 0] - cx).max(), np.abs(P[..., 1] - cy).max())
    zmax = max(half, P[..., 2].max())
    kmax = max(_interior_kmax(s["gaussian_curvature"], nodes) for s in snaps)
    return {"x": (cx - half, cx + half), "y": (cy - half, cy + half), "z": (0.0, zmax)}, kmax


def render_frames(snaps, nodes, dx=None):
    """RGB frames (uint8, 480 x 640 x 3), one per snapshot, with fixed axes and colour scale."""
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    lim, kmax = frame_limits(snaps, nodes)
    kmax = kmax if kmax > 0 else 1.0          # a sheet flat in every frame: all white
    scale, unit = (dx * 1e3, "mm") if dx else (1.0, "dx")
    kscale, kunit = ((dx * 1e3) ** -2, "mm$^{-2}$") if dx else (1.0, "dx$^{-2}$")
    n_i, n_j = nodes
    norm = colors.Normalize(-1.0, 1.0)
    fig = plt.figure(figsize=SIZE_IN, dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cm.coolwarm), ax=ax, shrink=0.6, pad=0.1,
                 label=f"K / max|K|   (max|K| = {kmax * kscale:.3g} {kunit} over the run)")
    frames = []
    for s in snaps:
        ax.clear()
        p = s["positions"] * scale
        X, Y, Z = (p[:, q].reshape(n_i, n_j) for q in range(3))
        Kf, _ = face_curvature(s["gaussian_curvature"], nodes, scale=kmax)
        ax.plot_surface(X, Y, Z, facecolors=cm.coolwarm(norm(np.clip(Kf, -1, 1))), rstride=1,
                        cstride=1, linewidth=0.2, edgecolor="k", shade=False)
        ax.set_xlim(*(v * scale for v in lim["x"]))
        ax.set_ylim(*(v * scale for v in lim["y"]))
        ax.set_zlim(*(v * scale for v in lim["z"]))
        ax.set_xlabel(f"x ({unit})")
        ax.set_ylabel(f"y ({unit})")
        ax.set_zlabel(f"z ({unit})")
        ax.set_title(f"t = {s['time_s'] / 60.0:.2f} min", fontsize=12)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    return frames


def write_movie(frames, out, fps):
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".gif":
        import imageio.v3 as iio
        iio.imwrite(out, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
        return out
    import imageio_ffmpeg
    h, w = frames[0].shape[:2]
    gen = imageio_ffmpeg.write_frames(str(out), (w, h), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                      pix_fmt_out="yuv420p", macro_block_size=16)
    gen.send(None)
    for f in frames:
        gen.send(np.ascontiguousarray(f))
    gen.close()
    return out


def make_movie(run_dir, out, fps=4.0):
    """Render and write the movie of RUN; returns the number of frames."""
    snaps = load_snapshots(run_dir)
    if not snaps:
        raise SystemExit(f"error: {run_dir}: no {SNAPSHOT_PREFIX}*.npz")
    nodes, dx = _run_geometry(run_dir, len(snaps[0]["positions"]))
    write_movie(render_frames(snaps, nodes, dx), out, fps)
    return len(snaps)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.movie", description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", metavar="RUN", help="run directory with snapshot_*.npz")
    ap.add_argument("--out", required=True, help="FILE.mp4 (H.264) or FILE.gif")
    ap.add_argument("--fps", type=float, default=4.0, help="frames per second (default 4)")
    a = ap.parse_args(argv)
    if Path(a.out).suffix.lower() not in (".mp4", ".gif"):
        ap.error(f"--out {a.out}: write FILE.mp4 or FILE.gif")
    if not (np.isfinite(a.fps) and a.fps > 0):
        ap.error(f"--fps {a.fps}: must be > 0")
    n = make_movie(a.run_dir, a.out, a.fps)
    print(f"wrote {a.out}: {n} frames at {a.fps:g} fps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""A movie of a sheet run: the panels of fullsim.sheet.draw, one frame per snapshot.

python -m fullsim.tools.movie RUN --out FILE.mp4 [--fps N]     (H.264)
python -m fullsim.tools.movie RUN --out FILE.gif [--fps N]     (GIF)

Frames: every sheet snapshot of RUN (snapshot_*.npz, the final one included), sorted by
simulated time, each titled with that time.  The axes and the colour scales are the same in
every frame.  When RUN says its configuration (meta.json or the checkpoint's), each frame is
the sheet in its chamber's box with, where the run wrote the mid-planes (``[sheet]
snapshot_fields = "sections"``), the flow as arrows on the back walls over the reactant, on
one concentration range for the run; lengths in mm.  Otherwise the axes hold the sheet at all
times (x, y centred on its mean over the run, z from the floor), in dx.  The sheet's colour is
K over fullsim.sheet.draw.curvature_scale of all the frames (edge nodes show their inner
neighbour).

H.264 through imageio-ffmpeg's own ffmpeg binary (no system ffmpeg), yuv420p, 640 x 480;
GIF through imageio's Pillow plugin.
"""
import argparse
from pathlib import Path

import numpy as np

from ..export import SNAPSHOT_PREFIX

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
    """(nodes, dx or None, box cells or None): from the run's configuration, else a square sheet in
    lattice units."""
    from ..export import run_info
    from ..units import SetupError
    try:
        info = run_info(run_dir)
        if info.nodes is not None:
            return info.nodes, info.units.dx, info.shape
    except SetupError:
        pass
    n = int(round(np.sqrt(n_nodes)))
    if n * n != n_nodes:
        raise SystemExit(f"error: {run_dir} says nothing of its sheet (no meta.json) and {n_nodes} nodes "
                         "are not a square sheet")
    return (n, n), None, None


def frame_limits(snaps):
    """Axis limits (lattice units) holding the sheet in every snapshot."""
    P = np.stack([s["positions"] for s in snaps])          # (frames, nodes, 3)
    cx, cy = P[..., 0].mean(), P[..., 1].mean()
    half = 0.5 * max(max(np.ptp(p[:, 0]) for p in P), max(np.ptp(p[:, 1]) for p in P))
    half = max(half, np.abs(P[..., 0] - cx).max(), np.abs(P[..., 1] - cy).max())
    zmax = max(half, P[..., 2].max())
    return {"x": (cx - half, cx + half), "y": (cy - half, cy + half), "z": (0.0, zmax)}


def _conc_range(sections):
    """One colour range (mol/m^3) of the reactant over every frame's mid-planes, or None."""
    from ..sheet.draw import reactant
    lo, hi = np.inf, -np.inf
    for sec in sections:
        k = reactant(sec["species"]) if sec is not None and "species" in sec else None
        if k is not None:
            lo = min(lo, float(sec["y_mid_conc"][k].min()), float(sec["x_mid_conc"][k].min()))
            hi = max(hi, float(sec["y_mid_conc"][k].max()), float(sec["x_mid_conc"][k].max()))
    return (lo, hi) if lo <= hi else None


def render_frames(snaps, nodes, dx=None, box=None, sections=None):
    """RGB frames (uint8, 480 x 640 x 3), one per snapshot, with fixed axes and colour scales.
    box: the chamber (cells) to draw the sheet in, with dx; sections: per snapshot, its mid-planes
    (fullsim.sheet.draw.load_sections) or None."""
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    from ..sheet import draw

    snaps = [dict(s, nodes=nodes) for s in snaps]
    kscale = draw.curvature_scale(snaps)
    sections = sections if sections is not None else [None] * len(snaps)
    vlim = _conc_range(sections)
    dx_mm, unit = (dx * 1e3, "mm") if dx else (1.0, "dx")
    kunit = "mm$^{-2}$" if dx else "dx$^{-2}$"
    in_box = box is not None and dx is not None
    lim = None if in_box else {k: tuple(v * dx_mm for v in r) for k, r in frame_limits(snaps).items()}
    fig = plt.figure(figsize=SIZE_IN, dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    fig.colorbar(cm.ScalarMappable(norm=colors.Normalize(-1.0, 1.0), cmap=cm.coolwarm), ax=ax, shrink=0.5,
                 pad=0.1, label=f"K / {kscale / dx_mm ** 2:.3g} {kunit} (one scale for the run)")
    conc_bar = None
    frames = []
    for s, sec in zip(snaps, sections):
        ax.clear()
        if in_box:
            _, flow, stretch = draw.draw_panel(ax, s, dx_mm, kscale, box, sections=sec, vlim=vlim)
        else:
            flow, stretch = None, 1.0
            draw.draw_sheet(ax, s, dx_mm, kscale, limits=lim)
            for a, k in ((ax.set_xlabel, "x"), (ax.set_ylabel, "y"), (ax.set_zlabel, "z")):
                a(f"{k} ({unit})")
        if flow is not None and flow["mappable"] is not None and conc_bar is None:
            conc_bar = fig.colorbar(flow["mappable"], ax=ax, shrink=0.5, pad=0.02, location="left",
                                    label=f"{flow['species']} (mol/m$^3$) on the mid-planes")
        speed = f", flow max {flow['speed_um_s']:.2g} um/s" if flow is not None else ""
        speed += f", y and z {stretch:g} x" if stretch != 1.0 else ""
        ax.set_title(f"t = {s['time_s'] / 60.0:.2f} min{speed}", fontsize=12)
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


def run_frames(run_dir):
    """(frames, how many of them show the flow) of RUN's snapshots, in the run's own geometry and
    with its mid-planes where it wrote them; ([], 0) without snapshots."""
    from ..sheet.draw import load_sections

    snaps = load_snapshots(run_dir) if Path(run_dir).is_dir() else []
    if not snaps:
        return [], 0
    nodes, dx, box = _run_geometry(run_dir, len(snaps[0]["positions"]))
    sections = [load_sections(Path(run_dir) / s["file"]) for s in snaps]
    return render_frames(snaps, nodes, dx, box, sections), sum(s is not None for s in sections)


def make_movie(run_dir, out, fps=4.0):
    """Render and write the movie of RUN; returns the number of frames."""
    frames, _ = run_frames(run_dir)
    if not frames:
        raise SystemExit(f"error: {run_dir}: no {SNAPSHOT_PREFIX}*.npz")
    write_movie(frames, out, fps)
    return len(frames)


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

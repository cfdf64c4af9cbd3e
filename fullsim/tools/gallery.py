"""Side-by-side pictures and a shape table of several sheet runs (docs/results/log.md shows them).

    python -m fullsim.tools.gallery out/fig1c out/fig1d out/fig2b ... --out DIR

For each run directory (written by ``python -m fullsim run``) it reads meta.json and the last
snapshot, and writes DIR/gallery.png (each sheet in its chamber's box, coloured by K on one scale
for all the panels, with the flow and the reactant where the run wrote its mid-planes: the
panels of fullsim.sheet.draw, titled with the scene, simulated time and the wall time the run
took, over every --resume), DIR/profiles.png (heights
along the middle row, the middle column and the diagonal: the side view that tells a dome from a
bowl from a roll) and DIR/shapes.md (a Markdown table of the numbers below).

Shape numbers: the label of fullsim.sheet.shape (the paper's word for the shape), then, all in dx:
centre height, mean corner height, mean edge-midpoint height (x edges and y edges apart), the
sheet's height range and in-plane spans; the mean curvature at the centre and the Gaussian
curvature at the centre (1/dx^2).
"""
import argparse
import json
from pathlib import Path

import numpy as np

from ..sheet import shape


def snapshot_path(d, at_minutes=None):
    """DIR/snapshot_final.npz, or the snapshot nearest to at_minutes."""
    if at_minutes is None:
        return d / "snapshot_final.npz"
    snaps = sorted(d.glob("snapshot_*min.npz"))
    if not snaps:
        raise FileNotFoundError(f"{d}: no snapshot_*min.npz")
    return min(snaps, key=lambda q: abs(float(q.name[len("snapshot_"):-len("min.npz")]) - at_minutes))


def load_run(run_dir, at_minutes=None):
    d = Path(run_dir)
    meta = json.loads((d / "meta.json").read_text())
    snap_path = snapshot_path(d, at_minutes)
    with np.load(snap_path) as z:
        snap = {k: z[k] for k in z.files}
    n_i, n_j = meta["config"]["sheet"]["nodes"]
    return {"dir": d, "scene": meta.get("scene"), "meta": meta, "snap": snap, "snap_path": snap_path,
            "nodes": (int(n_i), int(n_j))}


def shape_numbers(run):
    n_i, n_j = run["nodes"]
    s = run["snap"]
    P = s["positions"].reshape(n_i, n_j, 3)
    Z = P[..., 2]
    ci, cj = (n_i - 1) / 2.0, (n_j - 1) / 2.0
    # centre of an even grid: mean of the four middle nodes
    i0, i1 = int(np.floor(ci)), int(np.ceil(ci))
    j0, j1 = int(np.floor(cj)), int(np.ceil(cj))
    centre = float(Z[i0:i1 + 1, j0:j1 + 1].mean())
    corners = float(np.mean([Z[0, 0], Z[-1, 0], Z[0, -1], Z[-1, -1]]))
    x_edges = float(np.mean([Z[0, j0:j1 + 1].mean(), Z[-1, j0:j1 + 1].mean()]))   # edges i = 0, n-1
    y_edges = float(np.mean([Z[i0:i1 + 1, 0].mean(), Z[i0:i1 + 1, -1].mean()]))   # edges j = 0, n-1
    H = s["mean_curvature"].reshape(n_i, n_j) if "mean_curvature" in s else np.full((n_i, n_j), np.nan)
    K = s["gaussian_curvature"].reshape(n_i, n_j)
    sheet = run["meta"]["config"]["sheet"]
    label = shape.label(P.reshape(-1, 3), (n_i, n_j), r0=shape.rest_height(sheet),
                        b0=float(sheet.get("spacing_dx", shape.B0_DEFAULT)))
    t = run["meta"]["timing"]
    wall = t.get("wall_total_s", t.get("build_s", 0) + t.get("first_step_s", 0) + t.get("run_s", 0))
    return {"scene": run["scene"], "label": label, "time_min": float(s["time_s"]) / 60.0,
            "steps": int(s["time_step"]),
            "dt_s": float(run["meta"]["config"]["domain"]["dt"]), "wall_min": wall / 60.0,
            "centre": centre, "corners": corners, "x_edges": x_edges, "y_edges": y_edges,
            "z_range": float(np.ptp(Z)), "span_x": float(np.ptp(P[..., 0])), "span_y": float(np.ptp(P[..., 1])),
            "H_centre": float(H[i0:i1 + 1, j0:j1 + 1].mean()), "K_centre": float(K[i0:i1 + 1, j0:j1 + 1].mean())}


COLUMNS = [("scene", "scene", "{}"), ("label", "shape", "{}"), ("time_min", "simulated (min)", "{:.0f}"),
           ("steps", "steps", "{}"),
           ("dt_s", "dt (s)", "{:.3g}"), ("wall_min", "wall (min)", "{:.1f}"), ("centre", "centre", "{:.2f}"),
           ("corners", "corners", "{:.2f}"), ("x_edges", "mid-edges i=0,n", "{:.2f}"),
           ("y_edges", "mid-edges j=0,n", "{:.2f}"), ("z_range", "height range", "{:.2f}"),
           ("span_x", "span x", "{:.2f}"), ("span_y", "span y", "{:.2f}"), ("H_centre", "H centre", "{:.3g}"),
           ("K_centre", "K centre", "{:.3g}")]


def markdown_table(rows):
    head = "| " + " | ".join(c[1] for c in COLUMNS) + " |"
    sep = "|" + "---|" * len(COLUMNS)
    body = ["| " + " | ".join(f.format(r[k]) for k, _, f in COLUMNS) + " |" for r in rows]
    return "\n".join([head, sep] + body) + "\n"


def _draw_snap(run):
    s = run["snap"]
    return {"positions": s["positions"], "gaussian_curvature": s["gaussian_curvature"], "nodes": run["nodes"],
            "time_s": float(s["time_s"])}


def gallery_png(runs, rows, path, dpi=90):
    """The runs side by side, each in its chamber's box (fullsim.sheet.draw.draw_panel), on one K
    scale, with the flow and the reactant where the run wrote the mid-planes."""
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    from ..sheet import draw

    n = len(runs)
    snaps = [_draw_snap(r) for r in runs]
    kscale = draw.curvature_scale(snaps)
    fig = plt.figure(figsize=(3.6 * n, 3.8))
    axes, m = [], None
    for q, (run, row, snap) in enumerate(zip(runs, rows, snaps)):
        cfg = run["meta"]["config"]
        dx_mm = float(cfg["domain"]["dx"]) * 1e3
        ax = fig.add_subplot(1, n, q + 1, projection="3d")
        axes.append(ax)
        m, flow, stretch = draw.draw_panel(ax, snap, dx_mm, kscale, tuple(int(v) for v in cfg["domain"]["shape"]),
                                           sections=draw.load_sections(run["snap_path"]))
        speed = f", flow max {flow['speed_um_s']:.2g} um/s" if flow is not None else ""
        speed += f", y and z {stretch:g} x" if stretch != 1.0 else ""
        ax.set_title(f"{row['scene']}: {row['time_min']:.0f} min, {row['label']}\nwall {row['wall_min']:.0f} min"
                     f"{speed}", fontsize=8)
    fig.colorbar(m, ax=axes, shrink=0.5, location="bottom", aspect=40,
                 label=f"K / {kscale:.3g} dx$^{{-2}}$, one scale for the panels")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def profiles_png(runs, rows, path, dpi=90):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharey=True)
    for run, row in zip(runs, rows):
        n_i, n_j = run["nodes"]
        Z = run["snap"]["positions"][:, 2].reshape(n_i, n_j)
        s = np.linspace(0.0, 1.0, n_i)
        axes[0].plot(s, 0.5 * (Z[:, n_j // 2 - 1] + Z[:, n_j // 2]), label=row["scene"])
        axes[1].plot(np.linspace(0.0, 1.0, n_j), 0.5 * (Z[n_i // 2 - 1, :] + Z[n_i // 2, :]))
        axes[2].plot(s, np.diagonal(Z) if n_i == n_j else np.full(n_i, np.nan))
    square = all(run["nodes"][0] == run["nodes"][1] for run in runs)
    diagonal = "diagonal" if square else "diagonal (square sheets only)"
    for ax, name in zip(axes, ("along i (middle j)", "along j (middle i)", diagonal)):
        ax.set_xlabel(f"node position {name}")
    axes[0].set_ylabel("height / dx")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.gallery", description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="run directories (each with meta.json and snapshot_final.npz)")
    ap.add_argument("--out", required=True, help="directory for gallery.png, profiles.png, shapes.md")
    ap.add_argument("--at", type=float, default=None, metavar="MINUTES",
                    help="use each run's snapshot nearest to this simulated time instead of the final one "
                         "(the wall time shown is still the whole run's)")
    a = ap.parse_args(argv)
    if a.at is not None and a.at < 0:
        ap.error(f"--at = {a.at}; must be >= 0 simulated minutes")
    runs = []
    for d in a.runs:
        try:
            runs.append(load_run(d, a.at))
        except (OSError, KeyError) as e:
            ap.error(f"{d}: not a finished sheet run ({e})")
    rows = [shape_numbers(r) for r in runs]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    gallery_png(runs, rows, out / "gallery.png")
    profiles_png(runs, rows, out / "profiles.png")
    (out / "shapes.md").write_text(markdown_table(rows))
    print(markdown_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

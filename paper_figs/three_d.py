"""The 3D side of the paper's figures, drawn only from committed results (never made up).

* Figs 1-4: each panel is a 3D scene at its caption time, read from
  ``RESULTS/<scene>/snapshot_<MMMMM.MM>min.npz`` (what ``python -m fullsim run SCENE --out
  RESULTS/<scene>`` writes at the scene's ``[sheet] snapshots`` minutes; the caption time is
  the last of them).  Each panel is fullsim.sheet.draw's: the sheet in its chamber's box, in true
  proportions, coloured by K (fullsim.sheet.diagnostics) over one scale for the whole figure
  (curvature_scale, stated on the colour bar), and, where the run wrote the mid-planes beside the
  snapshot (``[sheet] snapshot_fields = "sections"``), the flow as arrows on the back walls over
  the reactant in colour, with the largest speed stated; Fig 1 (e, f) are the K maps over the
  node indices on that scale; Fig 4's strips have a side view (x-z) beside each, with one stated
  z exaggeration (z_exaggeration).
* Figs 6, 8 (right column): the 3D profiles of the validation pairs, from
  ``RESULTS/validation/profiles_<pair>.npz``.  ``python -m validation compare`` writes only
  numbers (comparison.json / .md), a PNG and these profiles (validation.profiles) at the paper's
  dt into its --out; ``--rerun-3d validation`` runs only validation.compare.compare_pair at the
  paper's dt and keeps its curves in that file.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from fullsim.checkpoint import unfinished
from validation.profiles import load_profiles, save_profiles

__all__ = ["FIGS_3D", "PAIRS_3D", "snapshot_name", "find_snapshot", "missing_snapshots", "load_snapshot",
           "figure_3d", "profiles_path", "load_profiles", "save_profiles", "scene_command",
           "run_all", "rerun_3d", "make_hint", "make_movies"]

# figure -> (panel, scene, caption time in min): the captions of Figs 1-4
FIGS_3D = {
    "fig1": (("c", "fig1c", 390.0), ("d", "fig1d", 320.0)),
    "fig2": (("b", "fig2b", 390.0), ("c", "fig2c", 390.0), ("d", "fig2d", 390.0)),
    "fig3": (("b", "fig3b", 490.0), ("c", "fig3c", 420.0), ("d", "fig3d", 236.0)),
    "fig4": (("b", "fig4b", 530.0), ("c", "fig4c", 530.0), ("d", "fig4d", 530.0)),
}
PAIRS_3D = ("fig6", "fig8")       # validation.compare.PAIRS drawn in the right column
TIME_TOL_MIN = 0.5                # a snapshot this close to the caption time stands for it


def snapshot_name(minutes: float) -> str:
    """The file name fullsim.sheet.section gives a snapshot at `minutes` of simulated time."""
    return f"snapshot_{minutes:08.2f}min.npz"


def make_hint(scene: str, results: Path) -> str:
    return (f"make it with `python -m paper_figs --rerun-3d {scene}` "
            f"or `python -m fullsim run {scene} --out {results / scene}`")


def find_snapshot(results: Path, scene: str, minutes: float) -> Path | None:
    """The snapshot of `scene` at `minutes` (its fullsim name, or any snapshot_*min.npz or
    snapshot_final.npz within TIME_TOL_MIN of it), or None."""
    d = Path(results) / scene
    exact = d / snapshot_name(minutes)
    if exact.exists():
        return exact
    for p in sorted(d.glob("snapshot_*min.npz")):
        try:
            t = float(p.name[len("snapshot_"):-len("min.npz")])
        except ValueError:
            continue
        if abs(t - minutes) <= TIME_TOL_MIN:
            return p
    final = d / "snapshot_final.npz"
    if final.exists():
        with np.load(final) as z:
            if abs(float(z["time_s"]) / 60.0 - minutes) <= TIME_TOL_MIN:
                return final
    return None


def missing_snapshots(results: Path, fig: str) -> list[tuple[str, Path]]:
    """(scene, expected path) for each panel of `fig` that has no snapshot."""
    return [(scene, Path(results) / scene / snapshot_name(m))
            for _, scene, m in FIGS_3D[fig] if find_snapshot(results, scene, m) is None]


def _scene_config(results: Path, scene: str) -> dict:
    """The configuration the committed run used (its meta.json), else the built-in scene."""
    meta = Path(results) / scene / "meta.json"
    if meta.exists():
        cfg = json.loads(meta.read_text()).get("config")
        if cfg:
            return cfg
    from fullsim.scene import load_scene
    return load_scene(scene)


def load_snapshot(path: Path, cfg: dict) -> dict:
    """Positions (dx), Gaussian curvature per node, time and the node grid of one snapshot."""
    from fullsim.sheet.diagnostics import gaussian_curvature

    with np.load(path) as z:
        snap = {k: z[k] for k in z.files}
    nodes = tuple(int(n) for n in snap.get("nodes", cfg["sheet"]["nodes"]))
    pos = np.asarray(snap["positions"], float)
    if pos.shape != (nodes[0] * nodes[1], 3):
        raise ValueError(f"{path}: positions have shape {pos.shape}; the scene's sheet has "
                         f"{nodes[0]} x {nodes[1]} nodes")
    K = snap.get("gaussian_curvature")
    if K is None:
        K = gaussian_curvature(pos, *nodes)
    return {"positions": pos, "gaussian_curvature": np.asarray(K, float), "nodes": nodes,
            "time_s": float(snap["time_s"]), "path": Path(path)}


def _params_line(scene, cfg, snap):
    s, d = cfg["sheet"], cfg["domain"]
    rates = ", ".join(f"{k} {v:.2g}" for k, v in s.get("rates", {}).items())
    return (f"{scene}: kappa_b = {s['kappa_b'] * 1e18:.3g} pN mm^2, kappa_s = {s['kappa_s'] * 1e12:.3g} pN, "
            f"r_m = {rates} mol/(m^2 s); box {'x'.join(str(n) for n in d['shape'])}, dx = {d['dx'] * 1e6:.3g} um, "
            f"dt = {d['dt']:.3g} s; {snap['path'].as_posix()}")


def _words(scene, cfg, snap):
    """'paper: <its word>, here: <our label>' for a panel title."""
    from fullsim.sheet import shape
    from fullsim.sheet.captions import CAPTIONS

    sh = cfg.get("sheet", {})
    res = shape.classify(snap["positions"], snap["nodes"], shape.rest_height(sh),
                         float(sh.get("spacing_dx", shape.B0_DEFAULT)))
    ours = res["label"] + (f" ({res['peaks']} peaks)" if res.get("kind") == "strip" and res["label"] == "wave" else "")
    return f"paper {CAPTIONS[scene].words}, here {ours}"


def figure_3d(fig_name: str, results: Path):
    """The Figure of Figs 1-4 from the committed snapshots (each must exist: see
    missing_snapshots)."""
    from matplotlib.figure import Figure

    from fullsim.sheet import draw

    panels = FIGS_3D[fig_name]
    loaded = []
    for letter, scene, minutes in panels:
        path = find_snapshot(results, scene, minutes)
        if path is None:
            raise FileNotFoundError(f"{Path(results) / scene / snapshot_name(minutes)}")
        cfg = _scene_config(results, scene)
        loaded.append((letter, scene, minutes, cfg, load_snapshot(path, cfg), draw.load_sections(path)))
    n = len(loaded)
    snaps = [snap for *_, snap, _ in loaded]
    dx_mm = [float(cfg["domain"]["dx"]) * 1e3 for *_, cfg, _, _ in loaded]
    kscale = draw.curvature_scale(snaps)
    strip = fig_name == "fig4"            # the long strip: one row per panel, its side view beside it
    nrow, ncol = (n, 2) if strip else ((2, n) if fig_name == "fig1" else (1, n))
    fig = Figure(figsize=(13.0, 2.6 * n + 0.8) if strip else (4.6 * ncol, 4.2 * nrow + 0.6), layout="constrained")
    lines = []
    mappable = None
    axes3d = []
    exaggeration = draw.z_exaggeration(snaps) if strip else None
    for k, (letter, scene, minutes, cfg, snap, sections) in enumerate(loaded):
        ax = fig.add_subplot(nrow, ncol, ncol * k + 1 if strip else k + 1, projection="3d")
        axes3d.append(ax)
        box = tuple(int(v) for v in cfg["domain"]["shape"])
        mappable, flow, stretch = draw.draw_panel(ax, snap, dx_mm[k], kscale, box, sections=sections,
                                                  zoom=1.4 if strip else 1.0)
        flow_words = (f"flow max {flow['speed_um_s']:.2g} um/s" if flow is not None
                      else "flow not recorded (no sections file)")
        stretched = f", y and z drawn {stretch:g} x" if stretch != 1.0 else ""
        ax.set_title(f"({letter}) {scene}, {minutes:g} min: {_words(scene, cfg, snap)}\n"
                     f"t = {snap['time_s'] / 60:.1f} min, {flow_words}{stretched}", fontsize=8)
        if flow is not None and flow["mappable"] is not None:
            fig.colorbar(flow["mappable"], ax=ax, shrink=0.45, location="left", pad=0.0,
                         label=f"{flow['species']} (mol/m$^3$) on the mid-planes")
        if strip:
            draw.draw_side(fig.add_subplot(nrow, ncol, ncol * k + 2), snap, dx_mm[k], exaggeration,
                           f"({letter}) {scene}")
        lines.append(_params_line(scene, cfg, snap))
    # one K scale for the figure, in mm^-2 of its first panel's dx (the scenes of a figure share dx)
    scale_text = f"K / {kscale / dx_mm[0] ** 2:.3g} mm$^{{-2}}$, one scale for the figure"
    if fig_name == "fig1":
        for k, (letter, *_, snap, _) in enumerate(loaded):
            ax = fig.add_subplot(nrow, ncol, n + k + 1)
            im = ax.imshow(draw.node_K(snap, kscale).T, origin="lower", cmap="coolwarm", vmin=-1, vmax=1)
            ax.set_xlabel("i")
            ax.set_ylabel("j")
            ax.set_title(f"({'ef'[k]}) K of ({letter}) on the node grid (i, j), the figure's scale", fontsize=8)
            fig.colorbar(im, ax=ax, shrink=0.8)
    fig.colorbar(mappable, ax=axes3d, shrink=0.5, label=scale_text,
                 location="bottom" if strip else "right", aspect=40 if strip else 20)
    fig.suptitle(f"Fig {fig_name[3:]}: 3D lattice-Boltzmann + elastic sheet (fullsim), caption-time shapes "
                 "in their chambers; K's scale: the largest |K| of the panels, at least that of a cap of radius "
                 "L/2 (L the sheet's side)\n" + "\n".join(lines), fontsize=6.5)
    return fig


# ---- 3D profiles of the validation pairs (Figs 6 and 8, right column)

def profiles_path(results: Path, pair: str) -> Path:
    return Path(results) / "validation" / f"profiles_{pair}.npz"


# ---- rerunning the 3D side (hours for Figs 1-4; not part of the default command)

def scene_command(results: Path, scene: str, until: float | None = None) -> list[str]:
    """The run of `scene` to its caption time into RESULTS/<scene>; an unfinished run there is
    resumed (bit-exact), a finished one rerun from the start.  until: wall minutes after which the
    run stops with a checkpoint (fullsim run --until), to be resumed by the same command."""
    d = Path(results) / scene
    cmd = [sys.executable, "-m", "fullsim", "run", scene, "--out", str(d), "--no-progress"]
    if unfinished(d):
        cmd += ["--resume", str(d)]
    if until is not None:
        cmd += ["--until", f"{until:g}"]
    return cmd


def run_all(commands, jobs: int = 2) -> int:
    """Each command in its own process (one failure does not stop the rest), `jobs` at a time;
    the worst return code.  Two one-thread runs side by side on two cores are the default: on
    the 2-core AMD machine they advanced 1.22 x faster than one two-thread run at a time
    (docs/results/2026-12-17-3d-speed-amd.md)."""
    if jobs < 1:
        raise ValueError(f"jobs = {jobs}: must be >= 1")
    pending, running, worst = list(commands), [], 0
    while pending or running:
        while pending and len(running) < jobs:
            cmd = pending.pop(0)
            print(" ".join(cmd), flush=True)
            running.append(subprocess.Popen(cmd))
        done = [p for p in running if p.poll() is not None]
        for p in done:
            worst = max(worst, p.returncode)
            running.remove(p)
        if not done:
            time.sleep(0.5)
    return worst


def rerun_3d(results: Path, names, jobs: int = 2, until: float | None = None) -> int:
    """Run each named 3D scene to its caption time into RESULTS/<scene> (scene_command: its own
    process, `jobs` at a time, an unfinished run resumed, each stopped after `until` wall minutes)
    and each named validation pair ('fig6', 'fig8', or 'validation' for both) into
    RESULTS/validation/profiles_<pair>.npz."""
    results = Path(results)
    scenes = sorted({s for panels in FIGS_3D.values() for _, s, _ in panels})
    names = list(names) or scenes + ["validation"]
    bad = [n for n in names if n not in scenes and n not in PAIRS_3D and n != "validation"]
    if bad:
        raise ValueError(f"--rerun-3d {bad}: unknown; known {scenes + list(PAIRS_3D) + ['validation']}")
    worst = run_all([scene_command(results, n, until) for n in names if n in scenes], jobs)
    pairs = [p for p in PAIRS_3D if p in names or "validation" in names]
    if pairs:
        from validation.compare import PAPER_DT, compare_pair
        for pair in pairs:
            info, curves, (tri, _) = compare_pair(pair, sets=[f"domain.dt={PAPER_DT!r}"], passive=True)
            print(f"wrote {save_profiles(profiles_path(results, pair), info, curves, tri.flow)}", flush=True)
    return worst


def make_movies(results: Path, gif_dir: Path, scenes=None, fps: float = 2.0) -> list[tuple[str, str]]:
    """A movie per caption scene from its committed snapshots (fullsim.tools.movie: the panels of
    fullsim.sheet.draw, with the flow and the reactant where the run wrote the mid-planes):
    RESULTS/<scene>/movie.mp4 (640 x 480) and GIF_DIR/<scene>.gif at half that size for the
    README.  Returns (scene, what was written or why not) per scene."""
    from fullsim.tools import movie

    scenes = scenes or [scene for panels in FIGS_3D.values() for _, scene, _ in panels]
    gif_dir = Path(gif_dir)
    done = []
    for scene in scenes:
        d = Path(results) / scene
        frames, flow = movie.run_frames(d)
        if not frames:
            done.append((scene, f"no snapshots in {d}"))
            continue
        movie.write_movie(frames, d / "movie.mp4", fps)
        gif_dir.mkdir(parents=True, exist_ok=True)
        movie.write_movie([f[::2, ::2] for f in frames], gif_dir / f"{scene}.gif", fps)
        done.append((scene, f"{len(frames)} frames ({flow} with the flow): {d / 'movie.mp4'}, "
                            f"{gif_dir / (scene + '.gif')}"))
    return done

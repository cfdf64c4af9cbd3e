"""python -m fullsim.tools.morph_map SWEEP_DIR [SWEEP_DIR ...] [--out DIR] [--window MIN]

The morphing map of 3D sweeps (``python -m fullsim sweep``): for every point, the sheet's shape
in the paper's words (fullsim.sheet.shape) at the end of the run and `--window` minutes
(default 60) before it, whether it is held (the same label at both, not ``lifted``), and the
wall time.  The labels come from each run's snapshots (DIR/runs/<id>/snapshot_*min.npz), so a
sweep needs a snapshot at T - window (``--set sheet.snapshots=[...]``).

Writes DIR/<name>_map.md (one table row per point) and DIR/<name>_map.png (the first swept key
across, the second, if any, up; each point coloured by its label at the end, the label at
T - window -> T written in it, a thick frame when held, hatched while unfinished).
Default DIR: each sweep folder.

``--merge NAME`` draws the points of several sweeps of one scene as one map DIR/NAME_map.*: its
axes are the keys swept in any of them; a point takes a key it was not swept over from its
sweep's --set, else from the scene file.  Sweeps whose other --set values differ are refused
(outputs such as sheet.snapshots aside).
"""
import argparse
import csv
import json
from pathlib import Path

import numpy as np

from ..sweep import _snapshots, held

# one colour per word of fullsim.sheet.shape.LABELS, grouped: on the floor, folded, lifted
COLOURS = {"flat": "#d9d9d9", "dome": "#e6550d", "bowl": "#3182bd", "envelope": "#756bb1", "roll": "#31a354",
           "wing": "#fd8d3c", "saddle": "#9e9ac8", "wave": "#74c476", "lifted": "#636363",
           "irregular": "#fdd0a2"}
OTHER = "#ffffff"


def read_sweep(sweep_dir, window=60.0):
    """One dict per point of the sweep: the swept values, status, the labels at the end and at
    end - window, held, time reached (min), wall time (s)."""
    d = Path(sweep_dir)
    spec = json.loads((d / "sweep.json").read_text())
    with open(d / "results.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        cols = reader.fieldnames or []
    keys = cols[1:cols.index("status")]   # results.csv: id, the swept keys, status, ...
    out = []
    for r in rows:
        run = d / "runs" / r["id"]
        meta_p = run / "meta.json"
        meta = json.loads(meta_p.read_text()) if meta_p.exists() else {}
        nodes = None
        snaps = {}
        files = sorted(run.glob("snapshot_*min.npz"))
        if files:
            with np.load(files[0]) as z:
                nodes = tuple(int(n) for n in z["nodes"])
            snaps = {round(m, 2): v[2] for m, v in _snapshots(run, nodes).items()}
        t_min = float(meta["time_s"]) / 60.0 if meta.get("time_s") is not None else None
        done = r.get("status") == "completed"
        end = snaps.get(round(t_min, 2)) if t_min is not None else None
        if end is None and meta.get("sheet_final"):
            end = meta["sheet_final"].get("shape", {}).get("label")
        before = snaps.get(round(t_min - window, 2)) if t_min is not None else None
        out.append(dict(id=r["id"], values={k: r[k] for k in keys}, status=r.get("status"), t_min=t_min,
                        label_end=end, label_before=before,
                        held=held(snaps, t_min, window) if (done and t_min is not None) else None,
                        wall_s=_num(r.get("wall_seconds")), labels=snaps))
    return spec, keys, out


NOT_PHYSICS = ("sheet.snapshots", "sheet.sample_every", "sheet.checkpoint_every", "scene.threads",
               "scene.progress", "sheet.snapshot_fields")


def _sets(spec):
    """{key: value text} of a sweep's --set options."""
    return dict(item.split("=", 1) for item in spec.get("sets", []))


def _scene_value(scene, key):
    from ..scene import load_scene

    v = load_scene(scene)
    for part in key.split("."):
        v = v[part]
    return v


def merge(sweeps, window=60.0):
    """(spec, keys, points) of several sweeps of one scene as one map (see --merge)."""
    read = [(d, *read_sweep(d, window)) for d in sweeps]
    scenes = {spec["scene"] for _, spec, _, _ in read}
    if len(scenes) != 1:
        raise ValueError(f"--merge: the sweeps are of different scenes {sorted(scenes)}")
    scene = scenes.pop()
    keys = []
    for _, _, ks, _ in read:
        keys += [k for k in ks if k not in keys]
    fixed = None
    points = []
    for d, spec, ks, pts in read:
        sets = _sets(spec)
        other = {k: v for k, v in sets.items() if k not in keys and k not in NOT_PHYSICS}
        if fixed is None:
            fixed = other
        elif other != fixed:
            raise ValueError(f"--merge: {d} was run with --set {other}, the first sweep with {fixed}")
        for p in pts:
            vals = {k: p["values"][k] if k in ks else sets.get(k, repr(_scene_value(scene, k))) for k in keys}
            points.append({**p, "values": vals})
    if len(keys) > 2:
        raise ValueError(f"--merge: the sweeps vary {keys}; a map has two axes")
    spec = {"scene": scene, "sets": [f"{k}={v}" for k, v in fixed.items()]}
    return spec, keys, points


def _order(v):
    """Sort key of an axis value: numbers by size, before words (true / false)."""
    n = _num(v)
    return (0, n, "") if n is not None else (1, 0.0, str(v))


def _num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def _short(key):
    return key.split(".")[-1] if key.count(".") < 2 else ".".join(key.split(".")[-2:])


def table(spec, keys, points, window=60.0):
    head = [*(_short(k) for k in keys), "status", f"label at T - {window:g} min", "label at T", "held",
            "T (min)", "wall (min)", "earlier shape"]
    lines = [f"{spec['scene']}, fixed: {' '.join(spec.get('sets', [])) or '(none)'}", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in points:
        held_txt = {True: "yes", False: "no", None: ""}[p["held"]]
        lines.append("| " + " | ".join([*(p["values"][k] for k in keys), str(p["status"]),
                                        p["label_before"] or "", p["label_end"] or "", held_txt,
                                        f"{p['t_min']:.1f}" if p["t_min"] is not None else "",
                                        f"{p['wall_s'] / 60:.1f}" if p["wall_s"] else "",
                                        "{1} at {0:g} min".format(*earlier_shape(p)) if earlier_shape(p) else ""])
                     + " |")
    return "\n".join(lines) + "\n"


def earlier_shape(point):
    """(minutes, label) of the first snapshot whose shape is neither flat nor the labels at
    T - window and T (a transient such as a roll before a lift-off), or None."""
    for m in sorted(point.get("labels") or {}):
        lab = point["labels"][m]
        if lab not in ("flat", point["label_end"], point["label_before"], None):
            return m, lab
    return None


def plot(spec, keys, points, path, window=60.0):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    xs = sorted({p["values"][keys[0]] for p in points}, key=_order)
    ys = sorted({p["values"][keys[1]] for p in points}, key=_order) if len(keys) > 1 else [""]
    fig, ax = plt.subplots(figsize=(1.9 * len(xs) + 1.5, 1.2 * len(ys) + 1.4))
    for p in points:
        i = xs.index(p["values"][keys[0]])
        j = ys.index(p["values"][keys[1]]) if len(keys) > 1 else 0
        colour = COLOURS.get(p["label_end"], OTHER)
        ax.add_patch(Rectangle((i, j), 1, 1, facecolor=colour, edgecolor="k", lw=3.0 if p["held"] else 0.5,
                               hatch=None if p["status"] == "completed" else "//"))
        txt = f"{p['label_before'] or '?'} ->\n{p['label_end'] or '?'}"
        early = earlier_shape(p)
        if early:
            txt += f"\n({early[1]} at {early[0]:g} min)"
        if p["status"] != "completed" and p["t_min"] is not None:
            txt += f"\n({p['t_min']:.0f} min)"
        ax.text(i + 0.5, j + 0.5, txt, ha="center", va="center", fontsize=8,
                color="w" if p["label_end"] == "lifted" else "k")
    ax.set_xlim(0, len(xs))
    ax.set_ylim(0, len(ys))
    ax.set_xticks(np.arange(len(xs)) + 0.5, xs)
    ax.set_yticks(np.arange(len(ys)) + 0.5, ys)
    ax.set_xlabel(keys[0])
    if len(keys) > 1:
        ax.set_ylabel(keys[1])
    ax.set_title(f"{spec['scene']}: label at T - {window:g} min -> T (thick frame: held; hatched: unfinished)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.morph_map", description=__doc__.split("\n\n")[1])
    ap.add_argument("sweeps", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, help="folder for the map files (default: each sweep folder)")
    ap.add_argument("--window", type=float, default=60.0, help="minutes before the end for 'held'")
    ap.add_argument("--merge", metavar="NAME", help="one map NAME_map.* of all the sweeps (one scene)")
    a = ap.parse_args(argv)
    if a.merge:
        try:
            spec, keys, pts = merge(a.sweeps, a.window)
        except ValueError as e:
            ap.error(str(e))
        out = a.out or a.sweeps[0]
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{a.merge}_map.md").write_text(table(spec, keys, pts, a.window))
        plot(spec, keys, pts, out / f"{a.merge}_map.png", a.window)
        print(table(spec, keys, pts, a.window))
        return 0
    for d in a.sweeps:
        spec, keys, pts = read_sweep(d, a.window)
        out = a.out or d
        out.mkdir(parents=True, exist_ok=True)
        name = d.name
        (out / f"{name}_map.md").write_text(table(spec, keys, pts, a.window))
        plot(spec, keys, pts, out / f"{name}_map.png", a.window)
        print(table(spec, keys, pts, a.window))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

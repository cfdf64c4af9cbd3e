"""python -m fullsim.tools.caption_results [RESULTS] [--out FILE] [--into README] [--window MIN]

The committed caption-time results of the eleven sheet scenes against the paper's words: for each
scene of fullsim.sheet.captions.CAPTIONS, RESULTS/<scene>/ (default docs/results/<scene>/, written by
``python -m fullsim run SCENE --out docs/results/SCENE``) holds meta.json and the snapshots at the
caption time T and at T - window (default 60 min).  Each snapshot is classified by
fullsim.sheet.shape; a row says the paper's word, our label at T - window and at T, whether both
say the paper's word, the dt of the run and its wall time.  A scene with no results gets a row
that names the command that makes them; one with only a checkpoint, or stopped before T, the
minutes it reached and the command that resumes it.

Prints a Markdown table, writes it to --out when given, and with --into FILE puts it between the
lines ``<!-- caption_results -->`` and ``<!-- /caption_results -->`` of FILE (the README's table);
when FILE also has ``<!-- gallery -->`` ... ``<!-- /gallery -->`` lines, the pictures at T of the
scenes that have one go between them, a third of the page wide each.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .. import checkpoint
from ..sheet import shape
from ..sheet.captions import CAPTIONS, matches

TIME_TOL_MIN = 0.5    # a snapshot within half a minute of the time asked for
BEGIN, END = "<!-- caption_results -->", "<!-- /caption_results -->"   # --into replaces what lies between
GALLERY_BEGIN, GALLERY_END = "<!-- gallery -->", "<!-- /gallery -->"      # and this block, when there is one


def snapshot_at(run_dir: Path, minutes: float) -> Path | None:
    """RUN_DIR/snapshot_<minutes>min.npz (within TIME_TOL_MIN), or None."""
    best = None
    for p in sorted(Path(run_dir).glob("snapshot_*min.npz")):
        try:
            t = float(p.name[len("snapshot_"):-len("min.npz")])
        except ValueError:
            continue
        if abs(t - minutes) <= TIME_TOL_MIN and (best is None or abs(t - minutes) < best[0]):
            best = (abs(t - minutes), p)
    return best[1] if best else None


def checkpoint_minutes(run_dir: Path) -> float | None:
    """Simulated minutes reached by RUN_DIR/checkpoint.npz (its step count x its dt), or None."""
    p = Path(run_dir) / checkpoint.FILENAME
    if not p.is_file():
        return None
    with np.load(p) as z:
        cfg = json.loads(str(z[checkpoint.CONFIG_KEY]))
        return int(z["time_step"]) * float(cfg["domain"]["dt"]) / 60.0


def _describe(res: dict | None) -> str:
    if res is None:
        return "-"
    word = res["label"]
    if res.get("kind") == "strip" and word in ("wave", "dome"):
        n = res["peaks"]
        word += f" ({n} peak{'' if n == 1 else 's'}{', ends rolled' if res.get('ends_rolled') else ''})"
    if word == "lifted":
        word += f" ({res.get('lifted_shape')})"
    return word


def scene_row(results: Path, scene: str, window: float = 60.0) -> dict:
    """The table row of one scene (see the module docstring)."""
    cap = CAPTIONS[scene]
    d = Path(results) / scene
    row = {"scene": scene, "paper": f"{cap.words} ({cap.minutes:.0f} min)", "before": None, "at": None,
           "held": None, "dt_s": None, "wall_min": None, "missing": None, "picture": None}
    meta_p = d / "meta.json"
    resume = f"`python -m fullsim run {scene} --out {d} --resume {d}`"
    if not meta_p.exists():
        reached = checkpoint_minutes(d)
        if reached is None:
            row["missing"] = f"not run: `python -m fullsim run {scene} --out {d}`"
        else:   # a run in progress, or one cut off after its last checkpoint
            row["missing"] = f"checkpoint at {reached:.0f} min, no meta.json yet: running, or resume with {resume}"
        return row
    meta = json.loads(meta_p.read_text())
    row["dt_s"] = float(meta["config"]["domain"]["dt"])
    timing = meta.get("timing", {})
    if "wall_total_s" in timing:
        row["wall_min"] = float(timing["wall_total_s"]) / 60.0
    for key, t in (("before", cap.minutes - window), ("at", cap.minutes)):
        p = snapshot_at(d, t)
        if p is not None:
            pos, nodes, r0, b0, _ = shape.load(p)
            row[key] = shape.classify(pos, nodes, r0, b0)
            if key == "at" and p.with_suffix(".png").exists():
                row["picture"] = p.with_suffix(".png").as_posix()
    if row["at"] is None:
        stopped = meta.get("stopped_by", "steps")
        if stopped != "steps":
            row["missing"] = (f"stopped by {stopped} at {float(meta.get('time_s', 0.0)) / 60.0:.0f} min; "
                              f"resume with {resume}")
        else:
            row["missing"] = f"no snapshot at {cap.minutes:.0f} min in {d}"
    if row["before"] is not None and row["at"] is not None:
        row["held"] = matches(row["before"], cap) and matches(row["at"], cap)
    return row


def markdown(rows: list[dict], window: float = 60.0) -> str:
    head = (f"| scene | paper | ours at T - {window:.0f} | ours at T | the paper's at both | dt (s) | wall (min) "
            "| picture at T |\n|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        if r["missing"] and r["at"] is None:
            lines.append(f"| {r['scene']} | {r['paper']} | | | {r['missing']} | | | |")
            continue
        yes = {True: "yes", False: "no", None: "-"}[r["held"]]
        dt = f"{r['dt_s']:.3g}" if r["dt_s"] is not None else ""
        wall = f"{r['wall_min']:.0f}" if r["wall_min"] is not None else ""
        pic = f"[png]({r['picture']})" if r.get("picture") else ""
        lines.append(f"| {r['scene']} | {r['paper']} | {_describe(r['before'])} | {_describe(r['at'])} | {yes} "
                     f"| {dt} | {wall} | {pic} |")
    return head + "\n".join(lines) + "\n"


def gallery(rows: list[dict]) -> str:
    """One line of <img> tags: the picture at T of every row that has one."""
    imgs = [f'<img src="{r["picture"]}" width="32%" title="{r["scene"]} at {CAPTIONS[r["scene"]].minutes:.0f} min">'
            for r in rows if r.get("picture")]
    return " ".join(imgs) + "\n" if imgs else ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fullsim.tools.caption_results", description=__doc__.split("\n\n")[1])
    ap.add_argument("results", nargs="?", default="docs/results", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="also write the table to this file")
    ap.add_argument("--into", type=Path, default=None,
                    help=f"replace the lines between {BEGIN!r} and {END!r} in this file (a README) with the table")
    ap.add_argument("--window", type=float, default=60.0, help="minutes before T of the second label (default 60)")
    ap.add_argument("--scenes", nargs="*", default=list(CAPTIONS), choices=list(CAPTIONS))
    a = ap.parse_args(argv)
    if a.window <= 0:
        ap.error(f"--window {a.window}: must be > 0 minutes")
    rows = [scene_row(a.results, s, a.window) for s in a.scenes]
    text = markdown(rows, a.window)
    print(text, end="")
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(text)
    if a.into:
        try:
            doc = replace_block(a.into.read_text(), text)
            if any(ln.strip() == GALLERY_BEGIN for ln in doc.splitlines()):
                doc = replace_block(doc, gallery(rows), GALLERY_BEGIN, GALLERY_END)
        except ValueError as e:
            ap.error(f"--into {a.into}: {e}")
        a.into.write_text(doc)
    return 0


def replace_block(doc: str, table: str, begin: str = BEGIN, end: str = END) -> str:
    """doc with the lines between the `begin` and `end` marker lines replaced by table."""
    lines = doc.splitlines(keepends=True)
    try:
        i = next(k for k, s in enumerate(lines) if s.strip() == begin)
        j = next(k for k, s in enumerate(lines) if s.strip() == end and k > i)
    except StopIteration:
        raise ValueError(f"no {begin} ... {end} block") from None
    return "".join(lines[:i + 1]) + table + "".join(lines[j:])


if __name__ == "__main__":
    raise SystemExit(main())

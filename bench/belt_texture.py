"""The texture classifier on the camera belt: grid IoU against the truth grid.

    .venv/bin/python bench/belt_texture.py [--scenes out/belt_texture] [--out bench/results/texture_belt.md]
                                           [--model-out src/tarmac/models/texture_belt.json]

Renders (when absent) the training sequences (``tarmac scene --rig belt --scale 0.5``, seeds
1-4 x clear, night, fog, rain, 4 frames 5 s apart from 2 + 3 seed s) and the test runs (seed 0,
not a training airport: 45 frames from 3 s, the run of docs/belt.md, each weather). Trains the
belt's stumps with ``tarmac train-ground`` (``--weight cells``, ``--bias auto``: its defaults on
belt sequences; ``--colour-norm``: per-frame saturation normalisation, for fog) and runs ``tarmac belt`` (robot frame) on every test run with those stumps, with
the front camera's built-in stumps (``texture_default.json``) and with the truth masks (the
upper bound of the grid stages); per run the measurement IoU per frame (mean, min, median,
max) and the accumulated grid's IoU / precision / recall at the last frame.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from machine import machine_lines, write_result

import numpy as np

WEATHERS = ("clear", "night", "fog", "rain")
TARMAC = str(Path(sys.executable).with_name("tarmac"))


def sh(*args):
    subprocess.run([TARMAC, *map(str, args)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def render(d: Path, *args):
    if not (d / "meta.yaml").exists():
        sh("scene", "--rig", "belt", "--scale", "0.5", "--no-progress", "--force", *args, d)
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="out/belt_texture")
    ap.add_argument("--out", default="bench/results/texture_belt.md")
    ap.add_argument("--model-out", default=None, help="also copy the trained stumps here")
    a = ap.parse_args()
    root = Path(a.scenes)
    train = [render(root / f"tr_{w}_{s}", "--preset", w, "--seed", s, "--frames", 4, "--fps", 0.2,
                    "--start", 2 + 3 * s) for s in (1, 2, 3, 4) for w in WEATHERS]
    test = {w: render(root / f"eval_{w}", "--preset", w, "--frames", 45, "--start", 3) for w in WEATHERS}
    model = root / "texture_belt.json"
    t0 = time.perf_counter()
    r = subprocess.run([TARMAC, "train-ground", *map(str, train), "-o", str(model), "--per-frame", "4000",
                        "--colour-norm"],
                       check=True, capture_output=True, text=True)
    t_train = time.perf_counter() - t0
    if a.model_out:
        Path(a.model_out).write_text(model.read_text())
    front = Path(__file__).resolve().parents[1] / "src" / "tarmac" / "models" / "texture_default.json"
    rows = []
    for w, d in test.items():
        for name, args in (("texture, belt stumps", ["--detector", "texture", "--model", model]),
                           ("texture, front-camera stumps", ["--detector", "texture", "--model", front]),
                           ("truth masks", ["--detector", "truth"])):
            out = root / f"run_{w}_{name.split(',')[-1].strip().split()[0]}"
            sh("belt", d, out, *args, "--no-gif")
            m = json.loads((out / "metrics.json").read_text())
            per = [f["measure"]["iou"] for f in m["per_frame"]]
            fa = m["final_accumulated"]
            hit = m["footprints_hit_within_1m"]
            rows.append(f"| {w} | {name} | {np.mean(per):.3f} | {min(per):.3f} / {np.median(per):.3f} / {max(per):.3f} "
                        f"| {fa['iou']:.3f} / {fa['precision']:.3f} / {fa['recall']:.3f} | {hit[0]} / {hit[1]} |")
    meta = json.loads(model.read_text())["meta"]
    text = "\n".join([
        "# Texture classifier on the camera belt: grid IoU against the truth grid",
        "",
        "Command: `.venv/bin/python bench/belt_texture.py` (from the repository root; renders into `out/belt_texture` when absent).",
        "",
        f"Training: `tarmac train-ground` on 16 belt sequences (seeds 1–4 × clear, night, fog, rain; 4 frames each, "
        f"four 320×240 fisheye cameras), `--weight cells --bias auto` (its defaults on belt sequences), "
        f"`--per-frame 4000 --colour-norm` (one saturation gain per frame, `normalise_colour`; the belt applies it too): {meta['samples']} samples ({meta['obstacle_samples']} obstacle), bias {meta.get('bias', 0)}, "
        f"{t_train:.0f} s. {r.stdout.strip()}",
        "",
        "Test: seed 0 (not a training airport), 45 frames from 3 s in (docs/belt.md's run), robot frame, default table "
        "(two sources, obstacle wins). Measurement IoU: the frame's measurement grid against the truth footprints over "
        "the table's cells; accumulated: the log-odds grid after the last frame (docs/belt.md).",
        "",
        "| weather | classifier | measurement IoU, mean of 45 | per frame min / median / max | accumulated, last frame: IoU / precision / recall | footprint sightings hit within 1 m |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        *machine_lines("the model is single-threaded NumPy"),
        "",
    ])
    write_result(text, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of the ground / obstacle classifier's golden model against a float OpenCV +
scikit-learn implementation of the same classifier, same run, one core.

    .venv/bin/python bench/bench_texture.py [--repeats 10] [--out bench/results/texture.md]

The classifier is fitted once in this run (``tarmac.eval.texture``: 32 AdaBoost rounds on the
samples of one rendered training sequence, ``out/scenes/train_clear_11``, rendered when
absent) and used both ways on the same frames (graf img1 scaled, or random texture without
the shared data):

* model: ``tarmac.models.texture.classify`` (integer L*a*b* by tables, Unser attributes by
  integral images, the integer stumps): what the RTL computes, bit for bit;
* peer: ``tarmac.eval.texture.float_classify``: ``cv2.cvtColor`` float L*a*b*,
  ``cv2.filter2D`` box sums of the same per-pixel terms in float64, scikit-learn's
  ``AdaBoostClassifier.predict`` on the 8 features of every pixel.

Only the features + classification are timed (no file I/O). OpenCV runs on one thread.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from bench_harris import frames  # bench/: scripts run from bench/
from machine import machine_lines, median_times, write_result

import cv2
import numpy as np

from tarmac.eval import texture as tx
from tarmac.models import texture as tm

SIZES = [(640, 480), (1024, 768)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--scenes", default="out/scenes")
    ap.add_argument("--out")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    seq = Path(args.scenes) / "train_clear_11"
    if not (seq / "meta.yaml").exists():
        subprocess.run([str(Path(sys.executable).with_name("tarmac")), "scene", "--preset", "clear", "--frames", "2",
                        "--seed", "11", "--start", "5", "--scale", "0.5", "--no-progress", "--force", str(seq)],
                       check=True, stdout=subprocess.DEVNULL)
    clf = tx.fit(tx.collect([seq], 20000, 0), tm.MAX_STUMPS, 0)
    model = tx.to_model(clf)
    rows, src = [], ""
    for w, h in SIZES:
        _, rgb, src = frames(w, h)
        a, b = tm.classify(rgb, model), tx.float_classify(rgb, clf)
        agree = float((a == b).mean())
        t = median_times([lambda: tx.float_classify(rgb, clf), lambda: tm.classify(rgb, model)], args.repeats)
        rows.append((f"{w}×{h}", *t, agree))
    lines = ["# Ground / obstacle classifier: golden model speed", "",
             f"Command: `.venv/bin/python bench/bench_texture.py --repeats {args.repeats}` (from the repository "
             f"root); medians of {args.repeats} interleaved calls after a warm-up; frames: {src}; "
             f"{len(model.feature)} stumps.", "",
             "| size | float: cv2 Lab + filter2D + sklearn predict ms | texture.classify (integer) ms | ratio | "
             "pixels with the same class |",
             "|---|---|---|---|---|"]
    for size, tf, ti, ag in rows:
        lines.append(f"| {size} | {tf * 1e3:.1f} | {ti * 1e3:.1f} | {ti / tf:.2f} | {100 * ag:.2f} % |")
    lines += ["", "Ratio = model time / float peer time (< 1: the model is faster). The model is NumPy "
              "(vectorised, one thread); the classes differ where the integer features (8-bit Lab, "
              "rounded homogeneity terms) fall on the other side of a stump's threshold than the float ones.",
              ""] + machine_lines("the model is single-threaded NumPy") + [""]
    write_result("\n".join(lines), args.out)


if __name__ == "__main__":
    main()

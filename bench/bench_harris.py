"""Speed of the Harris and Sobel golden models against OpenCV, same run, one core.

    .venv/bin/python bench/bench_harris.py [--repeats 30] [--out bench/results/harris.md]

Peers on the same frames (graf img1 scaled to the size, or texture without the data):

* Harris: ``cv2.cornerHarris(img, blockSize=3, ksize=3, k=0.04)`` (float32 response; box
  window, Sobel kernels) against ``harris.response`` (integer, bit-exact with the RTL) and
  ``response + tile_best`` (the whole core: response and the best point of each 128x128 tile);
* Sobel: ``cv2.Sobel`` dx and dy (CV_16S) + ``convertScaleAbs`` + saturating ``add`` (the
  same |Gx| + |Gy| byte) against ``sobel.magnitude``; and the RGB path, ``cv2.cvtColor``
  to grey + the same, against ``sobel.sobel_words`` (grey, magnitude, packing beside RGB).

OpenCV runs on one thread (``cv2.setNumThreads(1)``) as the models are single-threaded
Numba; medians of ``--repeats`` interleaved calls after a warm-up.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from machine import machine_line  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.models import harris as hm, sobel as sm

SIZES = [(640, 480), (1024, 768)]


def frames(w, h):
    try:
        from tarmac.paths import shared_data

        img = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_COLOR)[..., ::-1]
        src = "graf img1 (scaled)"
    except Exception:
        img = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
        src = "random texture (shared data absent)"
    rgb = np.ascontiguousarray(cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA))
    return np.ascontiguousarray(sm.grey(rgb)), rgb, src


def median_times(fns, repeats):
    for fn in fns:
        fn()
    ts = [[] for _ in fns]
    for _ in range(repeats):
        for fn, t in zip(fns, ts):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
    return [float(np.median(t)) for t in ts]


def cv_sobel(g):
    gx = cv2.Sobel(g, cv2.CV_16S, 1, 0, ksize=3)
    gy = cv2.Sobel(g, cv2.CV_16S, 0, 1, ksize=3)
    return cv2.add(cv2.convertScaleAbs(gx), cv2.convertScaleAbs(gy))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--out")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    rows, src = [], ""
    for w, h in SIZES:
        g, rgb, src = frames(w, h)
        t = median_times([
            lambda: cv2.cornerHarris(g, 3, 3, 0.04),
            lambda: hm.response(g),
            lambda: hm.tile_best(hm.response(g), 7),
            lambda: cv_sobel(g),
            lambda: sm.magnitude(g),
            lambda: cv_sobel(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)),
            lambda: sm.sobel_words(rgb, 0),
        ], args.repeats)
        rows.append((f"{w}×{h}", *t))
    lines = ["# Harris and Sobel golden model speed", "",
             f"Command: `.venv/bin/python bench/bench_harris.py --repeats {args.repeats}` (from the repository "
             f"root); medians of {args.repeats} interleaved calls after a warm-up.", "",
             machine_line() + f" OpenCV on 1 thread; frames: {src}.", "",
             "| size | cv2.cornerHarris ms | harris.response ms | ratio | response + tile_best ms | ratio |",
             "|---|---|---|---|---|---|"]
    for size, ch, hr, ht, *_ in rows:
        lines.append(f"| {size} | {ch * 1e3:.2f} | {hr * 1e3:.2f} | {hr / ch:.2f} | {ht * 1e3:.2f} | {ht / ch:.2f} |")
    lines += ["", "| size | cv2.Sobel L1 ms | sobel.magnitude ms | ratio | cvtColor + Sobel L1 ms | sobel_words (RGB) ms | ratio |",
              "|---|---|---|---|---|---|---|"]
    for size, _, _, _, cs, sm_, cr, sw in rows:
        lines.append(f"| {size} | {cs * 1e3:.2f} | {sm_ * 1e3:.2f} | {sm_ / cs:.2f} | {cr * 1e3:.2f} | {sw * 1e3:.2f} | {sw / cr:.2f} |")
    load = os.getloadavg()
    lines += ["", "Ratios are model time / OpenCV time (> 1: the model is slower). cornerHarris computes a float "
              "response with a box window; the model an integer one with the Gaussian of eq. 4.3, bit-exact with "
              f"the RTL. Load average at the end: {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()

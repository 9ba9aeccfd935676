"""Speed of the Sobel golden model against OpenCV, same run, one core.

    .venv/bin/python bench/bench_sobel.py [--repeats 30] [--out bench/results/sobel.md]

Peers on the same frames (graf img1 scaled to the size, or texture without the data):

* grey in: ``cv2.Sobel`` dx and dy (CV_16S, ksize 3) + ``convertScaleAbs`` + saturating
  ``add`` (the same |Gx| + |Gy| byte, identical to the model inside the frame) against
  ``sobel.magnitude``;
* RGB in: ``cv2.cvtColor`` to grey + the same, against ``sobel.sobel_words`` (grey level,
  magnitude, threshold and packing beside RGB: the whole core's output);
* the contour bit alone: the OpenCV path + ``cv2.threshold`` against ``sobel.contour``
  on ``sobel.magnitude``.

OpenCV runs on one thread (``cv2.setNumThreads(1)``) as the models are single-threaded
Numba; medians of ``--repeats`` interleaved calls after a warm-up, each timed as the calling
thread's CPU time (``time.thread_time``: on a machine shared by many jobs, wall time mostly
measures who was preempted); large buffers on the heap (``machine.steady_heap``).
"""

from __future__ import annotations

from bench_harris import frames  # bench/: scripts run from bench/
from machine import interleaved_header, load_note, median_times, speed_args, steady_heap, write_notes

import time

import cv2
import numpy as np

from tarmac.models import sobel as sm

SIZES = [(640, 480), (1024, 768)]


def cv_sobel(g):
    gx = cv2.Sobel(g, cv2.CV_16S, 1, 0, ksize=3)
    gy = cv2.Sobel(g, cv2.CV_16S, 0, 1, ksize=3)
    return cv2.add(cv2.convertScaleAbs(gx), cv2.convertScaleAbs(gy))


def main():
    args = speed_args(__doc__, repeats=30)
    heap = steady_heap()
    rows, src = [], ""
    for w, h in SIZES:
        g, rgb, src = frames(w, h)
        # the two agree inside the frame (the model's 1-px border is 0): checked in this run
        inner = (slice(1, -1), slice(1, -1))
        if not np.array_equal(cv_sobel(g)[inner], sm.magnitude(g)[inner]):
            raise SystemExit("sobel.magnitude differs from cv2.Sobel L1 inside the frame")
        t = median_times([
            lambda: cv_sobel(g),
            lambda: sm.magnitude(g),
            lambda: cv_sobel(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)),
            lambda: sm.sobel_words(rgb, 0),
            lambda: cv2.threshold(cv_sobel(g), 59, 255, cv2.THRESH_BINARY),
            lambda: sm.contour(sm.magnitude(g), 60),
        ], args.repeats, clock=time.thread_time)
        rows.append((f"{w}×{h}", *t))
    lines = interleaved_header("Sobel golden model speed", "bench_sobel.py", args.repeats,
                               f"OpenCV on 1 thread; CPU time of the calling thread; large buffers on the heap: {heap}; frames: {src}.")
    lines += ["| size | cv2.Sobel L1 ms | sobel.magnitude ms | ratio | cvtColor + Sobel L1 ms | "
             "sobel_words (RGB) ms | ratio | Sobel L1 + threshold ms | magnitude + contour ms | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|",
              *(f"| {size} | {cs * 1e3:.2f} | {mg * 1e3:.2f} | {mg / cs:.2f} | {cr * 1e3:.2f} | "
                f"{sw * 1e3:.2f} | {sw / cr:.2f} | {ct * 1e3:.2f} | {mc * 1e3:.2f} | {mc / ct:.2f} |"
                for size, cs, mg, cr, sw, ct, mc in rows)]
    write_notes(lines, args.out,
                "Ratios are model time / OpenCV time (> 1: the model is slower). `sobel.magnitude` equals "
                "the OpenCV L1 byte inside the frame (checked in this run); `sobel_words` also computes the "
                "grey level and packs the contour byte beside RGB in 32 bits, which OpenCV's peer does not. "
                + load_note())


if __name__ == "__main__":
    main()

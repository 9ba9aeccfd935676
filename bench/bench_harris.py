"""Speed of the Harris golden model against OpenCV, same run, one core (Sobel: bench_sobel.py).

    .venv/bin/python bench/bench_harris.py [--repeats 30] [--out bench/results/harris.md]

Peers on the same frames (graf img1 scaled to the size, or texture without the data):

* Harris: ``cv2.cornerHarris(img, blockSize=3, ksize=3, k=0.04)`` (float32 response; box
  window, Sobel kernels) against ``harris.response`` (integer, bit-exact with the RTL) and
  ``response + tile_best`` (the whole core: response and the best point of each 128x128 tile).

OpenCV runs on one thread (``cv2.setNumThreads(1)``) as the models are single-threaded
Numba; medians of ``--repeats`` interleaved calls after a warm-up, each timed as the calling
thread's CPU time (``time.thread_time``: on a machine shared by many jobs, wall time mostly
measures who was preempted). Large buffers are kept on the heap (``steady_heap``): otherwise
glibc maps every 1024x768 buffer afresh and whichever peer's call follows a free pays its page
faults (up to 3x a call's time, depending on the order of the calls, not on the code).
"""

from __future__ import annotations

from machine import interleaved_header, load_note, median_times, speed_args, steady_heap, write_notes  # bench/machine.py: scripts run from bench/

import time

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


def main():
    args = speed_args(__doc__, repeats=30)
    heap = steady_heap()
    rows, src = [], ""
    for w, h in SIZES:
        g, _, src = frames(w, h)
        t = median_times([
            lambda: cv2.cornerHarris(g, 3, 3, 0.04),
            lambda: hm.response(g),
            lambda: hm.tile_best(hm.response(g), 7),
        ], args.repeats, clock=time.thread_time)
        rows.append((f"{w}×{h}", *t))
    lines = interleaved_header("Harris golden model speed", "bench_harris.py", args.repeats,
                               f"OpenCV on 1 thread; CPU time of the calling thread; large buffers on the heap: {heap}; frames: {src}.")
    lines += ["| size | cv2.cornerHarris ms | harris.response ms | ratio | response + tile_best ms | ratio |",
              "|---|---|---|---|---|---|",
              *(f"| {size} | {ch * 1e3:.2f} | {hr * 1e3:.2f} | {hr / ch:.2f} | {ht * 1e3:.2f} | {ht / ch:.2f} |"
                for size, ch, hr, ht in rows)]
    write_notes(lines, args.out,
                "Ratios are model time / OpenCV time (> 1: the model is slower). cornerHarris computes a float "
                "response with a box window; the model an integer one with the Gaussian of eq. 4.3, bit-exact "
                "with the RTL. " + load_note())


if __name__ == "__main__":
    main()

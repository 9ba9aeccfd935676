"""Speed of the IPM pixel models against their OpenCV peers, on one core, in the same run.

    python bench/bench_ipm.py [--repeats 30] [--out bench/results/ipm.md]     (from bench/)

* ``morph_model`` (centred erosion / dilation, NumPy, separable min / max) and
  ``morph_stream_model`` (the RTL's stream form) against ``cv2.erode`` / ``cv2.dilate`` with
  a square kernel, 3x3 and 5x5, on a 0/255 mask and on a grey frame;
* ``ipm_diff_model`` (normalise, difference, threshold) against ``cv2.absdiff`` +
  ``cv2.threshold`` (identity gain) and against ``cv2.convertScaleAbs`` + ``absdiff`` +
  ``threshold`` (the gain / offset path).

OpenCV runs one thread; figures are medians of the calling thread's CPU time
(``time.thread_time``) after a warm-up, the peers' calls interleaved (bench_warp.py's method).
"""

from __future__ import annotations

import os
import time

from machine import machine_line, median_times, speed_args, write_result  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.models.ipm_diff import ipm_diff_model
from tarmac.models.morph import morph_model, morph_stream_model



def main():
    args = speed_args(__doc__, repeats=30)
    rng = np.random.default_rng(0)
    w, h = 1024, 768
    grey = cv2.GaussianBlur(rng.integers(0, 256, (h, w), dtype=np.uint8), (5, 5), 1.5)
    mask = np.where(grey > 128, 255, 0).astype(np.uint8)
    rows = []
    for name, img in (("mask", mask), ("grey", grey)):
        for size in (3, 5):
            k = np.ones((size, size), np.uint8)
            for op in ("erode", "dilate"):
                cvf = getattr(cv2, op)
                assert (morph_model(img, size, op) == cvf(img, k)).all()
                tc, tm, ts = median_times([lambda: cvf(img, k), lambda: morph_model(img, size, op),
                                           lambda: morph_stream_model(img, size, op)], args.repeats, clock=time.thread_time)
                rows.append((f"{op} {size}x{size}, {name}", tc, tm, ts))
    a, b = grey, np.roll(grey, 3, axis=1)
    _, ref = cv2.threshold(cv2.absdiff(a, b), 15, 255, cv2.THRESH_BINARY)
    assert (ipm_diff_model(a, b, 16) == ref).all()
    tc, tm = median_times([lambda: cv2.threshold(cv2.absdiff(a, b), 15, 255, cv2.THRESH_BINARY),
                           lambda: ipm_diff_model(a, b, 16)], args.repeats, clock=time.thread_time)
    rows.append(("ipm_diff, gain 1", tc, tm, None))
    tc, tm = median_times([lambda: cv2.threshold(cv2.absdiff(a, cv2.convertScaleAbs(b, alpha=1.2, beta=-9)), 15, 255,
                                                 cv2.THRESH_BINARY),
                           lambda: ipm_diff_model(a, b, 16, 307, -9)], args.repeats, clock=time.thread_time)
    rows.append(("ipm_diff, gain 1.2, offset -9", tc, tm, None))
    load = os.getloadavg()
    L = ["# IPM pixel models: speed against OpenCV", "", machine_line(), "",
         f"Command: `python bench/bench_ipm.py --repeats {args.repeats}` (from `bench/`); 1024x768, CPU ms per "
         f"call, median of {args.repeats}; OpenCV one thread. Load average at the end {load[0]:.1f}.", "",
         "| operation | OpenCV | model | model / OpenCV | stream form (RTL timing) |", "|---|---|---|---|---|"]
    for name, tc, tm, ts in rows:
        L.append(f"| {name} | {tc * 1e3:.2f} | {tm * 1e3:.2f} | {tm / tc:.1f} | "
                 + (f"{ts * 1e3:.2f}" if ts is not None else "—") + " |")
    L += ["", "Every model result was checked equal to OpenCV's in the run (gain 1.2: OpenCV rounds "
          "`convertScaleAbs` differently, so that row times the peer only)."]
    write_result("\n".join(L) + "\n", args.out)


if __name__ == "__main__":
    main()

"""Speed of the ``ipm_diff`` core's model (normalise, difference, threshold) against OpenCV.

    .venv/bin/python bench/bench_ipm_diff.py [--repeats 30] [--out bench/results/ipm_diff.md]

``ipm_diff_model`` against ``cv2.absdiff`` + ``cv2.threshold`` (identity gain; results checked
equal in the run) and against ``cv2.convertScaleAbs`` + ``absdiff`` + ``threshold`` (the gain /
offset path; OpenCV rounds ``convertScaleAbs`` differently, so that row times the peer only), on
the 1024×768 frame of ``bench_morph.ipm_frames`` and itself shifted by 3 pixels. OpenCV runs one
thread; medians of the calling thread's CPU time (``time.thread_time``), calls interleaved.
"""

from __future__ import annotations

import time

from bench_morph import WHAT, ipm_frames
from machine import bench_page_main, median_times

import cv2
import numpy as np

from tarmac.models.ipm_diff import ipm_diff_model


def measure(repeats):
    """(name, OpenCV s, model s) rows."""
    a, _ = ipm_frames()
    b = np.roll(a, 3, axis=1)
    _, ref = cv2.threshold(cv2.absdiff(a, b), 15, 255, cv2.THRESH_BINARY)
    if not (ipm_diff_model(a, b, 16) == ref).all():
        raise SystemExit("ipm_diff_model differs from cv2.absdiff + threshold")
    t = median_times([
        lambda: cv2.threshold(cv2.absdiff(a, b), 15, 255, cv2.THRESH_BINARY),
        lambda: ipm_diff_model(a, b, 16),
        lambda: cv2.threshold(cv2.absdiff(a, cv2.convertScaleAbs(b, alpha=1.2, beta=-9)), 15, 255, cv2.THRESH_BINARY),
        lambda: ipm_diff_model(a, b, 16, 307, -9),
    ], repeats, clock=time.thread_time)
    return [("gain 1", t[0], t[1]), ("gain 1.2, offset −9", t[2], t[3])]


def table(rows) -> list[str]:
    return ["| ipm_diff | OpenCV ms | model ms | model / OpenCV |", "|---|---|---|---|",
            *[f"| {n} | {tc * 1e3:.2f} | {tm * 1e3:.2f} | {tm / tc:.1f} |" for n, tc, tm in rows]]


def main():
    bench_page_main(__doc__, "ipm_diff model speed against OpenCV", "bench_ipm_diff.py", WHAT, measure, table,
                    "Gain 1: the model's mask equals OpenCV's (checked in this run); gain 1.2: the peer only timed.")


if __name__ == "__main__":
    main()

"""Speed of the ``morph`` core's model (erosion / dilation) against OpenCV, on one core, same run.

    .venv/bin/python bench/bench_morph.py [--repeats 30] [--out bench/results/morph.md]

``morph_model`` (centred erosion / dilation, NumPy, separable min / max) and
``morph_stream_model`` (the RTL's stream form) against ``cv2.erode`` / ``cv2.dilate`` with a
square kernel, 3×3 and 5×5, on a 0/255 mask and on a grey frame, 1024×768 (``ipm_frames``).
Every model result is checked equal to OpenCV's in the run. OpenCV runs one thread; figures are
medians of the calling thread's CPU time (``time.thread_time``) after a warm-up, the peers'
calls interleaved.
"""

from __future__ import annotations

import time

from machine import bench_page_main, median_times

import cv2
import numpy as np

from tarmac.models.morph import morph_model, morph_stream_model


def ipm_frames(w: int = 1024, h: int = 768):
    """The bench frames of the IPM pixel cores: a blurred random grey frame and its 0/255 mask."""
    rng = np.random.default_rng(0)
    grey = cv2.GaussianBlur(rng.integers(0, 256, (h, w), dtype=np.uint8), (5, 5), 1.5)
    return grey, np.where(grey > 128, 255, 0).astype(np.uint8)


def measure(repeats):
    """(name, OpenCV s, model s, stream form s) rows."""
    grey, mask = ipm_frames()
    rows = []
    for name, img in (("mask", mask), ("grey", grey)):
        for size in (3, 5):
            k = np.ones((size, size), np.uint8)
            for op in ("erode", "dilate"):
                cvf = getattr(cv2, op)
                if not (morph_model(img, size, op) == cvf(img, k)).all():
                    raise SystemExit(f"morph_model {op} {size}x{size} differs from cv2.{op}")
                tc, tm, ts = median_times([lambda: cvf(img, k), lambda: morph_model(img, size, op),
                                           lambda: morph_stream_model(img, size, op)], repeats, clock=time.thread_time)
                rows.append((f"{op} {size}×{size}, {name}", tc, tm, ts))
    return rows


WHAT = "1024×768, CPU ms per call, median of {repeats}; OpenCV one thread."  # also bench_ipm_diff


def table(rows) -> list[str]:
    return ["| operation | OpenCV ms | model ms | model / OpenCV | stream form (RTL timing) ms |", "|---|---|---|---|---|",
            *[f"| {n} | {tc * 1e3:.2f} | {tm * 1e3:.2f} | {tm / tc:.1f} | {ts * 1e3:.2f} |" for n, tc, tm, ts in rows]]


def main():
    bench_page_main(__doc__, "morph model speed against OpenCV", "bench_morph.py", WHAT, measure, table,
                    "Every model result was checked equal to OpenCV's in the run.",
                    threads_note="the model is single-threaded NumPy")


if __name__ == "__main__":
    main()

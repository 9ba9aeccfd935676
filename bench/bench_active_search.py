"""Speed of the active-search golden model against OpenCV, same run, one core.

    .venv/bin/python bench/bench_active_search.py [--repeats 20] [--out bench/results/active_search.md]

A EuRoC cam0 frame (752x480, ``../shared/data``; random texture without the data), 16
requests with square rectangles of S x S positions (11x11 signatures cut from the frame near
each rectangle, overlapping rectangles included). Peers on the same rectangles:

* ZNCC: ``cv2.matchTemplate(..., TM_CCOEFF_NORMED)`` (float32) + ``cv2.minMaxLoc`` per
  request against ``active_search.search_frame`` in ZNCC mode (integer Q2.14, best, second
  best, neighbours). The bench counts the requests whose best position agrees;
* SAD: OpenCV has no SAD score; its nearest, ``TM_SQDIFF`` + ``minMaxLoc``, against the
  model's SAD mode.

Also printed: the core's engine clocks for the same set (``active_search.engine_cycles``,
measured on the RTL) and what they mean at 150 MHz. OpenCV runs on one thread.
"""

from __future__ import annotations


from machine import machine_lines, median_times, speed_args, write_result

import cv2
import numpy as np

from tarmac.models import active_search as am
from tarmac.paths import DataNotFound, shared_data

SIDES = [8, 16, 24]
N_REQ = 16


def frame():
    try:
        files = sorted(shared_data("vo_euroc_v1_01_static/mav0/cam0/data").glob("*.png"))
        return cv2.imread(str(files[0]), cv2.IMREAD_GRAYSCALE), "EuRoC V1_01 cam0 " + files[0].name
    except (DataNotFound, IndexError):
        rng = np.random.default_rng(0)
        img = cv2.GaussianBlur(rng.integers(0, 256, (480, 752), dtype=np.uint8), (5, 5), 1.5)
        return img, "random texture (shared data absent)"


def requests(img, side, mode, seed=1):
    rng = np.random.default_rng(seed)
    h, w = img.shape
    reqs = []
    for k in range(N_REQ):
        if k % 4 == 3:                       # overlap the previous rectangle
            x0 = int(np.clip(reqs[-1].x0 + side // 3, 0, w - side - 10))
            y0 = int(np.clip(reqs[-1].y0 + side // 3, 0, h - side - 10))
        else:
            x0 = int(rng.integers(0, w - side - 10))
            y0 = int(rng.integers(0, h - side - 10))
        sx, sy = x0 + int(rng.integers(0, side)), y0 + int(rng.integers(0, side))
        reqs.append(am.Request(mode, x0, y0, side, side, img[sy:sy + 11, sx:sx + 11].copy()))
    return reqs


def cv_search(img, reqs, method):
    out = []
    for r in reqs:
        region = img[r.y0:r.y0 + r.ny + 10, r.x0:r.x0 + r.nx + 10]
        s = cv2.matchTemplate(region, r.sig, method)
        lo, hi, lo_at, hi_at = cv2.minMaxLoc(s)
        out.append(lo_at if method == cv2.TM_SQDIFF else hi_at)
    return out


def main():
    args = speed_args(__doc__, repeats=20)
    img, src = frame()
    rows = []
    for side in SIDES:
        zr, sr = requests(img, side, am.ZNCC), requests(img, side, am.SAD)
        agree = sum((r.x - q.x0, r.y - q.y0) == tuple(p) for r, q, p in
                    zip(am.search_frame(img, zr), zr, cv_search(img, zr, cv2.TM_CCOEFF_NORMED)))
        t = median_times([
            lambda: cv_search(img, zr, cv2.TM_CCOEFF_NORMED),
            lambda: am.search_frame(img, zr),
            lambda: cv_search(img, sr, cv2.TM_SQDIFF),
            lambda: am.search_frame(img, sr),
        ], args.repeats)
        clocks = sum(am.engine_cycles(r) for r in zr)
        rows.append((side, agree, clocks, *t))
    lines = ["# Active search golden model speed", "",
             f"Command: `.venv/bin/python bench/bench_active_search.py --repeats {args.repeats}` (from the "
             f"repository root); medians of {args.repeats} interleaved calls after a warm-up; {N_REQ} "
             f"requests of 11x11 signatures on {src} ({img.shape[1]}x{img.shape[0]}), every fourth "
             "rectangle overlapping the previous one.", "",
             "| positions per request | cv2 TM_CCOEFF_NORMED ms | model ZNCC ms | ratio | best agrees | "
             "cv2 TM_SQDIFF ms | model SAD ms | ratio | core engine clocks | at 150 MHz ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for side, agree, clocks, cz, mz, cs, ms in rows:
        lines.append(f"| {side}×{side} | {cz * 1e3:.2f} | {mz * 1e3:.2f} | {mz / cz:.2f} | {agree}/{N_REQ} | "
                     f"{cs * 1e3:.2f} | {ms * 1e3:.2f} | {ms / cs:.2f} | {clocks} | {clocks / 150e3:.2f} |")
    lines += ["", "Ratios are model time / OpenCV time (> 1: the model is slower). The model also returns the "
              "second-best score (outside the best's 3x3) and the four neighbour scores, which the OpenCV "
              "peer does not; ZNCC is exact integer Q2.14 (isqrt, integer division) against OpenCV's float32. "
              "\"best agrees\": requests whose best position is OpenCV's (ties and float rounding can differ). "
              "Core engine clocks: `engine_cycles` summed over the 16 ZNCC requests (one pixel operation per "
              "clock, after each rectangle has been captured).", ""]
    lines += machine_lines("the model is NumPy (vectorised per request)")
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

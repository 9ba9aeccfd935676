"""Speed of the census stereo model against cv2.StereoBM and cv2.StereoSGBM, same run.

    python bench/bench_census.py [--repeats 15] [--out bench/results/census.md]

All peers get the same rectified grey pair (Middlebury Reindeer, scaled to each size) and
the same D. OpenCV runs with one thread (``cv2.setNumThreads(1)``) like the single-threaded
Numba model; each figure is the median of ``--repeats`` calls after a warm-up, the peers'
calls interleaved so that a change of the machine's load hits all alike. Rows:

* ``census 5x5`` (the RTL core's default: no aggregation, sub-pixel, median) and
  ``census 9x7`` — what ``--backend model`` runs for the RTL settings;
* ``census 5x5 sgm2`` (model-only aggregation), next to ``cv2.StereoSGBM``.
"""

from __future__ import annotations


from machine import median_times, speed_args, write_with_footer  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.models.census import StereoConfig, stereo_model

CASES = [((640, 480), 64), ((640, 480), 128), ((1024, 768), 128)]


def pair(w, h):
    try:
        from tarmac.paths import shared_data

        d = shared_data("stereo_middlebury/reindeer_2005_half")
        left = cv2.imread(str(d / "view1.png"), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(str(d / "view5.png"), cv2.IMREAD_GRAYSCALE)
        src = "Middlebury Reindeer (half size, scaled)"
    except Exception:  # no data: the speed barely depends on the content
        rng = np.random.default_rng(0)
        left = cv2.GaussianBlur(rng.integers(0, 256, (555, 671), dtype=np.uint8), (5, 5), 1.5)
        right = np.roll(left, -20, axis=1)
        src = "random blurred texture, shifted (shared data absent)"
    return (cv2.resize(left, (w, h), interpolation=cv2.INTER_AREA),
            cv2.resize(right, (w, h), interpolation=cv2.INTER_AREA), src)



def main():
    args = speed_args(__doc__, repeats=15)
    rows, src = [], ""
    for (w, h), D in CASES:
        left, right, src = pair(w, h)
        bm = cv2.StereoBM_create(numDisparities=D, blockSize=9)
        sg = cv2.StereoSGBM_create(0, D, 5, P1=200, P2=800, disp12MaxDiff=1, uniquenessRatio=10)
        c55 = StereoConfig(disparities=D, window=(5, 5))
        c97 = StereoConfig(disparities=D, window=(9, 7))
        sgm = StereoConfig(disparities=D, aggregation="sgm", paths=2)
        t = median_times([lambda: bm.compute(left, right), lambda: stereo_model(left, right, c55),
                          lambda: stereo_model(left, right, c97), lambda: sg.compute(left, right),
                          lambda: stereo_model(left, right, sgm)], args.repeats)
        rows.append((f"{w}×{h}", D, *t))
    lines = [
        "# census stereo golden model speed",
        "",
        f"Command: `python bench/bench_census.py --repeats {args.repeats}`; median of {args.repeats} calls "
        "after a warm-up, the peers' calls interleaved.",
        "",
        "| size | D | StereoBM 9x9 ms | census 5x5 ms | 5x5 / BM | census 9x7 ms | 9x7 / BM | StereoSGBM ms | "
        "census sgm2 ms | sgm2 / SGBM |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for size, D, tb, t5, t9, tsg, tsgm in rows:
        lines.append(f"| {size} | {D} | {tb * 1e3:.1f} | {t5 * 1e3:.1f} | {t5 / tb:.2f} | {t9 * 1e3:.1f} | "
                     f"{t9 / tb:.2f} | {tsg * 1e3:.1f} | {tsgm * 1e3:.1f} | {tsgm / tsg:.2f} |")
    write_with_footer(lines, args.out, f"* pair: {src}")


if __name__ == "__main__":
    main()

"""Speed of the warp golden model against cv2.warpPerspective, on one core.

    python bench/bench_warp.py [--repeats 30] [--out bench/results/warp.md]

Peers, measured in the same run on the same frames and homographies (a 5° rotation with 5 %
zoom, and a bird's-eye keystone of a 30° pitch):

* ``cv2.warpPerspective`` INTER_LINEAR, BORDER_CONSTANT (OpenCV's fixed-point bilinear path,
  1/32 px interpolation table);
* ``warp_model`` (Numba, bit-exact with the RTL): one fused kernel per row — the row's
  certainly-filled, clean and edge pixels found exactly from the linear forms of X, Y, D,
  the clean ones' source points (exact float64, vectorised; the reciprocal once per row when
  ``D`` is constant along it) and their bilinear sum straight from the frame's bytes (two
  unaligned 16-bit loads per pixel, the next row's source lines prefetched), no table of
  words or quads; for comparison the two stages apart, as the RTL tests use them
  (``warp_words``: the generator's words; ``remap_model``: the back end on those words) and
  the generator's pixel-by-pixel integer reference kernel (``warp_words_reference``).

The third homography (a 5 % perspective term along both axes) has its horizon oblique to the
rows, so ``D`` changes along every row: the model's general path.

OpenCV is limited to one thread (``cv2.setNumThreads(1)``) since the model is single threaded;
each figure is the median of ``--repeats`` calls after a warm-up, the peers' calls interleaved.
Times are the calling thread's CPU time (``time.thread_time``): on a machine shared by many
jobs the wall time of a 10 ms call includes other jobs' time slices and that of a 1 ms call
mostly does not, which biases a wall-clock ratio; the wall-clock medians are reported too.
"""

from __future__ import annotations

import time

from machine import median_times, speed_args, write_with_footer  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.geometry.homography import rotation_about, tilt
from tarmac.models.remap import remap_model
from tarmac.models.warp import quantize, warp_model, warp_words, warp_words_reference

SIZES = [(640, 480), (1024, 768)]


def frames(w, h):
    try:
        from tarmac.paths import shared_data

        img = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_COLOR)
        img = cv2.resize(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), (w, h), interpolation=cv2.INTER_AREA)
        source = "homography_oxford_graf img1 (scaled)"
    except Exception:
        rng = np.random.default_rng(0)
        img = cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (7, 7), 2)
        source = "random blurred texture (shared data absent)"
    return np.ascontiguousarray(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)), np.ascontiguousarray(img), source



def main():
    args = speed_args(__doc__, repeats=30)
    rows, source = [], ""
    for w, h in SIZES:
        mono, rgb, source = frames(w, h)
        c = ((w - 1) / 2, (h - 1) / 2)
        hs = {"rotation 5°": rotation_about(c, np.radians(5), 1.05),
              "bird's eye 30°": tilt((w, h), np.radians(-30), f=w),
              # a horizon not parallel to the rows (D varies along each row: the general path)
              "perspective, rolled": rotation_about(c, np.radians(5), 1.05)
              @ np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3 / w, 0.15 / h, 1.0]])}
        for hname, H in hs.items():
            co = quantize(H, (w, h))
            words = warp_words(co)
            for kind, img in (("mono8", mono), ("RGB888", rgb)):
                t_cv, t_model, t_words, t_remap, t_ref = median_times([
                    lambda: cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT),
                    lambda: warp_model(img, co),
                    lambda: warp_words(co),
                    lambda: remap_model(img, words),
                    lambda: warp_words_reference(co),
                ], args.repeats, clock=time.thread_time)
                w_cv, w_model = median_times([
                    lambda: cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT),
                    lambda: warp_model(img, co)], args.repeats, clock=time.perf_counter)
                rows.append((f"{w}×{h}", hname, kind, t_cv, t_model, t_words, t_remap, t_ref, w * h, w_model / w_cv))
    lines = [
        "# warp golden model speed",
        "",
        f"Command: `python bench/bench_warp.py --repeats {args.repeats}` (from `bench/`); median of {args.repeats} "
        "calls after a warm-up, the peers' calls interleaved.",
        "",
        "CPU time per call (ms):",
        "",
        "| size | homography | format | cv2.warpPerspective | model (fused) | coordinates alone (`warp_words`) | same, integer reference kernel | remap alone (`remap_model`) | model Mpx/s | model / cv2 | same, wall clock |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for size, hname, kind, tc, tm, tw, tr, tref, n, wall in rows:
        lines.append(f"| {size} | {hname} | {kind} | {tc * 1e3:.2f} | {tm * 1e3:.2f} | {tw * 1e3:.2f} | {tref * 1e3:.2f} | {tr * 1e3:.2f} | "
                     f"{n / tm / 1e6:.0f} | {tm / tc:.2f} | {wall:.2f} |")
    write_with_footer(lines, args.out, f"* frames: {source}")


if __name__ == "__main__":
    main()

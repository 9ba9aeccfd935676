"""Speed of the remap golden model against cv2.remap, on one core.

    /work/venv/bin/python bench/bench_remap.py [--repeats 50] [--out bench/results/remap.md]

Peers, measured in the same run on the same frames and maps (a lens undistortion,
k1 = −0.28 as the OpenCV chessboard camera, output camera = input camera):

* ``cv2.remap`` with float maps (CV_32FC1), INTER_LINEAR, BORDER_REPLICATE;
* ``cv2.remap`` with the fixed-point maps of ``cv2.convertMaps`` (CV_16SC2 + 1/32 px
  interpolation table) — OpenCV's own "table" form, the fair peer of a coefficient table;
* ``remap_model`` (Numba, integer arithmetic, bit-exact with the RTL).

OpenCV is limited to one thread (``cv2.setNumThreads(1)``) since the model is single
threaded; each figure is the median of ``--repeats`` calls after a warm-up, the peers'
calls interleaved.
"""

from __future__ import annotations


from machine import median_times, speed_args, write_with_footer  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.models.remap import encode_maps, remap_model

SIZES = [(640, 480), (1024, 768)]


def lens_maps(w, h):
    f = 0.84 * w  # the chessboard camera: f ≈ 534 px at 640 px width
    K = np.array([[f, 0, w / 2 + 2.2], [0, f, h / 2 - 5.5], [0, 0, 1]])
    d = np.array([-0.28, 0.034, 0.0011, -0.0001, 0.138])
    return cv2.initUndistortRectifyMap(K, d, None, K, (w, h), cv2.CV_32FC1)


def test_frames(w, h):
    """A real chessboard view scaled to the size when the shared data is here, else texture."""
    try:
        from tarmac.paths import shared_data

        base = shared_data("calib_chessboard_opencv_stereo/images")
        views = [cv2.imread(str(base / f"left0{i}.jpg"), cv2.IMREAD_GRAYSCALE) for i in (1, 2, 3)]
        views = [cv2.resize(v, (w, h), interpolation=cv2.INTER_LINEAR) for v in views]
        source = "calib_chessboard_opencv_stereo left01..03 (scaled)"
    except Exception:  # no data: the speed does not depend on the content
        rng = np.random.default_rng(0)
        views = [cv2.GaussianBlur(rng.integers(0, 256, (h, w), dtype=np.uint8), (7, 7), 2) for _ in range(3)]
        source = "random blurred texture (shared data absent)"
    return views[0], np.ascontiguousarray(np.dstack(views)), source



def main():
    args = speed_args(__doc__, repeats=50)
    rows = []
    source = ""
    for w, h in SIZES:
        mx, my = lens_maps(w, h)
        m1, m2 = cv2.convertMaps(mx, my, cv2.CV_16SC2)
        table, _ = encode_maps(mx, my)
        mono, rgb, source = test_frames(w, h)
        for kind, img in (("mono8", mono), ("RGB888", rgb)):
            t_float, t_fixed, t_model = median_times([
                lambda: cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
                lambda: cv2.remap(img, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
                lambda: remap_model(img, table),
            ], args.repeats)
            rows.append((f"{w}×{h}", kind, t_float, t_fixed, t_model, w * h))
    lines = [
        "# remap golden model speed",
        "",
        f"Command: `python bench/bench_remap.py --repeats {args.repeats}`; median of {args.repeats} calls after a warm-up, "
        "the three peers' calls interleaved.",
        "",
        "| size | format | cv2.remap float maps ms | cv2.remap fixed maps ms | model ms | model Mpx/s | model / float | model / fixed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for size, kind, tf, tx, tm, n in rows:
        lines.append(f"| {size} | {kind} | {tf * 1e3:.2f} | {tx * 1e3:.2f} | {tm * 1e3:.2f} | {n / tm / 1e6:.0f} | "
                     f"{tm / tf:.2f} | {tm / tx:.2f} |")
    write_with_footer(lines, args.out, f"* frames: {source}; maps: lens undistortion k1 = −0.28, f = 0.84·W")


if __name__ == "__main__":
    main()

"""Quantisation error of the warp model against float references (the thesis's Fig. 5.10).

    python bench/warp_quality.py [--out bench/results/warp_quality.md]   (from bench/)

1. Coordinate error: the core's source point (1/1024 px, before the word's 1/64 rounding)
   against float64 ``H⁻¹ p`` over whole 1024×768 output frames, 8 random homographies of each
   kind (rotation, perspective, bird's eye), every pixel whose source lies in the image.
2. Pixel error on real images (Oxford graf, its published H1to2p / H1to3p; the chessboard
   view under a bird's-eye tilt) against ``cv2.warpPerspective`` INTER_LINEAR with the same
   float H, against an exact float64 bilinear at the float source point, and — for contrast —
   the thesis's truncated coordinates (nearest-lower neighbour, Fig. 5.11) against the same
   float64 bilinear. Pixels counted: source at least 1 px inside the image and within a
   512-line cache's reach (the model runs with N_LINES = 512 here so the reach never decides).
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np
from machine import write_result  # bench/machine.py: scripts run from bench/

from tarmac.geometry import homography as g
from tarmac.models import warp as wm
from tarmac.paths import shared_data


def bilinear(img, xs, ys):
    x0, y0 = np.floor(xs).astype(int), np.floor(ys).astype(int)
    fx, fy = xs - x0, ys - y0
    x1, y1 = np.minimum(x0 + 1, img.shape[1] - 1), np.minimum(y0 + 1, img.shape[0] - 1)
    f = img.astype(np.float64)
    return ((f[y0, x0] * (1 - fx) + f[y0, x1] * fx) * (1 - fy) + (f[y1, x0] * (1 - fx) + f[y1, x1] * fx) * fy)


def coordinate_errors():
    rng = np.random.default_rng(11)
    size = (1024, 768)
    rows = []
    for kind in ("rotation", "perspective", "birdseye"):
        worst, sq, n = 0.0, 0.0, 0
        for _ in range(8):
            H = g.random_homography(kind, size, rng)
            xs, ys, ok = wm.source_points(wm.quantize(H, size))
            ex, ey, _ = wm.exact_points(H, size)
            m = ok & (ex >= 0) & (ex <= size[0] - 1) & (ey >= 0) & (ey <= size[1] - 1)
            e = np.maximum(np.abs(xs - ex), np.abs(ys - ey))[m]
            worst, sq, n = max(worst, e.max()), sq + (e ** 2).sum(), n + e.size
        rows.append((kind, worst, np.sqrt(sq / n), n))
    return rows


def pixel_errors():
    graf = shared_data("homography_oxford_graf/graf")
    img1 = cv2.imread(str(graf / "img1.png"), cv2.IMREAD_GRAYSCALE)
    chess = cv2.imread(str(shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")), cv2.IMREAD_GRAYSCALE)
    cases = [("graf img1, H1to2p", img1, np.loadtxt(graf / "H1to2p")),
             ("graf img1, H1to3p", img1, np.loadtxt(graf / "H1to3p")),
             ("chessboard left01, bird's-eye tilt 30°", chess, g.tilt((640, 480), np.radians(-30), f=700))]
    rows = []
    for name, img, H in cases:
        size = (img.shape[1], img.shape[0])
        out = wm.warp_model(img, H, n_lines=512).astype(np.float64)
        ref = cv2.warpPerspective(img, H, size, flags=cv2.INTER_LINEAR).astype(np.float64)
        ex, ey, D = wm.exact_points(H, size)
        m = (D > 0) & (ex >= 1) & (ex <= size[0] - 2) & (ey >= 1) & (ey <= size[1] - 2)
        dy = np.floor(ey) - np.arange(size[1])[:, None]
        m &= (dy >= -255) & (dy <= 254)
        exact = np.zeros_like(out)
        exact[m] = bilinear(img, ex[m], ey[m])
        trunc = np.zeros_like(out)
        trunc[m] = img[np.floor(ey[m]).astype(int), np.floor(ex[m]).astype(int)]
        d_cv, d_ex, d_tr = (np.abs(a - b)[m] for a, b in ((out, ref), (out, exact), (trunc, exact)))
        d_cvx = np.abs(ref - exact)[m]
        rows.append((name, int(m.sum()), d_cv.max(), d_cv.mean(), (d_cv == 0).mean(), d_ex.max(), d_ex.mean(),
                     d_cvx.max(), d_cvx.mean(), d_tr.max(), d_tr.mean()))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out")
    args = ap.parse_args()
    lines = ["# warp quality against float references", "",
             "Command: `python bench/warp_quality.py` (from `bench/`).", "",
             "## Source-point error of the fixed-point division (1024×768, 8 homographies per kind)", "",
             "| kind | worst \\|Δ\\| px (max of both axes) | RMS px | pixels |", "|---|---|---|---|"]
    for kind, worst, rms, n in coordinate_errors():
        lines.append(f"| {kind} | {worst:.5f} | {rms:.5f} | {n} |")
    lines += ["", "The word then rounds the point to 1/64 px (≤ 1/128 px more per axis).", "",
              "## Pixel error on real images", "",
              "| image, H | pixels | \\|model − cv2\\| max | mean | equal | \\|model − float bilinear\\| max | mean | "
              "\\|cv2 − float bilinear\\| max | mean | \\|truncated − float bilinear\\| max | mean |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in pixel_errors():
        lines.append(f"| {r[0]} | {r[1]} | {r[2]:.0f} | {r[3]:.3f} | {100 * r[4]:.1f} % | {r[5]:.2f} | {r[6]:.3f} | "
                     f"{r[7]:.2f} | {r[8]:.3f} | {r[9]:.0f} | {r[10]:.2f} |")
    text = "\n".join(lines) + "\n"
    write_result(text, args.out)


if __name__ == "__main__":
    main()

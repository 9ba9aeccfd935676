"""Quality of the Harris core against a float reference, and of BRIEF against ORB.

    .venv/bin/python bench/harris_quality.py [--out bench/results/harris_quality.md]

1. Tile points: the fixed-point core (model == RTL) against the float computation with the
   same kernels (``harris.float_response``), per-tile argmax with the same tiles: the share of
   tiles whose point is the same within 1 px (Chebyshev), with the float Gaussian of the
   thesis (0.0751 / 0.1238 / 0.2042) and with the integer mask / 128 (rounding alone).
2. Response quantization error (thesis Fig. 5.26): |256 R - R_float| over the inner pixels,
   relative to max |R_float| of the image, max and mean, and the same in units of the
   core's response LSB.
3. BRIEF on the Oxford graf pairs (img1 -> img2, img1 -> img3) with their ground-truth
   homographies: Harris points (4 best per 64x64 tile after 3x3 NMS), BRIEF-256 and -128,
   cross-checked Hamming matching; a match is correct when H maps the first point within
   3 px of the second. Next to OpenCV ORB (500 features, oriented BRIEF, same matcher). The
   detector's repeatability (share of points of img1 with a point of img2 within 3 px of
   their mapping, among those mapped inside img2) separates detector and descriptor.
"""

from __future__ import annotations

import argparse

from machine import machine_line, write_result

import cv2
import numpy as np

from tarmac.models import harris as hm
from tarmac.models.brief_eval import harris_points, match_pair, orb_pair
from tarmac.models.window import inner_mask
from tarmac.paths import shared_data

IMAGES = ["homography_oxford_graf/graf/img1.png", "homography_oxford_graf/graf/img3.png",
          "ir_vis_roadscene/ir/FLIR_00006.jpg", "ir_vis_roadscene/vis/FLIR_00006.jpg",
          "ir_vis_tno/ir", "vo_kitti06_frames"]


def first_image(rel):
    p = shared_data(rel)
    if p.is_dir():
        p = sorted(q for q in p.rglob("*") if q.suffix.lower() in (".png", ".jpg", ".bmp", ".tif"))[0]
    return p, cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)


def agreement(img, tile_log2, mask):
    a = hm.tile_best(hm.response(img), tile_log2)
    b = hm.float_tile_best(hm.float_response(img, mask=mask), tile_log2)
    idx = a.in_frame()
    ok = (np.abs(a.x[idx] - b.x[idx]) <= 1) & (np.abs(a.y[idx] - b.y[idx]) <= 1)
    return int(ok.sum()), len(idx)


def repeatability(img1, img2, h, px=3.0):
    p1 = harris_points(img1).astype(float)
    p2 = harris_points(img2).astype(float)
    q = h @ np.vstack([p1.T, np.ones(len(p1))])
    q = (q[:2] / q[2]).T
    hh, ww = img2.shape
    inside = (q[:, 0] >= 0) & (q[:, 1] >= 0) & (q[:, 0] < ww) & (q[:, 1] < hh)
    d = np.hypot(q[inside, None, 0] - p2[None, :, 0], q[inside, None, 1] - p2[None, :, 1]).min(axis=1)
    return float((d <= px).mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out")
    args = ap.parse_args()
    lines = ["# Harris quality against float, BRIEF against ORB", "",
             "Command: `.venv/bin/python bench/harris_quality.py` (from `bench/`). " + machine_line(), "",
             "## Tile points: fixed point vs float, same kernels and tiles", "",
             "| image | size | tiles 128: same within 1 px (thesis float mask) | (mask/128) | tiles 32 (thesis mask) | (mask/128) | max rel. error (thesis mask) | max rel. error (mask/128) | mean rel. error (mask/128) | max error in R LSB (mask/128) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    tot = np.zeros(8)
    for rel in IMAGES:
        p, img = first_image(rel)
        cells = []
        for tl in (7, 5):
            for mask in (hm.FLOAT_GAUSS, hm.GAUSS / 128.0):
                s, n = agreement(img, tl, mask)
                cells.append(f"{s}/{n} ({100 * s / n:.1f} %)")
                k = (0 if tl == 7 else 4) + (0 if mask is hm.FLOAT_GAUSS else 2)
                tot[k] += s
                tot[k + 1] += n
        r = hm.response(img).astype(np.float64)
        inner = inner_mask(*img.shape, 2)
        e_t = np.abs(256 * r - hm.float_response(img))[inner]
        rf = hm.float_response(img, mask=hm.GAUSS / 128.0)
        e = np.abs(256 * r - rf)[inner]
        top = np.abs(rf).max()
        lines.append(f"| {p.parent.name}/{p.name} | {img.shape[1]}×{img.shape[0]} | {cells[0]} | {cells[1]} | "
                     f"{cells[2]} | {cells[3]} | {e_t.max() / np.abs(hm.float_response(img)).max():.2e} | "
                     f"{e.max() / top:.2e} | {e.mean() / top:.2e} | {e.max() / 256:.0f} |")
    lines.append(f"| **all** | | {100 * tot[0] / tot[1]:.1f} % | {100 * tot[2] / tot[3]:.1f} % | "
                 f"{100 * tot[4] / tot[5]:.1f} % | {100 * tot[6] / tot[7]:.1f} % | | | | |")
    lines += ["", "Relative error = |256 R - R_float| / max |R_float| over the pixels of the image "
              "(256: the core's M is 16x smaller than the float one). With the thesis's float mask the "
              "integer mask's gain (130/128 = 1.0156, squared in det and trace^2) dominates (about 3 %); "
              "with the same mask /128 what is left is the rounding of A, B, C and of k T^2.", "",
              "## BRIEF matching on graf (ground-truth homography, 3 px)", "",
              "| pair | method | points | matches (cross-check) | correct | precision | detector repeatability |",
              "|---|---|---|---|---|---|---|"]
    d = shared_data("homography_oxford_graf/graf")
    i1 = cv2.imread(str(d / "img1.png"), 0)
    for n in (2, 3):
        i2 = cv2.imread(str(d / f"img{n}.png"), 0)
        h = np.loadtxt(d / f"H1to{n}p")
        rep = repeatability(i1, i2, h)
        for bits in (256, 128):
            m = match_pair(i1, i2, h, bits)
            lines.append(f"| 1→{n} | Harris tiles + BRIEF-{bits} (model) | {m['points'][0]} / {m['points'][1]} | "
                         f"{m['matches']} | {m['correct']} | {m['precision']:.2f} | {rep:.2f} |")
        o = orb_pair(i1, i2, h)
        lines.append(f"| 1→{n} | OpenCV ORB 500 | {o['points'][0]} / {o['points'][1]} | {o['matches']} | "
                     f"{o['correct']} | {o['precision']:.2f} | |")
    lines += ["", "BRIEF here is the plain, unoriented descriptor of the thesis (§2.10.2) on 25×25 patches; "
              "ORB adds FAST points with a scale pyramid and orientation, which graf's viewpoint change "
              "(about 20° and 30°) rewards. The precision gap is the price of the hardware-friendly choice."]
    text = "\n".join(lines) + "\n"
    write_result(text, args.out)


if __name__ == "__main__":
    main()

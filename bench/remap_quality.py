"""Quality figures of the remap golden model on OpenCV's stereo chessboard set.

    /work/venv/bin/python bench/remap_quality.py [--out bench/results/remap_quality.md]

The same measurements as ``tests/calib/test_remap_quality.py`` (which asserts bounds on
them), printed in full for the datasheet:

1. model vs exact float64 bilinear and vs ``cv2.remap`` (INTER_LINEAR, BORDER_REPLICATE)
   with the same float maps (our calibration of the 13 left views, output camera = input);
2. chessboard straightness before / after correction (RMS distance of the inner corners
   from the best line through each board row and column);
3. rectified stereo pairs: vertical offset of matching corners, raw vs rectified.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from tarmac.calib.calibrate import calibrate_camera, calibrate_stereo, read_gray_images
from tarmac.calib.quality import bilinear_float, row_alignment, straightness
from tarmac.calib.tables import undistort_maps, undistort_table
from tarmac.models.remap import FILL_WORD, remap_model
from tarmac.paths import shared_data

BOARD = (9, 6)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", help="also write the result as Markdown to this file")
    args = ap.parse_args()
    folder = shared_data("calib_chessboard_opencv_stereo/images")
    left, ln = read_gray_images(sorted(folder.glob("left*.jpg")))
    right, rn = read_gray_images(sorted(folder.glob("right*.jpg")))
    cal, rep = calibrate_camera(left, BOARD, 25.0, names=ln)
    mx, my = undistort_maps(cal)
    table, stats = undistort_table(cal)
    inside = table != FILL_WORD
    out = ["# remap golden model quality (calib_chessboard_opencv_stereo)", "",
           "Command: `python bench/remap_quality.py`", "",
           f"Calibration of the 13 left views: RMS {rep.rms:.3f} px; table 640×480, dy {stats['dy_min']} … "
           f"{stats['dy_max']}, fill {stats['filled']} px.", "",
           "## 1. Model vs float references (same float maps, all in-frame pixels)", "",
           "| image | max \\|model − float64\\| | mean | max \\|model − cv2.remap\\| | mean | equal to cv2 |",
           "|---|---|---|---|---|---|"]
    corrected = []
    agg = []
    for img, name in zip(left, ln):
        o = remap_model(img, table)
        corrected.append(o)
        ef = np.abs(o - bilinear_float(img, mx, my))[inside]
        ec = np.abs(o.astype(int) - cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE))[inside]
        agg.append((ef.max(), ef.mean(), ec.max(), ec.mean(), (ec == 0).mean()))
        out.append(f"| {Path(name).name} | {ef.max():.3f} | {ef.mean():.3f} | {ec.max()} | {ec.mean():.4f} | "
                   f"{100 * (ec == 0).mean():.2f} % |")
    a = np.array(agg)
    out.append(f"| **all** | {a[:, 0].max():.3f} | {a[:, 1].mean():.3f} | {int(a[:, 2].max())} | {a[:, 3].mean():.4f} | "
               f"{100 * a[:, 4].mean():.2f} % |")
    ecf = [np.abs(cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
                  - bilinear_float(img, mx, my))[inside] for img in left]
    out += ["", f"For reference, `cv2.remap` INTER_LINEAR itself against float64 bilinear: max "
            f"{max(e.max() for e in ecf):.3f}, mean {np.mean([e.mean() for e in ecf]):.3f} levels."]
    nn = [cv2.remap(img, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE) for img in left]
    en = [np.abs(n_ - bilinear_float(img, mx, my))[inside] for n_, img in zip(nn, left)]
    out += ["", "Without interpolation (thesis Fig. 5.3: nearest neighbour, `cv2.remap` INTER_NEAREST) the same",
            f"comparison with float64 bilinear gives max {max(e.max() for e in en):.1f}, mean "
            f"{np.mean([e.mean() for e in en]):.3f} levels."]
    out += ["", "## 2. Straight lines (RMS distance of corners from row/column lines, px)", "",
            "The leave-one-out column corrects each view with a calibration made from the other 12 views,",
            "so that the view being measured did not take part in its own calibration.", "",
            "| image | distorted | corrected | corrected, leave-one-out | nearest neighbour |", "|---|---|---|---|---|"]
    sb, sa, so, sn = [], [], [], []
    for i, (img, o, name) in enumerate(zip(left, corrected, ln)):
        others = [v for j, v in enumerate(left) if j != i]
        cal_o, _ = calibrate_camera(others, BOARD, 25.0)
        t_o, _ = undistort_table(cal_o)
        b, c, d = straightness(img, BOARD), straightness(o, BOARD), straightness(remap_model(img, t_o), BOARD)
        sb.append(b)
        sa.append(c)
        so.append(d)
        e = straightness(nn[i], BOARD)
        sn.append(e)
        out.append(f"| {Path(name).name} | {b:.3f} | {c:.3f} | {d:.3f} | {e:.3f} |")
    out.append(f"| **mean** | {np.mean(sb):.3f} | {np.mean(sa):.3f} | {np.mean(so):.3f} | {np.mean(sn):.3f} |")
    cal_l, cal_r, srep = calibrate_stereo(left, right, BOARD, 25.0, left_names=ln, right_names=rn)
    tl, _ = undistort_table(cal_l, rectify=True)
    tr, _ = undistort_table(cal_r, rectify=True)
    raw, rect = [], []
    out += ["", f"## 3. Rectified stereo pairs (stereo RMS {srep['stereo_rms']:.3f} px, baseline "
            f"{srep['baseline_mm']:.1f} mm)", "",
            "| pair | raw mean \\|Δy\\| | rectified mean \\|Δy\\| | rectified max \\|Δy\\| |", "|---|---|---|---|"]
    for a_, b_, n in zip(left, right, ln):
        d0 = row_alignment(a_, b_, BOARD)
        d1 = row_alignment(remap_model(a_, tl), remap_model(b_, tr), BOARD)
        raw.append(d0)
        rect.append(d1)
        out.append(f"| {Path(n).name[4:6]} | {np.abs(d0).mean():.2f} | {np.abs(d1).mean():.3f} | {np.abs(d1).max():.3f} |")
    raw, rect = np.abs(np.concatenate(raw)), np.abs(np.concatenate(rect))
    out.append(f"| **all {rect.size} corners** | {raw.mean():.2f} | {rect.mean():.3f} | {rect.max():.3f} "
               f"(95 %: {np.percentile(rect, 95):.3f}) |")
    text = "\n".join(out) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()

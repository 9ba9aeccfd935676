"""Depth error of the census stereo core on the synthetic airport scenes (exact ground truth).

    python bench/census_scene_depth.py [--frames 3] [--scale 0.5] [--out bench/results/census_scene_depth.md]

The scene generator's stereo pair (``vis`` and ``vis_right``, same lens and orientation,
``baseline`` apart along the camera x axis) is rendered at a few points of the taxi route.
Both views are undistorted by the remap model (same camera matrix: the pair is then
rectified), the ground-truth depth of the left view is carried through the same map
(nearest sample), and each matcher's disparity d gives depth ``Z = f·B / d``. Per band of
true depth: density (valid outputs among pixels with a surface), median absolute depth error,
median relative error, and the bad-pixel rate in disparity (|d − f·B/Z| > 1 px or invalid).
cv2.StereoBM and cv2.StereoSGBM run on the same images in the same run.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from machine import write_result  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.calib.tables import undistort_maps, undistort_table
from tarmac.models.census import StereoConfig, stereo_model
from tarmac.models.remap import remap_model
from tarmac.scene.generate import generate_sequence
from tarmac.scene.sequence import load_sequence

BANDS = [(1.5, 5), (5, 10), (10, 20), (20, 40), (40, 80)]


def grey(bgr):
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)


def pairs(frames: int, scale: float, baseline: float, seed: int):
    with tempfile.TemporaryDirectory() as tmp:
        out = []
        for k in range(frames):
            root = Path(tmp) / f"s{k}"
            generate_sequence(root, preset="clear", frames=1, seed=seed, scale=scale, progress=False,
                              cameras=("vis", "vis_right"), baseline=baseline, start=8.0 + 9.0 * k)
            seq = load_sequence(root)
            cal = seq.calib["vis"]
            table, _ = undistort_table(cal, n_lines=512, allow_reach_fill=True)
            mx, my = undistort_maps(cal)
            left = remap_model(grey(seq.vis(0)), table, n_lines=512)
            right = remap_model(grey(seq.vis_right(0)), table, n_lines=512)
            depth = cv2.remap(seq.truth(0, "vis").depth.astype(np.float32), mx, my, cv2.INTER_NEAREST,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)
            out.append((left, right, depth, float(cal.camera_matrix[0, 0])))
        return out


def evaluate(data, D, baseline, matchers):
    rows = []
    for name, fn, census in matchers:
        acc = {b: [] for b in BANDS}
        for left, right, depth, f in data:
            d = fn(left, right)
            valid = d > 0 if census else d > 0  # BM/SGBM: negative invalid, 0 = infinitely far
            disp = np.where(valid, d / 16.0, 0.0)
            z = np.where(valid, f * baseline / np.maximum(disp, 1e-6), 0.0)
            dgt = np.where(depth > 0, f * baseline / np.maximum(depth, 1e-6), 0.0)
            m = np.zeros_like(valid)
            m[8:-8, D + 8:-8] = True
            for lo, hi in BANDS:
                sel = m & (depth >= lo) & (depth < hi)
                acc[(lo, hi)].append((sel, valid, z, depth, disp, dgt))
        for band in BANDS:
            sel = np.concatenate([a[0].ravel() for a in acc[band]])
            if sel.sum() == 0:
                continue
            val = np.concatenate([a[1].ravel() for a in acc[band]])[sel]
            z = np.concatenate([a[2].ravel() for a in acc[band]])[sel]
            zt = np.concatenate([a[3].ravel() for a in acc[band]])[sel]
            dd = np.concatenate([a[4].ravel() for a in acc[band]])[sel]
            dt = np.concatenate([a[5].ravel() for a in acc[band]])[sel]
            err = np.abs(z[val] - zt[val])
            bad = (~val) | (np.abs(dd - dt) > 1.0)
            rows.append((name, band, int(sel.sum()), 100 * val.mean(),
                         float(np.median(err)) if err.size else float("nan"),
                         100 * float(np.median(err / zt[val])) if err.size else float("nan"), 100 * bad.mean()))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--baseline", type=float, default=0.3)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out")
    args = ap.parse_args()
    D = 64
    data = pairs(args.frames, args.scale, args.baseline, args.seed)
    h, w = data[0][0].shape
    f = data[0][3]
    matchers = [("cv2.StereoBM 9x9", lambda L, R: cv2.StereoBM_create(D, 9).compute(L, R), False),
                ("cv2.StereoSGBM 5x5", lambda L, R: cv2.StereoSGBM_create(0, D, 5, P1=200, P2=800, disp12MaxDiff=1,
                                                                           uniquenessRatio=10).compute(L, R), False)]
    for label, cfg in (("census 5x5 (RTL)", StereoConfig(disparities=D, window=(5, 5))),
                       ("census 9x7 (RTL)", StereoConfig(disparities=D, window=(9, 7))),
                       ("census 5x5 + SGM path (RTL)", StereoConfig(disparities=D, window=(5, 5), aggregation="sgm", paths=1)),
                       ("census 5x5 + SGM 2 paths (model)", StereoConfig(disparities=D, window=(5, 5), aggregation="sgm", paths=2))):
        matchers.append((label, (lambda c: lambda L, R: stereo_model(L, R, c))(cfg), True))
    rows = evaluate(data, D, args.baseline, matchers)
    lines = ["# census stereo: depth error on the synthetic airport scenes", "",
             f"Command: `python bench/census_scene_depth.py --frames {args.frames} --scale {args.scale} "
             f"--baseline {args.baseline}`: {args.frames} clear-weather frames of the taxi route "
             f"(seed {args.seed}), {w}×{h}, f = {f:.0f} px, baseline {args.baseline} m, D = {D} "
             f"(nearest depth reachable {f * args.baseline / (D - 1):.2f} m); the left {D} + 8 columns "
             "and an 8 px frame excluded.", "",
             "| matcher | true depth (m) | pixels | density % | median abs error (m) | median rel. error % | "
             "bad % (disparity > 1 px off or invalid) |",
             "|---|---|---|---|---|---|---|"]
    for name, (lo, hi), n, dens, mae, rel, bad in rows:
        lines.append(f"| {name} | {lo:g}–{hi:g} | {n} | {dens:.0f} | {mae:.2f} | {rel:.1f} | {bad:.1f} |")
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

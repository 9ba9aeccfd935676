"""Quality of the CLAHE model against the float Zuiderveld reference, OpenCV beside it, and
the clip-limit pictures of the datasheet (as the thesis's Fig. 5.8).

    .venv/bin/python bench/clahe_quality.py [--out bench/results/clahe_quality.md] [--img docs/cores/img]

Frames: the three 1024x768 CSQ frames and the 640x512 Duo Pro R frame of
``shared/data/thermal_raw16``. All three equalisers get the same 10-bit pre-histogram values
(the model's steady-state scope: 10 bits from the frame maximum's MSB) and the same tile
grid (256x256) and clip factor; the model's output is its steady-state frame (the frame
sent three times, :func:`tarmac.models.clahe.clahe_image`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from tarmac.models.clahe import BINS, ClaheModel, _build, _histograms, clahe_image, clip_factor, grid, msb_shift, prehist
from tarmac.models.clahe_ref import opencv_clahe, quality, zuiderveld
from tarmac.paths import shared_data

CLIPS = [(0, 1), (50, 8), (50, 64), (100, 255)]


def load():
    base = shared_data("thermal_raw16")
    out = [(f"CSQ frame {i}", cv2.imread(str(base / f"thermimage_csq1024_frame0000{i}.png"), -1)) for i in (1, 2, 3)]
    out.append(("Duo Pro R", cv2.imread(str(base / "flirpy_duopror_radiometric.png"), -1)))
    return out


def per_tile(frame, c, tile=256):
    """Each pixel through its own tile's LUT (no interpolation): the thesis's Fig. 5.7 (b)."""
    h, w = frame.shape
    ntx, nty = grid(w, h, tile, tile)
    s = msb_shift(frame.max())
    hist, _ = _histograms(frame, s, 8, 8, ntx, nty)
    lut, _ = _build(hist, w, h, tile, tile, c)
    v = prehist(frame, s).astype(np.int64)
    yy, xx = np.mgrid[0:h, 0:w]
    return lut[yy >> 8, xx >> 8, v].astype(np.uint8)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="bench/results/clahe_quality.md")
    ap.add_argument("--img", default="docs/cores/img")
    args = ap.parse_args()
    frames = load()
    lines = [
        "# CLAHE model quality against the float reference",
        "",
        "Command: `python bench/clahe_quality.py`. Error of each 8-bit output against the float "
        "Zuiderveld reference (`tarmac.models.clahe_ref.zuiderveld`) on the same 10-bit values, "
        "grid and clip factor; levels of 0..255, PSNR with peak 255.",
        "",
        "| frame | α, Smax (factor) | model mean | model max | model PSNR dB | OpenCV mean | OpenCV max | OpenCV PSNR dB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, f in frames:
        v = prehist(f, msb_shift(f.max()))
        for a, sm in CLIPS:
            c = clip_factor(a, sm)
            ref = zuiderveld(v, clip=c / 256)
            q = quality(clahe_image(f, clip=c), ref)
            qo = quality(opencv_clahe(v, clip=c / 256), ref)
            lines.append(f"| {name} | {a}, {sm} ({c / 256:.2f}) | {q['mean_abs']:.2f} | {q['max_abs']:.2f} | "
                         f"{q['psnr_db']:.1f} | {qo['mean_abs']:.2f} | {qo['max_abs']:.2f} | {qo['psnr_db']:.1f} |")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    # Fig. 5.8 style: top row per-tile LUTs (no interpolation), bottom row interpolated, clip rising.
    f = frames[0][1]
    top, bot = [], []
    for a, sm in CLIPS:
        c = clip_factor(a, sm)
        top.append(cv2.resize(per_tile(f, c), (192, 144), interpolation=cv2.INTER_AREA))
        bot.append(cv2.resize(clahe_image(f, clip=c), (192, 144), interpolation=cv2.INTER_AREA))
    lin = cv2.resize((np.minimum(f >> msb_shift(f.max()), BINS - 1) >> 2).astype(np.uint8), (192, 144),
                     interpolation=cv2.INTER_AREA)
    stretch = cv2.normalize(f.astype(np.float64), None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    stretch = cv2.resize(stretch, (192, 144), interpolation=cv2.INTER_AREA)
    sheet = np.vstack([np.hstack([lin] + top), np.hstack([stretch] + bot)])
    Path(args.img).mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(Path(args.img) / "clahe_clips.png"), sheet)
    # NUC sequence: scene, scene, shutter frame, scene (detection on / off)
    rng = np.random.default_rng(0)
    flat = np.clip(f.mean() + rng.normal(0, 6, f.shape), 0, 65535).astype(np.uint16)
    g = frames[1][1]
    row = []
    for fb in (4, 0):
        m = ClaheModel(256, 256, 1024, 768)
        outs = [m.frame(x, clip=clip_factor(50, 64), flat_bins=fb) for x in (f, f, g, flat, g)]
        row.append(np.hstack([cv2.resize(o, (192, 144), interpolation=cv2.INTER_AREA) for o in outs[2:]]))
    cv2.imwrite(str(Path(args.img) / "clahe_nuc.png"), np.vstack(row))


if __name__ == "__main__":
    main()

"""Speed of the ``belt_fetch`` core's model (pixel fetcher / combiner) against NumPy and OpenCV.

    .venv/bin/python bench/bench_belt_fetch.py [--repeats 20] [--out bench/results/belt_fetch.md]

On the camera-belt case of ``bench/belt_case.py`` (frame 2 of a rendered belt drive, the
renderer's obstacle masks as the four classified images, the 300×300 two-source table):

* ``fetch_combine``: the host's call (the model ``tarmac belt`` runs);
* ``fetch_core``: the core's model on what its ports see (the four images packed one word per
  pixel position, as the image port takes them; the packing timed on its own line);
* NumPy: the four images stacked into one flat array, both sources gathered by fancy indexing
  (index ``camera · H·W + address``), evidence by a lookup table;
* OpenCV: ``cv2.remap`` (nearest) of the stacked 4H × W image, coded 0 = no source,
  1 = ground, 2 = obstacle, through two fixed-point maps made once from the table (as the
  core's table is made once), then ``cv2.LUT`` to the evidence and ``cv2.add``.

All four results are checked equal in the run. Medians of interleaved calls.
"""

from __future__ import annotations

from belt_case import belt_case, describe
from machine import machine_lines, median_times, speed_args, write_result

import cv2
import numpy as np

from tarmac.models import belt as bm


def np_peer(words, planes):
    """Fancy-indexing peer of ``fetch_combine`` (all planes of one size)."""
    h, w = planes[0].shape
    flat = np.concatenate([p.ravel() != 0 for p in planes] + [np.zeros(1, bool)])
    none = flat.size - 1
    out = np.zeros(words.shape[:2], np.int16)
    for k in range(2):
        wk = words[..., k].astype(np.int64)
        a = wk & 0x3FFFFF
        ok = ((wk >> 31) != 0) & (a < h * w)
        idx = np.where(ok, ((wk >> 28) & 3) * (h * w) + a, none)
        out += np.where(ok, np.where(flat[idx], bm.L_OCC, bm.L_FREE), 0).astype(np.int16)
    return out.astype(np.int8)


def cv_maps(words, shape):
    """Two CV_16SC2 maps (one per source) into the stacked 4H × W image; no source -> (-1, -1)."""
    h, w = shape
    maps = []
    for k in range(2):
        wk = words[..., k].astype(np.int64)
        a = wk & 0x3FFFFF
        ok = ((wk >> 31) != 0) & (a < h * w)
        x = np.where(ok, a % w, -1)
        y = np.where(ok, ((wk >> 28) & 3) * h + a // w, -1)
        maps.append(np.stack([x, y], axis=-1).astype(np.int16))
    return maps


#: code 0 (no source, the border) / 1 (ground) / 2 (obstacle) -> evidence + 64 (uint8 LUT)
_LUT = np.zeros((1, 256), np.uint8)
_LUT[0, :3] = np.array([0, bm.L_FREE, bm.L_OCC]) + 64


def cv_peer(planes, maps):
    coded = np.vstack([(p != 0).astype(np.uint8) + 1 for p in planes])
    parts = [cv2.LUT(cv2.remap(coded, m, None, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0), _LUT)
             for m in maps]
    s = cv2.add(parts[0].astype(np.int16), parts[1].astype(np.int16))   # evidence sum + 128
    return (s - 128).astype(np.int8)


def measure(c, repeats):
    words, planes = c.table.words, c.truth_cls
    shape = planes[0].shape
    packed, en = bm.pack_classified(planes)
    flat_words = words.reshape(-1, 2)
    maps = cv_maps(words, shape)
    want = bm.fetch_combine(words, planes)
    got = {"fetch_core": bm.fetch_core(flat_words, packed.ravel(), en, packed.size).reshape(want.shape),
           "NumPy": np_peer(words, planes), "OpenCV": cv_peer(planes, maps)}
    for name, g in got.items():
        if not np.array_equal(g, want):
            raise SystemExit(f"{name} differs from fetch_combine on {int((g != want).sum())} cells")
    t = median_times([lambda: bm.fetch_combine(words, planes),
                      lambda: bm.fetch_core(flat_words, packed.ravel(), en, packed.size),
                      lambda: bm.pack_classified(planes),
                      lambda: np_peer(words, planes),
                      lambda: cv_peer(planes, maps)], repeats)
    names = ["`fetch_combine` (model, host call)", "`fetch_core` (core model, packed beats)",
             "`pack_classified` (the image port's words)", "NumPy fancy indexing", "OpenCV `remap` + `LUT`"]
    return list(zip(names, t))


def main():
    args = speed_args(__doc__, repeats=20)
    c = belt_case()
    rows = measure(c, args.repeats)
    base = rows[0][1]
    cal = c.seq.calib[c.cams[0]]
    pix, cells = cal.width * cal.height, c.spec.rows * c.spec.cols
    lines = ["# belt_fetch model speed (occupancy grid pixel fetcher / combiner)", "",
             describe(c, ".venv/bin/python bench/bench_belt_fetch.py", args.repeats), "",
             *machine_lines("the model is single-threaded Numba; OpenCV held to one thread"), "",
             "| fetch / combine of one frame | ms | / fetch_combine |", "|---|---|---|",
             *[f"| {n} | {t * 1e3:.2f} | {t / base:.2f} |" for n, t in rows], "",
             "All four give the same measurement grid (checked in this run). The core itself "
             f"takes {pix} clocks to load the four images and {cells} clocks for the table "
             f"({(pix + cells) / 150e3:.2f} ms at 150 MHz, docs/cores/belt_fetch.md)."]
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

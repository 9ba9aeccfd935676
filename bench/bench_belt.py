"""Speed of the camera belt's model per frame: the whole belt step and each stage, same run.

    .venv/bin/python bench/bench_belt.py [--repeats 20] [--out bench/results/belt.md]

On the camera-belt case of ``bench/belt_case.py`` (a belt sequence rendered at full size: four
640×480 fisheye cameras, 3 frames, clear, taxiing at cruise speed), per frame:

* ``fetch_combine``: the table (300×300 cells, two sources) over four classified images,
  against the same fetch as NumPy fancy indexing;
* the IPM detector on the four cameras (remap table per frame, ``ipm_diff``, ``morph``);
* the whole step (detector + grid) with the truth detector and with the IPM detector;
* the two grid cores' models as their own benches time them (``bench_belt_rigid.py``: the frame
  change against ``cv2.warpAffine``; ``bench_belt_accum.py``: the log-odds update against NumPy).

OpenCV on one thread; medians of interleaved calls.
"""

from __future__ import annotations

import bench_belt_accum
import bench_belt_rigid
from belt_case import belt_case, describe
from machine import machine_lines, median_times, speed_args, write_result

import numpy as np

from tarmac.belt.detect import IpmDetector
from tarmac.models import belt as bm


def np_fetch(words, planes):
    out = np.zeros(words.shape[:2], np.int16)
    for k in range(2):
        w = words[..., k]
        ok = (w >> 31) != 0
        cam = (w >> 28) & 3
        a = w & 0x3FFFFF
        v = np.zeros(w.shape, np.uint8)
        for c, p in enumerate(planes):
            sel = ok & (cam == c)
            v[sel] = p.ravel()[a[sel]]
        out += np.where(ok, np.where(v > 0, bm.L_OCC, bm.L_FREE), 0).astype(np.int16)
    return out.astype(np.int8)


def main():
    args = speed_args(__doc__, repeats=20)
    c = belt_case()
    seq, cams, i, wspec, table = c.seq, c.cams, c.i, c.wspec, c.table
    imgs = [seq.image(k, i) for k in cams]
    det = IpmDetector(seq, c.poses, step=2)
    if not np.array_equal(c.m, np_fetch(table.words, c.truth_cls)):
        raise SystemExit("fetch_combine differs from the NumPy fetch")
    accw = np.zeros(wspec.shape, np.int8)

    def step(classify):
        mm = bm.fetch_combine(table.words, classify())
        return bm.accumulate(accw, bm.rigid_fetch(mm, bm.quantize_rigid(c.Mw), wspec.shape))

    names = ["fetch_combine (300×300, 2 sources)", "NumPy fetch (same)", "IPM detector, 4 cameras",
             "belt step, truth masks (read 4 PNGs + grid, world)", "belt step, IPM detector (grid, world)"]
    t = median_times([
        lambda: bm.fetch_combine(table.words, c.truth_cls),
        lambda: np_fetch(table.words, c.truth_cls),
        lambda: [det(i, k, im) for k, im in zip(cams, imgs)],
        lambda: step(lambda: [seq.truth(i, k).obstacle.astype(np.uint8) for k in cams]),
        lambda: step(lambda: [det(i, k, im) for k, im in zip(cams, imgs)]),
    ], args.repeats)
    rigid_rows, agree = bench_belt_rigid.measure(c, args.repeats)
    lines = ["# Camera belt model speed per frame", "",
             describe(c, ".venv/bin/python bench/bench_belt.py", args.repeats), "",
             *machine_lines(), "",
             "| stage | ms per frame |", "|---|---|"]
    lines += [f"| {n} | {v * 1e3:.2f} |" for n, v in zip(names, t)]
    lines += ["", "The two grid cores in the same run (`bench/bench_belt_rigid.py`, `bench/bench_belt_accum.py` "
              "time them alone):", "", *bench_belt_rigid.table(rigid_rows), "",
              *bench_belt_accum.table(bench_belt_accum.measure(c, args.repeats)), "",
              f"`fetch_combine` equals the NumPy fetch (checked in this run); `cv2.warpAffine` (float map) "
              f"agrees with the fixed-point `rigid_fetch` on {100 * agree:.3f} % of the world cells."]
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

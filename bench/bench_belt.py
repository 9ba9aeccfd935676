"""Speed of the camera belt's model per frame: the whole belt step and each stage, same run.

    .venv/bin/python bench/bench_belt.py [--repeats 20] [--out bench/results/belt.md]

A belt sequence is rendered first (full size: four 640×480 fisheye cameras, 3 frames, clear,
taxiing at cruise speed; a few seconds), then per frame:

* ``fetch_combine``: the table (300×300 cells, two sources) over four classified images;
* ``rigid_fetch`` + ``accumulate``: the frame change into the world grid (600×600) and the
  log-odds update; robot frame: the previous grid moved by the motion (300×300);
* the IPM detector on the four cameras (remap table per frame, ``ipm_diff``, ``morph``);
* the whole step (detector + grid) with the truth detector and with the IPM detector.

Peers: the same fetch as NumPy fancy indexing, the frame change as ``cv2.warpAffine``
(``INTER_NEAREST``, float maps; its rounding differs from the model's fixed point in a few
cells), accumulation as NumPy ``clip``. OpenCV on one thread; medians of interleaved calls.
"""

from __future__ import annotations

import argparse
import tempfile

from machine import machine_lines, median_times, write_result

import cv2
import numpy as np

from tarmac.belt import build_table
from tarmac.belt.detect import IpmDetector
from tarmac.belt.pipeline import planar, rigid_map, sequence_poses, world_spec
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
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--out")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    from tarmac.scene.generate import RIGS, generate_sequence
    from tarmac.scene.sequence import load_sequence

    tmp = tempfile.mkdtemp(prefix="bench_belt_")
    generate_sequence(f"{tmp}/seq", preset="clear", frames=3, seed=0, progress=False, start=12.0, cameras=RIGS["belt"])
    seq = load_sequence(f"{tmp}/seq")
    cams = seq.cameras
    spec = seq.occupancy_spec
    poses = sequence_poses(seq, "odometry")
    table = build_table(seq.calib, seq.T_vehicle_camera, spec, cams)
    wspec = world_spec(spec, poses[0], 600)
    i = 2
    imgs = [seq.image(c, i) for c in cams]
    truth_cls = [seq.truth(i, c).obstacle.astype(np.uint8) for c in cams]
    det = IpmDetector(seq, poses, step=2)
    m = bm.fetch_combine(table.words, truth_cls)
    if not np.array_equal(m, np_fetch(table.words, truth_cls)):
        raise SystemExit("fetch_combine differs from the NumPy fetch")
    Mw = rigid_map(wspec, spec, np.linalg.inv(planar(poses[i])))
    qw = bm.quantize_rigid(Mw)
    Mr = rigid_map(spec, spec, np.linalg.inv(planar(poses[i - 1])) @ planar(poses[i]))
    qr = bm.quantize_rigid(Mr)
    accw = np.zeros(wspec.shape, np.int8)
    accr = np.zeros(spec.shape, np.int8)
    # cv2.warpAffine wants the destination -> source map with WARP_INVERSE_MAP
    cv_w = lambda: cv2.warpAffine(m, Mw, wspec.shape[::-1], flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,  # noqa: E731
                                  borderValue=0)
    wm = bm.rigid_fetch(m, qw, wspec.shape)
    agree = float(np.mean(cv_w() == wm))

    def step_truth():
        cl = [seq.truth(i, c).obstacle.astype(np.uint8) for c in cams]
        mm = bm.fetch_combine(table.words, cl)
        return bm.accumulate(accw, bm.rigid_fetch(mm, bm.quantize_rigid(Mw), wspec.shape))

    def step_ipm():
        cl = [det(i, c, im) for c, im in zip(cams, imgs)]
        mm = bm.fetch_combine(table.words, cl)
        return bm.accumulate(accw, bm.rigid_fetch(mm, bm.quantize_rigid(Mw), wspec.shape))

    names = ["fetch_combine (300×300, 2 sources)", "NumPy fetch (same)",
             "rigid_fetch world (600×600)", "cv2.warpAffine nearest (same)",
             "rigid_fetch robot (300×300)", "accumulate world (600×600)", "NumPy add + clip (same)",
             "IPM detector, 4 cameras", "belt step, truth masks (read 4 PNGs + grid, world)",
             "belt step, IPM detector (grid, world)"]
    t = median_times([
        lambda: bm.fetch_combine(table.words, truth_cls),
        lambda: np_fetch(table.words, truth_cls),
        lambda: bm.rigid_fetch(m, qw, wspec.shape),
        cv_w,
        lambda: bm.rigid_fetch(accr, qr, spec.shape),
        lambda: bm.accumulate(accw, wm),
        lambda: np.clip(accw.astype(np.int16) + wm, -127, 127).astype(np.int8),
        lambda: [det(i, c, im) for c, im in zip(cams, imgs)],
        step_truth,
        step_ipm,
    ], args.repeats)
    lines = ["# Camera belt model speed per frame", "",
             f"Command: `.venv/bin/python bench/bench_belt.py --repeats {args.repeats}` (from the repository root); "
             f"medians of {args.repeats} interleaved calls after a warm-up. Belt: four {seq.calib[cams[0]].width}×"
             f"{seq.calib[cams[0]].height} fisheye cameras (tarmac scene --rig belt, clear, 12 s in), robot grid "
             f"{spec.rows}×{spec.cols} cells of {spec.resolution_m} m ({int(table.coverage.sum())} covered, "
             f"{int((table.sources() == 2).sum())} by two cameras), world grid 600×600.", "",
             *machine_lines(), "",
             "| stage | ms per frame |", "|---|---|"]
    lines += [f"| {n} | {v * 1e3:.2f} |" for n, v in zip(names, t)]
    lines += ["", f"`fetch_combine` equals the NumPy fetch (checked in this run); `cv2.warpAffine` (float map) "
              f"agrees with the fixed-point `rigid_fetch` on {100 * agree:.3f} % of the world cells."]
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

"""Frames per second of the whole EKF-SLAM step (model front-end: fixed-point ZNCC active search,
1-point RANSAC, EKF update, landmark management), one core, 30 landmarks in the map: the CPU
time of the process (the figure; on a shared machine the wall clock mostly measures the other
jobs) and the wall clock with the load average.

    .venv/bin/python bench/bench_slam.py SEQ_DIR [--camera ir] [--frames 150] [--out bench/results/slam.md]

Frames are decoded, stretched to 8 bits and undistorted BEFORE timing (that is the pixel
pipeline's job in the FPGA); the timed loop is what the host processor runs per frame.  Peer of
the active search in the same run: ``cv2.matchTemplate(TM_CCOEFF_NORMED)`` (float ZNCC) over the
same search boxes (recorded by the model run).  BLAS and OpenCV are held to one thread.
"""

from __future__ import annotations

import argparse
import os
import time

from machine import machine_line, write_result  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.scene.sequence import load_sequence
from tarmac.models import active_search as am
from tarmac.slam import single_thread_blas
from tarmac.slam.run import Slam, SlamConfig


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("seq_dir")
    ap.add_argument("--camera", default="ir")
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--out")
    args = ap.parse_args()
    single_thread_blas()
    cv2.setNumThreads(1)
    seq = load_sequence(args.seq_dir)
    seq._n = min(seq._n, args.frames)
    slam = Slam(seq, SlamConfig(camera=args.camera, max_landmarks=30))
    frames = list(slam.frames())
    boxes = []   # (image, requests) of each frame's active search
    real_search = slam.searcher

    def spy(img, reqs):
        boxes.append((img, reqs))
        return real_search(img, reqs)

    slam.frames = lambda: iter(frames)
    sig = frames[0][2][:11, :11].copy()
    am.search_frame(frames[0][2], [am.Request(am.ZNCC, 5, 5, 8, 8, sig)])  # Numba compile, untimed
    slam.searcher = spy
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        _, _, rows, _ = slam.run()
    finally:
        slam.searcher = real_search
    cpu = time.process_time() - c0
    total = time.perf_counter() - t0
    load = os.getloadavg()[0]
    n = len(rows)
    steady = [r for r in rows if r["landmarks"] >= 25]
    ms = {k: float(np.mean([r.get(f"ms_{k}", 0.0) for r in rows])) for k in ("predict", "search", "update", "manage")}
    # peer: float ZNCC of OpenCV over the same boxes (the request's windows)
    t1 = time.process_time()
    for img, reqs in boxes:
        for r in reqs:
            cv2.matchTemplate(img[r.y0:r.y0 + r.ny + 10, r.x0:r.x0 + r.nx + 10], r.sig, cv2.TM_CCOEFF_NORMED)
    t_cv = time.process_time() - t1
    t2 = time.process_time()
    for img, reqs in boxes:
        real_search(img, reqs)
    t_model = time.process_time() - t2
    nbox = sum(len(reqs) for _, reqs in boxes)
    text = "\n".join([
        "# EKF-SLAM step speed (bench/bench_slam.py)", "", f"* {machine_line()}",
        f"* Sequence {seq.path.name}, camera {args.camera}, {n} frames, map bounded at 30 landmarks; "
        f"{len(steady)} frames with >= 25 landmarks; mean {np.mean([r['landmarks'] for r in rows]):.1f} landmarks, "
        f"{np.mean([r['searched'] for r in rows]):.1f} searches, {np.mean([r['inliers'] for r in rows]):.1f} inliers per frame.",
        "", f"CPU time of the process (`time.process_time`, BLAS on one thread: what one core spends; "
        f"the machine's load average was {load:.1f} on 2 cores, so the wall clock, also given, is "
        f"mostly the other jobs' share):", "",
        "| step | mean CPU ms / frame | share |", "|---|---:|---:|",
        *[f"| {k} | {v:.2f} | {100 * v / max(sum(ms.values()), 1e-9):.0f} % |" for k, v in ms.items()],
        f"| **whole step** | **{1e3 * cpu / n:.2f}** ({n / cpu:.1f} frames/s of one core) | |",
        f"| wall clock | {1e3 * total / n:.2f} ({n / total:.1f} frames/s at load {load:.1f}) | |", "",
        f"Active search alone (CPU), {nbox} boxes: fixed-point model (its Numba engine, what the run uses) "
        f"{1e3 * t_model / n:.2f} ms/frame, "
        f"cv2.matchTemplate float ZNCC {1e3 * t_cv / n:.2f} ms/frame (Numba model / OpenCV = {t_model / max(t_cv, 1e-9):.1f}x).", ""])
    write_result(text, args.out)


if __name__ == "__main__":
    main()

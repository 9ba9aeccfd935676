"""Where a tarmac slam run's updates come from, per phase of the 60 s drive: used matches a
frame (RANSAC inliers + rescued) and their share on landmarks estimated beyond 1 km from the
true vehicle position at their birth (points at infinity; on the rendered thermal camera mostly
image-fixed features), and the landmarks whose matches moved less than 2 px over >= 5 matches.

    .venv/bin/python bench/slam_phase_share.py SEQ_DIR [--camera ir] [--set fixed_px=0 ...]
                                               [--phases 0,115,175,300]

Runs the filter in-process (``TARMAC_SLAM_DEBUG`` keeps its matches); ``--set`` overrides
``SlamConfig`` fields (Python literals).  The default phases are the drive's first straight, the
90 deg turn (truth yaw 2 deg at frame 120, 90 deg at 170) and the second straight.
"""

from __future__ import annotations

import argparse
import ast
import collections
import os

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("seq")
    ap.add_argument("--camera", default="ir")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--phases", default="0,115,175,300")
    args = ap.parse_args()
    os.environ["TARMAC_SLAM_DEBUG"] = "1"
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam import ekf as E
    from tarmac.slam import single_thread_blas
    from tarmac.slam.run import Slam, SlamConfig

    single_thread_blas()
    kw = {k: ast.literal_eval(v) for k, v in (s.split("=", 1) for s in args.set)}
    seq = load_sequence(args.seq)
    sl = Slam(seq, SlamConfig(camera=args.camera, **kw))
    _, _, _, lm = sl.run()
    gt = np.loadtxt(os.path.join(args.seq, "groundtruth.csv"), comments="#")
    dist = {}
    for k, m in lm.items():
        s = m["state"]
        dist[k] = np.inf if s[5] <= 1e-6 else float(np.linalg.norm(s[:3] + E.direction(s[3], s[4]) / s[5] - gt[m["born"], 1:4]))
    ph = [int(v) for v in args.phases.split(",")]
    for lo, hi in zip(ph, ph[1:]):
        used = [i for f, i in sl.debug_used if lo <= f < hi]
        far = sum(dist[i] > 1e3 for i in used)
        print(f"frames {lo}-{hi}: {len(used) / (hi - lo):.1f} used matches a frame, {far / max(len(used), 1):.2f} on landmarks beyond 1 km")
    pos = collections.defaultdict(list)
    for f, i, x, y, _, _ in sl.debug:
        pos[i].append((x, y))
    long = [np.array(p) for p in pos.values() if len(p) >= 5]
    still = sum(np.ptp(p[:, 0]) + np.ptp(p[:, 1]) < 2 for p in long)
    print(f"{still} of {len(long)} landmarks with >= 5 matches moved < 2 px in the image; "
          f"{sl.n_fixed} retired as image-fixed")


if __name__ == "__main__":
    main()

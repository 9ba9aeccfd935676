"""SLAM outputs: TUM trajectories, the landmark map and per-frame statistics."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import yaml

from tarmac.slam import ekf as E

FRAME_COLUMNS = ["frame", "t", "landmarks", "searched", "matched", "inliers", "rescued", "new", "deleted", "ground",
                 "ms_predict", "ms_search", "ms_update", "ms_manage", "events"]


def write_tum(path, traj):
    """TUM rows ``t x y z qx qy qz qw`` of the vehicle in the world frame."""
    with open(path, "w") as f:
        f.write("# t x y z qx qy qz qw\n")
        for t, r in traj:
            q = r[3:7] / np.linalg.norm(r[3:7])
            f.write(f"{t:.6f} {r[0]:.6f} {r[1]:.6f} {r[2]:.6f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f} {q[0]:.9f}\n")


def write_frames(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FRAME_COLUMNS, extrasaction="ignore", restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})


def write_map(path, lm_log):
    """One row per landmark ever initialised: its world point (anchor + m / rho), inverse depth,
    frame of birth and match counts."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["id", "x", "y", "z", "rho", "born", "searched", "matched", "ground"])
        for k in sorted(lm_log):
            m = lm_log[k]
            s = m["state"]
            rho = s[5]
            p = s[:3] + E.direction(s[3], s[4]) / rho if abs(rho) > 1e-6 else np.full(3, np.nan)
            w.writerow([k, f"{p[0]:.4f}", f"{p[1]:.4f}", f"{p[2]:.4f}", f"{rho:.5f}", m["born"],
                        m["searched"], m["matched"]])


def write_all(out: Path, traj, dr, rows, lm_log, summary):
    out.mkdir(parents=True, exist_ok=True)
    write_tum(out / "trajectory.tum", traj)
    write_tum(out / "dead_reckoning.tum", dr)
    write_frames(out / "frames.csv", rows)
    write_map(out / "landmarks.csv", lm_log)
    (out / "stats.yaml").write_text(yaml.safe_dump(summary, sort_keys=False))

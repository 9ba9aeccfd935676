"""ATE / RPE table of tarmac slam on rendered sequences, IR and visible, next to dead reckoning.

    .venv/bin/python bench/slam_quality.py RUNS_DIR SEQ_DIR... [--tag _x --slam-args "..."] [--rpe-frames N]
                                           [--out docs/slam_results_table.md]

For each sequence and camera: ``tarmac slam SEQ -o RUNS_DIR/<name>_<cam> --camera <cam>``
(odometry motion, skipped if that run exists) then ``tarmac slam-eval``; one Markdown row each.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import yaml


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs")
    ap.add_argument("seqs", nargs="+")
    ap.add_argument("--cameras", default="ir,vis")
    ap.add_argument("--tag", default="", help="suffix of the run folders (runs with other settings)")
    ap.add_argument("--slam-args", default="", help="extra tarmac slam arguments, e.g. '--ground-sigma 0.02'")
    ap.add_argument("--out")
    ap.add_argument("--rpe-frames", type=int, default=0, help="RPE interval in frames (default: the eval's)")
    args = ap.parse_args()
    env = dict(os.environ, MPLBACKEND="Agg")
    tarmac = [sys.executable, "-m", "tarmac.cli"]
    rows = ["| sequence | frames (s) | distance m | camera | ATE RMSE m | ATE % | RPE m | DR ATE m | DR RPE m | DR / SLAM ATE | inliers / frame | lost frames |",
            "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for seq in args.seqs:
        seq = Path(seq)
        for cam in args.cameras.split(","):
            out = Path(args.runs) / f"{seq.name}_{cam}{args.tag}"
            if not (out / "trajectory.tum").is_file():
                subprocess.run([*tarmac, "slam", str(seq), "-o", str(out), "--camera", cam, "--no-progress", *args.slam_args.split()],
                               check=True, env=env)
            rpe = ["--rpe-frames", str(args.rpe_frames)] if args.rpe_frames else []
            subprocess.run([*tarmac, "slam-eval", str(out), str(seq), *rpe], check=True, env=env, capture_output=True)
            ev = yaml.safe_load((out / "eval.yaml").read_text())
            st = yaml.safe_load((out / "stats.yaml").read_text())
            s, d = ev["slam"], ev["dead_reckoning"]
            ts = [float(line.split()[0]) for line in (out / "trajectory.tum").read_text().splitlines() if not line.startswith("#")]
            dur = ts[-1] - ts[0] + (ts[1] - ts[0] if len(ts) > 1 else 0.0)
            rows.append(f"| {seq.name} | {st['frames']} ({dur:.1f}) | {s['distance_m']:.1f} | {cam} | "
                        f"{s['ate_rmse_m']:.3f} | {s['ate_percent']:.2f} | {s['rpe_rmse_m']:.3f} | {d['ate_rmse_m']:.3f} | "
                        f"{d['rpe_rmse_m']:.3f} | {ev['ate_ratio_dr_over_slam']:.2f} | {st['mean_inliers']:.1f} | {st['frames_lost']} |")
            print(rows[-1], flush=True)
    text = "\n".join(rows) + "\n"
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()

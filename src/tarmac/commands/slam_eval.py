"""``tarmac slam-eval``: ATE and RPE (evo, SE(3) alignment) of a ``tarmac slam`` run, with the
dead reckoning of the same motion model next to it, and a trajectory plot.

    tarmac slam-eval OUT_DIR SEQ_DIR

writes ``OUT_DIR/eval.yaml`` and ``OUT_DIR/trajectory.png``.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "slam-eval", "ATE / RPE of a tarmac slam run against ground truth (evo) + plot", __doc__)
    p.add_argument("out_dir", metavar="OUT_DIR")
    p.add_argument("seq_dir", metavar="SEQ_DIR")
    p.add_argument("--rpe-frames", type=int, default=30, help="RPE interval in frames (default 30 = 1 s)")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.slam.evaluate import evaluate, plot

    out, seq = Path(args.out_dir), Path(args.seq_dir)
    gt = seq / "groundtruth.csv"
    if not gt.is_file():
        raise TarmacError(f"{gt}: no ground truth in this sequence")
    res, ref, est = evaluate(out / "trajectory.tum", gt, args.rpe_frames)
    runs = {"slam": (est, "b-")}
    rep = {"slam": res}
    if (out / "dead_reckoning.tum").is_file():
        dres, _, dr = evaluate(out / "dead_reckoning.tum", gt, args.rpe_frames)
        rep["dead_reckoning"] = dres
        runs["dead reckoning"] = (dr, "r--")
        rep["ate_ratio_dr_over_slam"] = dres["ate_rmse_m"] / max(res["ate_rmse_m"], 1e-9)
    (out / "eval.yaml").write_text(yaml.safe_dump(rep, sort_keys=False))
    plot(out / "trajectory.png", ref, runs)
    for k in ("slam", "dead_reckoning"):
        if k in rep:
            r = rep[k]
            print(f"{k:15s} ATE {r['ate_rmse_m']:.3f} m ({r['ate_percent']:.2f} % of {r['distance_m']:.1f} m), "
                  f"RPE({r['rpe_frames']} frames) {r['rpe_rmse_m']:.3f} m")
    print(f"wrote {out / 'eval.yaml'}, {out / 'trajectory.png'}")
    return 0

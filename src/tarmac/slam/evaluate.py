"""ATE and RPE of a SLAM run against a sequence's ground truth, computed by ``evo``.

Alignment: SE(3) Umeyama of the whole estimate onto the ground truth (``correct_scale=False``:
odometry makes the scale observable, so it is not fitted away), after associating time stamps
(max 10 ms apart).  ATE: RMSE of the aligned translation error.  RPE: RMSE of the translation
error of the relative motion over 1 s (``delta`` frames at the sequence's rate).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from tarmac.errors import TarmacError


def _evo():
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        from evo.core import metrics, sync
        from evo.tools import file_interface
    except ImportError as e:  # pragma: no cover
        raise TarmacError("tarmac slam-eval needs evo (pip install evo==1.31.1)") from e
    return metrics, sync, file_interface


def evaluate(est_path, gt_path, delta_frames: int = 30) -> dict:
    metrics, sync, fi = _evo()
    for p in (est_path, gt_path):
        if not Path(p).is_file():
            raise TarmacError(f"{p}: missing")
    ref = fi.read_tum_trajectory_file(str(gt_path))
    est = fi.read_tum_trajectory_file(str(est_path))
    ref, est = sync.associate_trajectories(ref, est, max_diff=0.01)
    # before alignment: how far each moved from its own start (the "stays put" check)
    excursion = {k: float(np.linalg.norm(tr.positions_xyz - tr.positions_xyz[0], axis=1).max())
                 for k, tr in (("estimate", est), ("ground_truth", ref))}
    if est.num_poses < 3:
        raise TarmacError(f"{est_path}: fewer than 3 poses match the ground truth in time")
    from evo.core.geometry import GeometryException
    try:
        est.align(ref, correct_scale=False)
        alignment = "se3-umeyama"
    except GeometryException:
        # a straight drive makes Umeyama's covariance rank-deficient: align the first poses
        est.align_origin(ref)
        alignment = "first-pose"
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    out = dict(alignment=alignment, poses=int(est.num_poses), distance_m=float(ref.path_length),
               ate_rmse_m=float(ape.get_statistic(metrics.StatisticsType.rmse)),
               ate_max_m=float(ape.get_statistic(metrics.StatisticsType.max)))
    d = min(delta_frames, est.num_poses - 1)
    rpe = metrics.RPE(metrics.PoseRelation.translation_part, delta=d, delta_unit=metrics.Unit.frames,
                      all_pairs=False)
    rpe.process_data((ref, est))
    out["rpe_frames"] = int(d)
    out["rpe_rmse_m"] = float(rpe.get_statistic(metrics.StatisticsType.rmse))
    out["max_excursion_m"] = excursion
    out["ate_percent"] = 100.0 * out["ate_rmse_m"] / max(out["distance_m"], 1e-9)
    return out, ref, est


def plot(png, ref, runs: dict):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(ref.positions_xyz[:, 0], ref.positions_xyz[:, 1], "k-", lw=2, label="ground truth")
    for name, (tr, style) in runs.items():
        ax.plot(tr.positions_xyz[:, 0], tr.positions_xyz[:, 1], style, lw=1.2, label=name)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.axis("equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)

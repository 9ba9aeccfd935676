"""The calibration chain on a synthetic stereo rig whose calibration is known exactly.

15 rendered pairs calibrate the rig (``calibrate_stereo``), 5 more are held out; every
pair is rectified through the bit-exact remap model. Three figures of the row offset
|Δy| of matching corners separate what each link of the chain contributes:

* end to end (the issue's figure): corners re-detected in the two rectified images;
* the chain without a detector: the true corners followed through the fixed-point
  tables (:func:`tarmac.calib.synthetic.table_positions`) — calibration + table only;
* the detector without the chain: corners detected in the raw images, rectified with
  the *true* calibration.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.calib.calibrate import OUTLIER_VIEW_MIN_PX, calibrate_stereo, find_corners
from tarmac.calib.quality import match_order, rectified_points
from tarmac.calib.synthetic import (
    default_stereo_rig,
    rectification_figures,
    render_board_view,
    render_stereo_views,
    sample_stereo_poses,
    table_positions,
)
from tarmac.calib.tables import undistort_table

BOARD = (9, 6)
N_CAL = 15


def _views(seed, n=N_CAL + 5):
    rig = default_stereo_rig()
    poses = sample_stereo_poses(rig, n, np.random.default_rng(seed))
    left, right, poses, truth_l, truth_r = render_stereo_views(rig, seed=seed, poses=poses)
    return rig, left, right, poses, truth_l, truth_r


@pytest.fixture(scope="module")
def rig_views():
    return _views(seed=0)


@pytest.fixture(scope="module")
def rig_calibration(rig_views):
    _, left, right, _, _, _ = rig_views
    return calibrate_stereo(left[:N_CAL], right[:N_CAL], BOARD, 25.0)


def test_rendered_corners_match_truth(rig_views):
    _, left, right, _, truth_l, truth_r = rig_views
    err = []
    for img, truth in zip(left + right, truth_l + truth_r):
        c = find_corners(img, BOARD)
        assert c is not None
        err.append(match_order(c, truth) - truth)
    err = np.concatenate(err)
    # Detector + rendering error: measured 0.033 px per axis (std), bias < 0.001 px, max 0.19 px.
    assert err.std(axis=0).max() < 0.05
    assert np.abs(err.mean(axis=0)).max() < 0.01
    assert np.abs(err).max() < 0.3


def test_calibration_recovers_the_rig(rig_views, rig_calibration):
    rig = rig_views[0]
    cal_l, cal_r, rep = rig_calibration
    assert len(rep["pairs"]) == N_CAL and rep["dropped"] == []
    assert rep["stereo_rms"] < 0.1  # measured 0.044 px
    for cal, true in ((cal_l, rig.left), (cal_r, rig.right)):
        K, Kt = cal.camera_matrix, true.camera_matrix
        # measured: focal lengths within 0.07 px (0.012 %), principal point within 0.11 px
        assert abs(K[0, 0] / Kt[0, 0] - 1) < 1e-3 and abs(K[1, 1] / Kt[1, 1] - 1) < 1e-3
        assert np.abs(K[:2, 2] - Kt[:2, 2]).max() < 1.0
    dR = np.degrees(np.linalg.norm(cv2.Rodrigues(cal_l.extra["stereo_R"] @ rig.R.T)[0]))
    assert dR < 0.1  # measured 0.016°
    assert np.abs(cal_l.extra["stereo_T"].ravel() - rig.T).max() < 0.2  # mm; measured 0.015
    assert rep["baseline_mm"] == pytest.approx(np.linalg.norm(rig.T), abs=0.1)


def test_rectified_rows_align_within_half_a_pixel(rig_views, rig_calibration):
    """Issue 2: matched corners of the rectified pair on the same row within 0.5 px."""
    rig, left, right, _, truth_l, truth_r = rig_views
    cal_l, cal_r, _ = rig_calibration
    end, chain, detector = rectification_figures(rig, left, right, truth_l, truth_r, cal_l, cal_r)
    assert end.size == (N_CAL + 5) * BOARD[0] * BOARD[1]
    # End to end, 1080 corners, the 5 held-out pairs included. Measured: mean 0.036,
    # 95 % ≤ 0.10, max 0.21 px (seeds 0 … 7: max 0.21 … 0.30 px, mean 0.035 … 0.039).
    assert end.max() < 0.5
    assert np.percentile(end, 95) < 0.2 and end.mean() < 0.06
    # Calibration + fixed-point table alone, no detector: measured mean 0.004, max 0.026 px
    # (seeds 0 … 7: max ≤ 0.035). The end-to-end figure is the detector's: detector
    # alone, rectified with the true calibration, mean 0.034, max 0.26 px.
    assert chain.max() < 0.1 and chain.mean() < 0.01
    assert detector.max() < 0.5 and abs(detector.mean() - end.mean()) < 0.02


def test_held_out_pairs_as_good_as_calibration_pairs(rig_views, rig_calibration):
    """The calibration generalises: pairs it never saw align as well as its own."""
    rig, left, right, _, truth_l, truth_r = rig_views
    cal_l, cal_r, _ = rig_calibration
    n = N_CAL * BOARD[0] * BOARD[1]
    end, chain, _ = rectification_figures(rig, left, right, truth_l, truth_r, cal_l, cal_r)
    assert chain[n:].max() < 0.1
    assert end[n:].mean() < 1.5 * end[:n].mean() + 0.01


def _unsynchronised(rig_views, k, shift_mm):
    """The views with pair k's right image taken after the board moved by shift_mm (down)."""
    rig, left, right, poses, _, _ = rig_views
    T = poses[k].copy()
    T[1, 3] += shift_mm
    T_rl = np.eye(4)
    T_rl[:3, :3], T_rl[:3, 3] = rig.R, rig.T
    _, cam_r = rig.scene_cameras()
    right = list(right)
    right[k] = render_board_view(cam_r, T_rl @ T, np.random.default_rng(99))
    return left[:N_CAL], right[:N_CAL]


def test_table_positions_follow_the_fixed_point_words(rig_views, rig_calibration):
    """A point through the table lands where the float rectification puts it, give or take
    the word's 1/64 px quantisation (≤ 1/128 px per axis after rounding)."""
    _, _, _, _, truth_l, _ = rig_views
    cal_l, _, _ = rig_calibration
    table, _ = undistort_table(cal_l, rectify=True)
    exact = rectified_points(truth_l[0], cal_l)
    got = table_positions(table, truth_l[0], exact + 0.7)  # start 0.7 px away on both axes
    dev = np.abs(got - exact)
    assert np.all(np.isfinite(got))
    assert dev.max() < 0.012  # 1/128 px in the source, times the map's scale (≈ 1); measured 0.007
    assert dev.max() > 1e-4  # the words' quantisation does show: not the float solution itself


def test_pose_sampler_errors():
    from tarmac.errors import TarmacError

    rig = default_stereo_rig()
    with pytest.raises(TarmacError, match="n_views"):
        sample_stereo_poses(rig, 0, np.random.default_rng(0))
    with pytest.raises(TarmacError, match="inside both images"):
        sample_stereo_poses(rig, 1, np.random.default_rng(0), distance=(60.0, 80.0))  # too near to fit


def test_outlier_pair_is_dropped(rig_views, rig_calibration):
    left, right = _unsynchronised(rig_views, 4, 1.5)
    cal_l, cal_r, rep = calibrate_stereo(left, right, BOARD, 25.0, left_names=[f"l{i}" for i in range(N_CAL)],
                                         right_names=[f"r{i}" for i in range(N_CAL)])
    assert [d[:2] for d in rep["dropped"]] == [("l4", "r4")]
    assert max(rep["dropped"][0][2:]) > OUTLIER_VIEW_MIN_PX
    assert ("l4", "r4") not in rep["pairs"] and len(rep["pairs"]) == N_CAL - 1
    # Without the bad pair the rig is as good as from clean views ...
    ref_l, ref_r, ref = rig_calibration
    assert rep["stereo_rms"] < 1.5 * ref["stereo_rms"]
    assert rep["baseline_mm"] == pytest.approx(ref["baseline_mm"], abs=0.1)
    # ... and with it, worse: the check would catch a rejection that changed nothing.
    _, _, kept = calibrate_stereo(left, right, BOARD, 25.0, reject_outliers=False)
    assert kept["dropped"] == [] and kept["stereo_rms"] > 2 * rep["stereo_rms"]


def test_calibrate_cli_reports_dropped_pair(rig_views, tmp_path, capsys):
    from tarmac.cli import main

    left, right = _unsynchronised(rig_views, 4, 1.5)
    lp, rp = [], []
    for i, (a, b) in enumerate(zip(left, right)):
        lp.append(tmp_path / f"left{i:02d}.png")
        rp.append(tmp_path / f"right{i:02d}.png")
        cv2.imwrite(str(lp[-1]), a)
        cv2.imwrite(str(rp[-1]), b)
    code = main(["calibrate", "--stereo", "--left", *map(str, lp), "--right", *map(str, rp), "--board", "9x6",
                 "--square", "25", "-o", str(tmp_path / "rig"), "--no-progress"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert f"dropped pair {lp[4]} / {rp[4]}" in out
    assert "14 pairs" in out and "1 pair(s) dropped as outliers" in out


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6, 7])
def test_rectified_rows_align_other_rigs(seed):
    """The same bound on other random boards (other poses, other noise)."""
    rig, left, right, _, truth_l, truth_r = _views(seed)
    cal_l, cal_r, rep = calibrate_stereo(left[:N_CAL], right[:N_CAL], BOARD, 25.0)
    assert rep["dropped"] == []
    end, chain, _ = rectification_figures(rig, left, right, truth_l, truth_r, cal_l, cal_r)
    assert end.max() < 0.5 and chain.max() < 0.1

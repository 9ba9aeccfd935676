"""Bird's-eye table (lens + ground homography, placed in the cache's reach) and its command."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.geometry.birdseye import birdseye_table, render_birdseye
from tarmac.geometry.homography import BirdsEye
from tarmac.models.remap import FILL_WORD, unpack_words
from tarmac.scene.cameras import default_vis_camera


def test_table_points_are_the_projected_ground_points():
    cam = default_vis_camera()
    cal = cam.calib
    view = BirdsEye((5.0, 30.0), (-8.0, 8.0), 0.1)
    bt = birdseye_table(view, cal.camera_matrix, cal.dist_coeffs, cam.T_vehicle_camera, cal.image_size, 256)
    x0, dy, fx, fy = unpack_words(bt.table)
    rng = np.random.default_rng(1)
    uv = np.c_[rng.integers(0, view.width, 40), rng.integers(0, view.height, 40)]
    words = bt.table[uv[:, 1] + bt.offset, uv[:, 0]]
    ok = words != FILL_WORD
    assert ok.mean() > 0.5
    xs = x0[uv[:, 1] + bt.offset, uv[:, 0]] + fx[uv[:, 1] + bt.offset, uv[:, 0]] / 64
    ys = uv[:, 1] + bt.offset + dy[uv[:, 1] + bt.offset, uv[:, 0]] + fy[uv[:, 1] + bt.offset, uv[:, 0]] / 64
    g = np.c_[view.ground_of_pixel(uv), np.zeros(len(uv))]
    T_cv = np.linalg.inv(cam.T_vehicle_camera)
    proj, _ = cv2.projectPoints(g.reshape(-1, 1, 3), cv2.Rodrigues(T_cv[:3, :3])[0], T_cv[:3, 3],
                                cal.camera_matrix, cal.dist_coeffs)
    err = np.abs(np.c_[xs, ys] - proj.reshape(-1, 2))[ok]
    assert err.max() <= 1 / 128 + 1e-3, err.max()
    # outside the view, the frame is fill
    assert np.all(bt.table[: bt.offset] == FILL_WORD) and np.all(bt.table[:, view.width:] == FILL_WORD)
    img = rng.integers(0, 256, (cal.height, cal.width), dtype=np.uint8)
    assert render_birdseye(img, bt).shape == (view.height, view.width)


def test_too_fine_a_view_is_refused():
    cam = default_vis_camera()
    cal = cam.calib
    with pytest.raises(TarmacError, match="spread beyond"):
        birdseye_table(BirdsEye((5.0, 30.0), (-8.0, 8.0), 0.05), cal.camera_matrix, cal.dist_coeffs,
                       cam.T_vehicle_camera, cal.image_size, 256)


def test_birdseye_command(tmp_path):
    from tarmac.scene.generate import generate_sequence

    seq = tmp_path / "seq"
    generate_sequence(seq, preset="clear", frames=1, seed=1, scale=0.25, progress=False, cameras=("vis",))
    run = lambda *a: subprocess.run([sys.executable, "-m", "tarmac.cli", "birdseye", *map(str, a), "--no-progress"],
                                    capture_output=True, text=True)
    r = run(seq, tmp_path / "bev")
    assert r.returncode == 0, r.stderr
    out = cv2.imread(str(tmp_path / "bev" / "000000.png"))
    assert out.shape[:2] == (250, 160) and out.max() > 0
    r = run(seq, tmp_path / "bev_ir", "--camera", "ir")
    assert r.returncode != 0 and "no ir/ camera" in r.stderr
    # the single-image form with the sequence's calibration and extrinsics files: the same view
    one = tmp_path / "one.png"
    r = run(seq / "vis" / "000000.png", one, "--calib", seq / "calib" / "vis.yaml",
            "--extrinsics", seq / "extrinsics.yaml")
    assert r.returncode == 0, r.stderr
    assert np.array_equal(cv2.imread(str(one)), out)
    r = run(seq / "vis" / "000000.png", one, "--calib", seq / "calib" / "vis.yaml")
    assert r.returncode != 0 and "needs --calib CAM.yaml and --extrinsics" in r.stderr
    r = run(seq / "vis" / "000000.png", one, "--calib", seq / "calib" / "vis.yaml",
            "--extrinsics", seq / "extrinsics.yaml", "--camera", "ir")
    assert r.returncode != 0 and "T_vehicle_ir" in r.stderr

"""The optional right visible camera (``vis_right/``): format, baseline, and its ground plane
lining up with the left camera's through the stereo ground homography (stereo IPM)."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.geometry import homography as g
from tarmac.models.remap import remap_model
from tarmac.scene.cameras import default_vis_camera, default_vis_right_camera
from tarmac.scene.generate import generate_sequence, scene_cameras
from tarmac.scene.sequence import load_sequence, validate_sequence


def test_right_camera_is_the_left_one_shifted_right():
    left, right = default_vis_camera(), default_vis_right_camera(0.5)
    np.testing.assert_array_equal(left.calib.camera_matrix, right.calib.camera_matrix)
    np.testing.assert_array_equal(left.T_vehicle_camera[:3, :3], right.T_vehicle_camera[:3, :3])
    np.testing.assert_allclose(left.T_vehicle_camera[:3, 3] - right.T_vehicle_camera[:3, 3], [0, 0.5, 0])
    with pytest.raises(TarmacError, match="baseline"):
        default_vis_right_camera(0.0)
    with pytest.raises(TarmacError, match="unknown camera"):
        scene_cameras(1.0, ("vis", "vis_left"))


@pytest.fixture(scope="module")
def stereo_seq(tmp_path_factory):
    root = tmp_path_factory.mktemp("stereo") / "seq"
    generate_sequence(root, preset="clear", frames=1, seed=3, scale=0.25, progress=False,
                      cameras=("vis", "vis_right"), baseline=0.4, start=10.0)
    return root


def test_stereo_sequence_format(stereo_seq):
    rep = validate_sequence(stereo_seq, decode="all")
    assert "vis_right" in rep.cameras if hasattr(rep, "cameras") else "vis_right" in rep.describe()
    seq = load_sequence(stereo_seq)
    assert seq.vis_right(0).shape == seq.vis(0).shape
    T_l, T_r = seq.T_vehicle_camera["vis"], seq.T_vehicle_camera["vis_right"]
    np.testing.assert_allclose(T_l[:3, 3] - T_r[:3, 3], [0, 0.4, 0], atol=1e-12)
    assert seq.has_truth("vis_right")


def test_ground_lines_up_through_lens_and_homography_tables(stereo_seq):
    """Left image -> right view by one remap table (left lens + ground homography, Fig. 5.16);
    right image undistorted by its own. On the ground they agree; on obstacles they do not."""
    seq = load_sequence(stereo_seq)
    cl, cr = seq.calib["vis"], seq.calib["vis_right"]
    H = g.ground_homography(cl.camera_matrix, seq.T_vehicle_camera["vis"], None,
                            cr.camera_matrix, seq.T_vehicle_camera["vis_right"], None)
    size = cr.image_size
    tl, _ = g.homography_table(H, size, camera_matrix=cl.camera_matrix, dist_coeffs=cl.dist_coeffs,
                               n_lines=512, fill_beyond_reach=True)
    tr, _ = g.homography_table(np.eye(3), size, camera_matrix=cr.camera_matrix, dist_coeffs=cr.dist_coeffs,
                               n_lines=512, fill_beyond_reach=True)
    grey = (lambda bgr: (bgr.astype(np.float64) @ [0.114, 0.587, 0.299]).round().astype(np.uint8))
    left = remap_model(grey(seq.vis(0)), tl, n_lines=512)
    right = remap_model(grey(seq.vis_right(0)), tr, n_lines=512)
    truth = seq.truth(0, "vis_right")
    ground = remap_model(truth.ground.astype(np.uint8) * 255, tr, n_lines=512) == 255
    obstacle = remap_model(truth.obstacle.astype(np.uint8) * 255, tr, n_lines=512) == 255
    valid = (left > 0) & (right > 0)
    diff = np.abs(left.astype(int) - right.astype(int))
    g_err = diff[ground & valid]
    assert g_err.size > 1000
    print(f"\nground |diff| median {np.median(g_err)}, mean {g_err.mean():.2f} ({g_err.size} px); "
          f"obstacles mean {diff[obstacle & valid].mean() if (obstacle & valid).any() else float('nan'):.2f} "
          f"({(obstacle & valid).sum()} px)")
    assert np.median(g_err) <= 6, np.median(g_err)
    if (obstacle & valid).sum() > 50:
        assert diff[obstacle & valid].mean() > 2 * g_err.mean()

"""The camera-belt rig of the scene generator: fisheye cameras, per-camera truth, occupancy truth."""

import numpy as np

from tarmac.calib import lens
from tarmac.scene.cameras import BELT_CAMERAS, default_belt_camera
from tarmac.scene.occupancy import GridSpec, footprint_grid


def test_belt_fisheye_rays_reproject():
    cam = default_belt_camera("belt_left").scaled(0.25)
    assert cam.calib.model == "fisheye" and (cam.width, cam.height) == (160, 120)
    r = cam.rays().reshape(-1, 3)
    uv = lens.project_points(r, np.zeros(3), np.zeros(3), cam.calib.camera_matrix, cam.calib.dist_coeffs, "fisheye")
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    assert np.abs(uv[:, 0] - u.ravel()).max() < 1e-6 and np.abs(uv[:, 1] - v.ravel()).max() < 1e-6
    # wide angle: more than 130 deg across, the corners short of 90 deg off axis
    th = np.degrees(np.arctan(np.hypot(cam.rays()[..., 0], cam.rays()[..., 1])))
    assert 2 * th[cam.height // 2, 0] > 130 and th.max() < 89


def test_belt_cameras_look_out():
    for name, axis in zip(BELT_CAMERAS, ([1, 0], [-1, 0], [0, 1], [0, -1])):
        z = default_belt_camera(name).T_vehicle_camera[:3, 2]
        assert np.dot(z[:2], axis) > 0.8 and z[2] < -0.5


def test_footprint_of_a_box():
    from types import SimpleNamespace

    from tarmac.scene.world import Primitive

    spec = GridSpec(0.1, 40, 60, 2.0, 3.0)
    box = Primitive("box", 1.0, 0.0, 0.0, 1.0, 0.48, 0.27)  # x 0.52..1.48, y -0.27..0.27
    wing = Primitive("box", 0.0, 0.0, 3.3, 3.7, 5.0, 5.0)  # above the clearance
    ap = SimpleNamespace(obstacles=[SimpleNamespace(primitives=[box, wing])])
    occ = footprint_grid(ap, np.eye(4), spec)
    x, y = spec.centres()
    expect = (x >= 0.52) & (x <= 1.48) & (np.abs(y) <= 0.27)
    assert np.array_equal(occ, expect) and occ.sum() == 10 * 6


def test_belt_sequence_valid(belt_seq):
    from tarmac.scene.sequence import load_sequence, validate_sequence

    rep = validate_sequence(belt_seq)
    assert rep.cameras == BELT_CAMERAS and rep.absent == []
    seq = load_sequence(belt_seq)
    assert seq.calib["belt_front"].model == "fisheye"
    assert seq.occupancy_spec == GridSpec() and seq.occupancy(1).shape == (300, 300)
    assert seq.meta["occupancy_grid"]["resolution_m"] == 0.1


def test_occupancy_truth_agrees_with_camera_truth(belt_seq):
    """Occupied cells a camera sees are obstacle pixels; free-ground pixels are free cells."""
    from tarmac.scene.cameras import SceneCamera
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(belt_seq)
    spec = seq.occupancy_spec
    x, y = spec.centres()
    n_occ_seen, n_occ_hit = 0, 0
    for i in range(len(seq)):
        occ = seq.occupancy(i)
        assert occ.any()
        for cam_name in BELT_CAMERAS:
            cam = SceneCamera(cam_name, seq.calib[cam_name], seq.T_vehicle_camera[cam_name], "vis")
            t = seq.truth(i, cam_name)
            P = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
            uv, _, vis = cam.project(P, np.eye(4))
            iu, iv = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
            o = occ.ravel() & vis
            if o.any():
                n_occ_seen += int(o.sum())
                n_occ_hit += int(t.obstacle[iv[o], iu[o]].sum())
            g = t.ground[np.clip(iv, 0, cam.height - 1), np.clip(iu, 0, cam.width - 1)] & vis
            assert occ.ravel()[g].mean() < 0.01
    # (160x120 images: a 0.1 m cell at the edge of a footprint is often below one pixel)
    assert n_occ_seen > 20 and n_occ_hit > 0.85 * n_occ_seen

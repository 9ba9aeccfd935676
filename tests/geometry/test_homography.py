"""Ground-plane geometry: eq. 2.25, its yaw-only form, eq. 2.27, bird's eye, lens + homography."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.geometry import homography as g

K = np.array([[800.0, 0, 480], [0, 800.0, 360], [0, 0, 1]])
DIST = np.array([-0.25, 0.08, 0.001, -0.0005, -0.01])


def mount(x=1.5, y=0.0, z=1.6, pitch_deg=6.0, yaw_deg=0.0):
    """T_vehicle_camera of a forward camera pitched down (the scene rig's convention)."""
    # camera axes in the vehicle frame: z forward (x_v), x right (-y_v), y down (-z_v)
    R0 = np.array([[0.0, 0, 1], [-1, 0, 0], [0, -1, 0]])
    p, yw = np.radians(pitch_deg), np.radians(yaw_deg)
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])  # pitch down
    Rz = np.array([[np.cos(yw), -np.sin(yw), 0], [np.sin(yw), np.cos(yw), 0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ R0
    T[:3, 3] = (x, y, z)
    return T


def project(T_world_camera, pts_world, dist=None):
    T_cw = np.linalg.inv(T_world_camera)
    rvec, _ = cv2.Rodrigues(T_cw[:3, :3])
    img, _ = cv2.projectPoints(np.asarray(pts_world, float).reshape(-1, 1, 3), rvec, T_cw[:3, 3], K,
                               np.zeros(5) if dist is None else dist)
    return img.reshape(-1, 2)


def ground_points(n=50, seed=0):
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(6, 30, n), rng.uniform(-5, 5, n), np.zeros(n)]


def planar_pose(x, y, yaw):
    T = np.eye(4)
    T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[:2, 3] = (x, y)
    return T


def test_ground_homography_maps_ground_points_between_poses():
    Tvc = mount()
    P1, P2 = planar_pose(0, 0, 0), planar_pose(1.2, 0.1, 0.03)
    pts = ground_points()
    u1, u2 = project(P1 @ Tvc, pts), project(P2 @ Tvc, pts)
    H = g.ground_homography(K, Tvc, P1, K, Tvc, P2)
    assert g.transfer_error(H, u1, u2).max() < 1e-6
    # a point 1 m above the ground does not follow the ground homography (what IPM detects)
    above = pts + [0, 0, 1.0]
    assert g.transfer_error(H, project(P1 @ Tvc, above), project(P2 @ Tvc, above)).mean() > 5.0


def test_stereo_ground_homography():
    Tl, Tr = mount(y=0.2), mount(y=-0.2, yaw_deg=0.5)
    pts = ground_points(seed=1)
    H = g.ground_homography(K, Tl, None, K, Tr, None)
    assert g.transfer_error(H, project(Tl, pts), project(Tr, pts)).max() < 1e-6


def test_yaw_only_form_equals_full_form():
    Tvc = mount(pitch_deg=8)
    pm = g.PlanarMotionHomography(K, Tvc)
    for dx, dy, dyaw in [(0.5, 0.0, 0.0), (1.0, 0.05, 0.02), (0.3, -0.1, -0.1)]:
        P2 = planar_pose(dx, dy, dyaw)
        full = g.ground_homography(K, Tvc, np.eye(4), K, Tvc, P2)
        np.testing.assert_allclose(pm(dx, dy, dyaw), full, rtol=1e-9, atol=1e-12)
        assert np.allclose(g.relative_planar_motion(np.eye(4), P2), (dx, dy, dyaw))


def test_odometry_motion_arc():
    dx, dy, th = g.odometry_motion(10.0, 0.0, 0.1)
    assert (dx, dy, th) == pytest.approx((1.0, 0.0, 0.0))
    dx, dy, th = g.odometry_motion(10.0, 0.5, 0.1)  # radius 20 m, 0.05 rad
    assert th == pytest.approx(0.05)
    assert dx == pytest.approx(20 * np.sin(0.05)) and dy == pytest.approx(20 * (1 - np.cos(0.05)))


@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_dlt_matches_findhomography(noise):
    rng = np.random.default_rng(3)
    H = np.array([[0.9, 0.1, 20], [-0.05, 1.1, -10], [2e-4, 1e-4, 1]])
    src = rng.uniform(0, 640, (40, 2))
    dst = g.apply(H, src) + rng.normal(0, noise, (40, 2))
    ours = g.homography_dlt(src, dst)
    cv, _ = cv2.findHomography(src, dst, 0)
    if noise == 0:
        np.testing.assert_allclose(ours, H, rtol=1e-8, atol=1e-10)
    # both least-squares fits agree to well under a pixel over the image
    grid = np.stack(np.meshgrid(np.linspace(0, 640, 9), np.linspace(0, 640, 9)), -1).reshape(-1, 2)
    assert np.abs(g.apply(ours, grid) - g.apply(cv, grid)).max() < (1e-4 if noise == 0 else 0.3)


def test_dlt_errors():
    with pytest.raises(TarmacError, match="at least 4"):
        g.homography_dlt(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(TarmacError, match="degenerate"):
        line = np.c_[np.arange(6.0), 2 * np.arange(6.0)]
        g.homography_dlt(line, line)


def test_birdseye_homography_puts_ground_points_at_their_metric_pixel():
    Tvc = mount()
    bev = g.BirdsEye((4.0, 24.0), (-6.0, 6.0), 0.05)
    assert bev.size == (240, 400)
    pts = ground_points(seed=2)
    pts = pts[(pts[:, 0] < 24) & (np.abs(pts[:, 1]) < 6)]
    H = bev.homography(K, Tvc)
    got = g.apply(H, project(Tvc, pts))
    np.testing.assert_allclose(got, bev.pixel_of_ground(pts[:, :2]), atol=1e-6)
    # pixel (0, 0) centre is the far-left corner
    np.testing.assert_allclose(bev.ground_of_pixel([[0, 0]]), [[24 - 0.025, 6 - 0.025]])
    vis = bev.visible(K, Tvc, (960, 720))
    assert vis[360, 120] and not vis[-1, 0] and vis.mean() > 0.3  # 6 m ahead seen; 4 m, 6 m left not


def test_lens_and_homography_in_one_table():
    Tvc = mount()
    bev = g.BirdsEye((5.0, 20.0), (-4.0, 4.0), 0.1)
    H = bev.homography(K, Tvc)
    mx, my = g.homography_maps(H, bev.size, camera_matrix=K, dist_coeffs=DIST)
    pts = np.c_[bev.ground_of_pixel([[10, 20], [40, 100], [70, 140]]), np.zeros(3)]
    want = project(Tvc, pts, DIST)  # where the distorted camera sees those ground points
    got = np.c_[mx[[20, 100, 140], [10, 40, 70]], my[[20, 100, 140], [10, 40, 70]]]
    np.testing.assert_allclose(got, want, atol=2e-3)
    table = g.homography_table(H, bev.size, camera_matrix=K, dist_coeffs=DIST, n_lines=256, fill_beyond_reach=True)
    assert table[0].shape == (bev.height, bev.width)


def test_load_save_homography(tmp_path):
    H = np.array([[1.0, 0.2, 3], [0.1, 0.9, -4], [1e-4, 2e-5, 1]])
    p = tmp_path / "H.txt"
    g.save_homography(p, H)
    np.testing.assert_array_equal(g.load_homography(p), H)
    p.write_text("1 0 0\n0 1 0\n")
    with pytest.raises(TarmacError, match="3x3"):
        g.load_homography(p)
    p.write_text("1 0 0\n0 x 0\n0 0 1\n")
    with pytest.raises(TarmacError, match="not a number"):
        g.load_homography(p)
    p.write_text("0 0 0\n0 0 0\n0 0 0\n")
    with pytest.raises(TarmacError, match="singular"):
        g.load_homography(p)
    with pytest.raises(TarmacError, match="cannot read"):
        g.load_homography(tmp_path / "missing.txt")


def test_cache_row_offset_lets_a_birdseye_view_reach_its_rows():
    """The scene's visible camera, 5-30 m at 0.1 m/px: without an offset the rows are out of
    the 256-line cache's reach; shifted down by the offset, none is."""
    from tarmac.models.warp import warp_model
    from tarmac.scene.cameras import default_vis_camera

    cam = default_vis_camera()
    K = cam.calib.camera_matrix
    bev = g.BirdsEye((5.0, 30.0), (-8.0, 8.0), 0.1)
    H = bev.homography(K, cam.T_vehicle_camera)
    src = cv2.GaussianBlur(np.random.default_rng(0).integers(1, 256, (720, 960), dtype=np.uint8), (5, 5), 1.5)
    ref = cv2.warpPerspective(src, H, bev.size, flags=cv2.INTER_LINEAR)
    vis = bev.visible(K, cam.T_vehicle_camera, (960, 720))
    inner = cv2.erode(vis.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    plain = warp_model(src, H, size=bev.size, n_lines=256)
    assert (plain[inner] == 0).mean() > 0.5  # most of the view is beyond the reach: filled
    H2, frame, off, fits = g.cache_row_offset(H, bev.size, (960, 720), 256)
    assert fits and off > 0 and frame == (bev.width, bev.height + off)
    out = warp_model(src, H2, size=frame, n_lines=256)[off:]
    d = np.abs(out.astype(int) - ref)[inner]
    assert (out[inner] == 0).sum() == 0 and d.max() <= 12 and d.mean() < 1.0
    # 0.05 m/px spreads the rows over more than 256 lines
    bev2 = g.BirdsEye((5.0, 30.0), (-8.0, 8.0), 0.05)
    assert not g.cache_row_offset(bev2.homography(K, cam.T_vehicle_camera), bev2.size, (960, 720), 256)[3]

"""Rendered sequences through the files on disk: exact geometry, depth, determinism.

Everything here goes through ``generate_sequence`` -> files -> ``load_sequence`` and uses only
what a user of the folder has: ``landmarks.csv``, ``groundtruth.csv``, ``calib/*.yaml``,
``extrinsics.yaml`` and OpenCV's own projection.  Sensors at half size keep it quick; the
lenses and mounts are the full-size ones (``SceneCamera.scaled``).
"""

from __future__ import annotations

import hashlib

import cv2
import numpy as np
import pytest

from tarmac.scene.generate import generate_sequence
from tarmac.scene.sequence import load_sequence, validate_sequence

SCALE = 0.5
#: Tolerances of the light-centroid check (px): the visible camera images a light as a bright
#: disc on a dark night background; in LWIR the lamp housing is a faint warm spot among
#: fixed-pattern and temporal noise, so single centroids scatter more.
VIS_TOL_PX = 0.5
IR_MEDIAN_TOL_PX = 0.5
IR_MAX_TOL_PX = 2.0


@pytest.fixture(scope="module")
def night(tmp_path_factory):
    """Three two-frame sequences at night: at rest, on the first straight, in the turn."""
    out = []
    for start in (0.0, 15.0, 30.0):
        root = tmp_path_factory.mktemp("night") / "seq"
        generate_sequence(root, preset="night", frames=2, seed=3, scale=SCALE, start=start, progress=False)
        out.append(load_sequence(root, decode="all"))
    return out


def _project(seq, cam, i, P):
    T_cw = np.linalg.inv(seq.poses[i] @ seq.T_vehicle_camera[cam])
    cal = seq.calib[cam]
    rvec, _ = cv2.Rodrigues(T_cw[:3, :3])
    uv, _ = cv2.projectPoints(P.reshape(-1, 1, 3), rvec, T_cw[:3, 3], cal.camera_matrix, cal.dist_coeffs)
    z = P @ T_cw[2, :3] + T_cw[2, 3]
    return uv.reshape(-1, 2), z


def _light_centroid_errors(seq, cam, i):
    """Offsets (px) between projected landmark lights and the centroid of their rendered blob,
    for lights closer than 80 m, inside the image, isolated from other lights, with no obstacle
    in their window (occlusion)."""
    keep = np.array([k.startswith("light") for k in seq.landmarks.kinds])
    P = seq.landmarks.xyz[keep]
    uv, z = _project(seq, cam, i, P)
    cal = seq.calib[cam]
    W, H = cal.image_size
    radius_px = cal.camera_matrix[0, 0] * 0.12 / np.maximum(z, 0.5)  # discs of ~0.12 m radius
    half = np.ceil(2 * radius_px + 3).astype(int)
    inside = (z > 1) & (z < 80) & (uv[:, 0] > half) & (uv[:, 0] < W - 1 - half) & (uv[:, 1] > half) & (uv[:, 1] < H - 1 - half)
    img = seq.image(cam, i).astype(np.float64)
    if img.ndim == 3:
        img = img.sum(axis=2)
    obstacle = seq.truth(i, cam).obstacle
    errors = []
    for j in np.nonzero(inside)[0]:
        h = half[j]
        others = np.hypot(*(uv[inside] - uv[j]).T)
        if np.sort(others)[1] < 2 * h + 2:
            continue
        iu, iv = int(round(uv[j, 0])), int(round(uv[j, 1]))
        if obstacle[iv - h:iv + h + 1, iu - h:iu + h + 1].any():
            continue
        win = img[iv - h:iv + h + 1, iu - h:iu + h + 1]
        yy, xx = np.mgrid[-h:h + 1, -h:h + 1]
        border = np.zeros(win.shape, bool)
        border[[0, -1]] = True
        border[:, [0, -1]] = True
        # background: a plane fitted to the window's border (the ground brightens downwards)
        A = np.column_stack([np.ones(border.sum()), xx[border], yy[border]])
        c, *_ = np.linalg.lstsq(A, win[border], rcond=None)
        r = win - (c[0] + c[1] * xx + c[2] * yy)
        w = np.where(r > 0.5 * r.max(), r, 0.0)
        assert w.sum() > 0, f"{cam} frame {i}: no blob at the projection of a light"
        errors.append(np.hypot((w * xx).sum() / w.sum() + iu - uv[j, 0], (w * yy).sum() / w.sum() + iv - uv[j, 1]))
    return np.array(errors)


def test_landmark_lights_land_on_their_pixels(night):
    vis, ir = [], []
    for seq in night:
        for i in range(len(seq)):
            vis.append(_light_centroid_errors(seq, "vis", i))
            ir.append(_light_centroid_errors(seq, "ir", i))
    vis, ir = np.concatenate(vis), np.concatenate(ir)
    assert vis.size >= 20 and ir.size >= 20, (vis.size, ir.size)  # enough isolated lights seen
    assert vis.max() < VIS_TOL_PX, vis
    assert np.median(ir) < IR_MEDIAN_TOL_PX and ir.max() < IR_MAX_TOL_PX, ir


def test_a_wrong_pose_is_detected(night):
    """The check above is sensitive: a 0.3 deg yaw error in the pose moves lights by ~2 px."""
    seq = night[0]
    good = _light_centroid_errors(seq, "vis", 0)
    yaw = np.radians(0.3)
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    saved = seq.poses[0].copy()
    try:
        seq.poses[0, :3, :3] = R @ seq.poses[0, :3, :3]
        with pytest.raises(AssertionError):
            bad = _light_centroid_errors(seq, "vis", 0)
            assert bad.max() < VIS_TOL_PX
    finally:
        seq.poses[0] = saved
    assert good.max() < VIS_TOL_PX


@pytest.mark.parametrize("cam", ["vis", "ir"])
def test_depth_agrees_with_pose(night, cam):
    """Back-project ground pixels with the calibration file, intersect with z = 0 using the
    ground-truth pose and extrinsics: the stored depth is that intersection's camera z."""
    for seq in night:
        cal = seq.calib[cam]
        W, H = cal.image_size
        for i in range(len(seq)):
            t = seq.truth(i, cam)
            assert t.ground.any() and not (t.ground & t.obstacle).any()
            v, u = np.nonzero(t.ground)
            sel = np.linspace(0, u.size - 1, 4000).astype(int)
            u, v = u[sel], v[sel]
            xy = cv2.undistortPoints(np.column_stack([u, v]).astype(np.float64).reshape(-1, 1, 2),
                                     cal.camera_matrix, cal.dist_coeffs,
                                     criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)).reshape(-1, 2)
            rays = np.column_stack([xy, np.ones(len(xy))])  # z = 1: the ray parameter is the depth
            T_wc = seq.poses[i] @ seq.T_vehicle_camera[cam]
            d_world = rays @ T_wc[:3, :3].T
            depth = -T_wc[2, 3] / d_world[:, 2]
            stored = t.depth[v, u]
            rel = np.abs(stored - depth) / depth
            assert np.all(depth > 0)
            assert np.median(rel) < 1e-5 and rel.max() < 1e-3, (cam, i, rel.max())
            # no surface (sky) is stored as 0, obstacles lie in front of the ground behind them
            sky = ~t.ground & ~t.obstacle
            assert np.all(t.depth[sky] == 0) and np.all(t.depth[t.obstacle] > 0)


def _hashes(root):
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_same_seed_identical_files(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for root, seed in ((a, 1), (b, 1), (c, 2)):
        generate_sequence(root, preset="fog", frames=2, seed=seed, scale=0.25, progress=False)
    ha, hb, hc = _hashes(a), _hashes(b), _hashes(c)
    assert len(ha) > 20 and ha == hb
    assert ha.keys() == hc.keys()
    differ = {k for k in ha if ha[k] != hc[k]}
    # a different seed changes the images, the motion and the sensors' noise
    for k in ("ir/000000.png", "vis/000001.png", "groundtruth.csv", "imu.csv", "odometry.csv", "meta.yaml"):
        assert k in differ
    validate_sequence(c)


def test_refuses_to_overwrite(tmp_path):
    from tarmac.errors import TarmacError

    root = tmp_path / "s"
    generate_sequence(root, preset="clear", frames=1, scale=0.25, progress=False)
    with pytest.raises(TarmacError, match="not empty"):
        generate_sequence(root, preset="clear", frames=1, scale=0.25, progress=False)
    generate_sequence(root, preset="rain", frames=1, scale=0.25, progress=False, force=True)
    assert load_sequence(root).meta["preset"] == "rain"


def test_interrupted_generation_leaves_whole_frames(tmp_path, monkeypatch):
    """An interruption after two frames: no half-written file, and the validator says the
    sequence is incomplete."""
    import tarmac.scene.generate as gen
    from tarmac.errors import TarmacError

    real = gen.render_views
    calls = []

    def flaky(*args, **kw):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*args, **kw)

    monkeypatch.setattr(gen, "render_views", flaky)
    root = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        generate_sequence(root, preset="clear", frames=5, scale=0.25, progress=False)
    assert not list(root.rglob("*.tmp"))
    assert sorted(p.name for p in (root / "ir").iterdir()) == ["000000.png", "000001.png"]
    with pytest.raises(TarmacError, match="groundtruth.csv has 5 poses but the sequence has 2 frames.*interrupted"):
        validate_sequence(root)


@pytest.mark.parametrize("cam", ["vis", "ir"])
def test_marking_corner_landmarks_lie_on_the_rendered_ground(night, cam):
    """Ground landmarks (marking corners, z = 0) projected with the files' pose and calibration
    fall on ground pixels whose stored depth brackets the landmark's own camera depth.

    This ties landmarks, poses, extrinsics and depth together in height and tilt (raising the
    corners by 0.3 m fails every one of them); a shift along the ground plane stays consistent
    with a flat ground, which the light-centroid test above covers instead."""
    checked = 0
    for seq in night:
        keep = np.array([k.startswith("corner") for k in seq.landmarks.kinds])
        P = seq.landmarks.xyz[keep]
        assert np.all(P[:, 2] == 0.0)
        W, H = seq.calib[cam].image_size
        for i in range(len(seq)):
            uv, z = _project(seq, cam, i, P)
            t = seq.truth(i, cam)
            inside = (z > 1) & (uv[:, 0] >= 1) & (uv[:, 0] <= W - 2) & (uv[:, 1] >= 1) & (uv[:, 1] <= H - 2)
            for (u, v), zj in zip(uv[inside], z[inside]):
                iu, iv = int(round(u)), int(round(v))
                if t.obstacle[iv - 1:iv + 2, iu - 1:iu + 2].any():
                    continue  # hidden or at an obstacle's edge
                assert t.ground[iv, iu]
                win = t.depth[iv - 1:iv + 2, iu - 1:iu + 2]
                assert win.min() * (1 - 1e-4) <= zj <= win.max() * (1 + 1e-4), (cam, i, zj, win)
                checked += 1
    assert checked >= 20, checked


def test_worker_processes_write_the_same_files(tmp_path):
    """Two worker processes (forced at a small size) write byte-identical files to one process
    with the cameras on threads, dropped / blurred frames and a gain jump included."""
    from tarmac.scene.generate import frame_workers, scene_cameras

    kw = dict(preset="rain", frames=4, seed=3, scale=0.12, start=20.0, progress=False, nuc_period=3,
              drop_frames=(2,), blur_frames=(1,), gain_jump=(3, 0.7))
    generate_sequence(tmp_path / "one", workers=1, **kw)
    generate_sequence(tmp_path / "two", workers=2, **kw)
    ha, hb = _hashes(tmp_path / "one"), _hashes(tmp_path / "two")
    assert len(ha) > 35 and ha == hb
    assert frame_workers(None, 40, scene_cameras(0.25)) == 1  # small frames: one process
    assert frame_workers(None, 1, scene_cameras(1.0)) == 1  # one frame: one process


def test_worker_error_stops_cleanly(tmp_path, monkeypatch):
    """A user error raised in a worker process reaches the caller as that error; the frames
    before it are written whole, in order, nothing after it, no temporary file."""
    import tarmac.scene.generate as gen
    from tarmac.errors import TarmacError

    real = gen.render_views

    def failing(*args, frame, **kw):
        if frame == 3:
            raise TarmacError("frame 3 failed")
        return real(*args, frame=frame, **kw)

    monkeypatch.setattr(gen, "render_views", failing)  # (inherited by the forked workers)
    root = tmp_path / "s"
    with pytest.raises(TarmacError, match="frame 3 failed"):
        generate_sequence(root, preset="clear", frames=6, scale=0.12, progress=False, workers=2)
    assert not list(root.rglob("*.tmp"))
    assert sorted(p.name for p in (root / "vis").iterdir()) == ["000000.png", "000001.png", "000002.png"]
    with pytest.raises(TarmacError, match="workers must be"):
        generate_sequence(tmp_path / "w", preset="clear", frames=2, scale=0.2, progress=False, workers=0)


def test_dead_worker_is_a_clean_error(tmp_path, monkeypatch):
    """A worker process that dies (here: exits mid-frame) ends the run with a clear error instead
    of waiting for it forever."""
    import os

    import tarmac.scene.generate as gen
    from tarmac.errors import TarmacError

    real = gen.render_views

    def dying(*args, frame, **kw):
        if frame == 2:
            os._exit(3)
        return real(*args, frame=frame, **kw)

    monkeypatch.setattr(gen, "render_views", dying)
    with pytest.raises(TarmacError, match="worker process died"):
        generate_sequence(tmp_path / "s", preset="clear", frames=4, scale=0.12, progress=False, workers=2)


def test_interrupt_stops_the_workers(tmp_path, monkeypatch):
    """Ctrl-C in the parent (here: raised while it writes frame 1) reaches the caller and leaves
    no worker process behind; frame 0 is whole, no temporary file."""
    import multiprocessing

    from tarmac.scene.sequence import SequenceWriter

    real = SequenceWriter.write_encoded
    written = []

    def interrupted(files):
        if written:
            raise KeyboardInterrupt
        written.append(1)
        real(files)

    monkeypatch.setattr(SequenceWriter, "write_encoded", staticmethod(interrupted))
    root = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        generate_sequence(root, preset="clear", frames=8, scale=0.12, progress=False, workers=2)
    assert not multiprocessing.active_children()
    assert not list(root.rglob("*.tmp"))
    assert sorted(p.name for p in (root / "vis").iterdir()) == ["000000.png"]

"""EKF-SLAM host: the fixed-point ZNCC model, the measurement model, and whole runs on a small
rendered sequence with injected faults (gap, flat NUC frame, thermal gain jump)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tarmac.slam import ekf as E
from tarmac.slam import zncc


# ------------------------------------------------------------------ ZNCC model

def test_isqrt_exact():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.integers(0, 2 ** 56, 5000, dtype=np.int64), np.arange(0, 2000),
                        np.array([(2 ** 28 - 1) ** 2, (2 ** 28 - 1) ** 2 - 1, 2 ** 56 - 1])]).astype(np.int64)
    got = zncc.isqrt64(x)
    want = np.array([math.isqrt(int(v)) for v in x])
    assert np.array_equal(got, want)


def test_zncc_matches_float_and_bounds():
    rng = np.random.default_rng(2)
    sig = rng.integers(0, 256, (11, 11), dtype=np.uint8)
    region = rng.integers(0, 256, (30, 40), dtype=np.uint8)
    region[7:18, 9:20] = sig
    s = zncc.zncc_map(sig, region)
    assert s.shape == (20, 30) and s.dtype == np.int32
    assert s[7, 9] == zncc.ONE and s.max() == zncc.ONE and s.min() >= -zncc.ONE
    for (y, x) in [(0, 0), (3, 17), (19, 29)]:
        ref = zncc.zncc_reference(sig, region[y:y + 11, x:x + 11])
        assert abs(s[y, x] / zncc.ONE - ref) <= 1.5 / zncc.ONE


def test_zncc_gain_offset_and_flat():
    rng = np.random.default_rng(3)
    sig = rng.integers(40, 200, (11, 11), dtype=np.uint8)
    win = np.clip(0.5 * sig.astype(float) + 30, 0, 255).round().astype(np.uint8)  # a gain jump
    assert zncc.zncc_map(sig, win)[0, 0] > 0.99 * zncc.ONE
    inv = (255 - sig).astype(np.uint8)
    assert zncc.zncc_map(sig, inv)[0, 0] == -zncc.ONE
    assert zncc.zncc_map(sig, np.full((11, 11), 77, np.uint8))[0, 0] == 0  # NUC frame: no match


def test_search_finds_patch_with_subpixel():
    rng = np.random.default_rng(4)
    img = (rng.random((80, 100)) * 255).astype(np.uint8)
    import cv2
    img = cv2.GaussianBlur(img, (0, 0), 1.5)
    sig = img[40 - 5:40 + 6, 55 - 5:55 + 6].copy()
    x, y, best, second, dx, dy = zncc.search(sig, img, 45, 30, 65, 50)
    assert (x, y, best) == (55, 40, zncc.ONE) and second < best and abs(dx) < 0.05 and abs(dy) < 0.05
    assert zncc.search(sig, img, 200, 200, 210, 210) is None


# ------------------------------------------------------------------ measurement model

def _cam():
    T = np.eye(4)
    T[:3, :3] = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], float)  # camera z = vehicle x
    T[:3, 3] = [1.5, 0, 1.7]
    return E.Camera(np.array([[350, 0, 256], [0, 350, 192], [0, 0, 1.0]]), (512, 384), T)


def test_landmark_init_reprojects_and_jacobian():
    cam = _cam()
    r = np.array([3.0, -1.0, 0.0, *E.quat_exp(np.array([0, 0, 0.3])), 5.0, 1.0, 0.0])
    lm = E.init_landmark(cam, r, np.array([300.0, 150.0]), 0.1)
    h, z = E.project(cam, r, lm[None])
    assert z[0] > 0 and np.allclose(h[0], [300, 150], atol=1e-9)
    # world point at depth 1/rho along the ray, from another pose: the same pixel as a pinhole
    p = lm[:3] + E.direction(lm[3], lm[4]) / lm[5]
    r2 = r.copy()
    r2[:3] += [2.0, 0.5, 0.0]
    R_wc, t_wc = cam.world_pose(r2)
    pc = R_wc.T @ (p - t_wc)
    h2, _ = E.project(cam, r2, lm[None])
    assert np.allclose(h2[0], [350 * pc[0] / pc[2] + 256, 350 * pc[1] / pc[2] + 192], atol=1e-9)
    _, _, Hr, Hl = E.project_jac(cam, r2, lm[None])
    d = np.zeros(E.NL)
    d[5] = 1e-4
    dh = E.project(cam, r2, (lm + d)[None])[0][0] - h2[0]
    assert np.allclose(Hl[0] @ d, dh, rtol=1e-3, atol=1e-7)


def test_odometry_step_straight_and_turn():
    r = np.array([0, 0, 0, 1, 0, 0, 0, 0, 0, 0], float)
    for _ in range(30):
        r = E.step_odometry(r, np.array([10.0, 0.0]), 1 / 30)
    assert np.allclose(r[:3], [10, 0, 0]) and np.allclose(r[7:10], [10, 0, 0])
    r = np.array([0, 0, 0, 1, 0, 0, 0, 0, 0, 0], float)
    for _ in range(300):
        r = E.step_odometry(r, np.array([1.0, np.pi / 10]), 1 / 30)  # half circle, radius 10/pi
    assert np.allclose(r[:2], [0, 2 * 10 / np.pi], atol=1e-3)


# ------------------------------------------------------------------ whole runs

@pytest.fixture(scope="module")
def small_seq(tmp_path_factory):
    """A 24-frame quarter-size drive (IR + visible), moving (starts 12 s along the route)."""
    from tarmac.scene.generate import generate_sequence
    out = tmp_path_factory.mktemp("slamseq") / "seq"
    generate_sequence(out, preset="clear", frames=24, seed=0, progress=False, scale=0.25, start=12.0)
    return out


def _run(seq_dir, out, *extra):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "tarmac.cli", "slam", str(seq_dir), "-o", str(out), "--no-progress",
                           *extra], capture_output=True, text=True, env=env)


def _pos_err(out, seq):
    from tarmac.scene.sequence import load_sequence
    s = load_sequence(seq)
    est = np.loadtxt(out / "trajectory.tum")
    gt_t = s.times
    idx = np.searchsorted(gt_t, est[:, 0] - 1e-6)
    return np.linalg.norm(est[:, 1:4] - s.poses[idx, :3, 3], axis=1), est


@pytest.mark.parametrize("camera", ["ir", "vis"])
def test_slam_run_tracks(small_seq, tmp_path, camera):
    out = tmp_path / "o"
    p = _run(small_seq, out, "--camera", camera)
    assert p.returncode == 0, p.stderr
    for f in ("trajectory.tum", "dead_reckoning.tum", "frames.csv", "landmarks.csv", "stats.yaml"):
        assert (out / f).is_file()
    err, est = _pos_err(out, small_seq)
    assert len(est) == 24 and err.max() < 0.5
    import csv
    rows = list(csv.DictReader((out / "frames.csv").read_text().splitlines()))
    assert sum(int(r["inliers"]) for r in rows[2:]) / (len(rows) - 2) >= 3  # it really observes
    assert max(int(r["landmarks"]) for r in rows) <= 30


def test_slam_faults_predict_through(small_seq, tmp_path):
    out = tmp_path / "f"
    p = _run(small_seq, out, "--camera", "ir", "--fault", "drop:8", "--fault", "flat:12", "--fault", "gain:16:0.6:40")
    assert p.returncode == 0, p.stderr
    import csv
    rows = {int(r["frame"]): r for r in csv.DictReader((out / "frames.csv").read_text().splitlines())}
    assert 8 not in rows and "gap" in rows[9]["events"]
    assert "flat" in rows[12]["events"] and rows[12]["searched"] == "0" and rows[12]["new"] == "0"
    assert "inject-gain" in rows[16]["events"] and int(rows[17]["inliers"]) >= 3  # ZNCC ignores the gain jump
    err, _ = _pos_err(out, small_seq)
    assert err.max() < 0.5


def test_slam_eval_writes_metrics(small_seq, tmp_path):
    out = tmp_path / "e"
    assert _run(small_seq, out, "--camera", "ir").returncode == 0
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "slam-eval", str(out), str(small_seq)],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    import yaml
    rep = yaml.safe_load((out / "eval.yaml").read_text())
    assert rep["slam"]["poses"] == 24 and 0 <= rep["slam"]["ate_rmse_m"] < 0.5
    assert (out / "trajectory.png").stat().st_size > 1000


def _same_run(a, b):
    """Two output folders hold the same estimate: trajectory, dead reckoning, landmark map and
    the per-frame counts (not the timings)."""
    import csv
    for f in ("trajectory.tum", "dead_reckoning.tum", "landmarks.csv"):
        assert (a / f).read_text() == (b / f).read_text(), f
    keys = ("frame", "searched", "matched", "inliers", "rescued", "new", "deleted", "landmarks", "events")
    ra = [{k: r[k] for k in keys} for r in csv.DictReader((a / "frames.csv").read_text().splitlines())]
    rb = [{k: r[k] for k in keys} for r in csv.DictReader((b / "frames.csv").read_text().splitlines())]
    assert ra == rb


def test_slam_rtl_backend_equals_model_short(small_seq, tmp_path):
    """``--backend rtl``: the frames' active searches on the core (Verilator), 3 frames (two of
    them searched): the same estimate as the model backend (about 10 s of CPU)."""
    p = _run(small_seq, tmp_path / "r", "--camera", "ir", "--backend", "rtl", "--frames", "3")
    assert p.returncode == 0, p.stderr
    assert _run(small_seq, tmp_path / "m", "--camera", "ir", "--frames", "3").returncode == 0
    _same_run(tmp_path / "r", tmp_path / "m")
    import csv
    rows = list(csv.DictReader((tmp_path / "r" / "frames.csv").read_text().splitlines()))
    assert sum(int(r["matched"]) for r in rows) >= 6      # the core really found the landmarks


@pytest.mark.slow
def test_slam_rtl_backend_equals_model(small_seq, tmp_path):
    """The whole 24-frame drive with a thermal gain jump on the RTL backend (about 100 s of CPU,
    one simulation a frame): trajectory, map and per-frame counts == the model backend's."""
    extra = ("--camera", "ir", "--fault", "gain:12:0.6:40")
    p = _run(small_seq, tmp_path / "r", *extra, "--backend", "rtl")
    assert p.returncode == 0, p.stderr
    assert _run(small_seq, tmp_path / "m", *extra).returncode == 0
    _same_run(tmp_path / "r", tmp_path / "m")


def test_slam_min_margin_rejects_ambiguous_matches(small_seq, tmp_path):
    """--min-margin: a match whose second best comes within the margin of the best is refused;
    with a margin of 2 (the whole ZNCC range) nothing is accepted and the filter coasts."""
    import csv
    p = _run(small_seq, tmp_path / "m", "--camera", "ir", "--frames", "4", "--min-margin", "2")
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader((tmp_path / "m" / "frames.csv").read_text().splitlines()))
    assert all(r["matched"] == "0" for r in rows) and all("lost" in r["events"] for r in rows[1:])
    assert int(rows[1]["searched"]) >= 3


def test_self_match_tells_edges_from_corners():
    """The birth test (--birth-distinct): a point on a straight edge matches itself shifted along
    the edge (second best outside the 3x3 near +1); a corner does not."""
    from tarmac.slam.run import self_match
    rng = np.random.default_rng(3)
    img = np.full((60, 60), 40, np.uint8)
    img[30:, :] = 200                                   # a horizontal edge across the image
    img[5:25, 5:25] = 220                               # a square: corner at (24, 24)
    img = np.clip(img.astype(int) + rng.integers(-2, 3, img.shape), 0, 255).astype(np.uint8)

    def sig(x, y):
        return img[y - zncc.HALF:y + zncc.HALF + 1, x - zncc.HALF:x + zncc.HALF + 1].copy()

    edge = self_match(sig(40, 30), img, 40, 30, 4)
    corner = self_match(sig(24, 24), img, 24, 24, 4)
    assert edge >= 0.97 * zncc.ONE
    assert corner < 0.9 * zncc.ONE
    assert self_match(sig(40, 30), img[:11, :11], 5, 5, 4) == -zncc.ONE   # no window 2 px away fits


def test_slam_bad_input(small_seq, tmp_path):
    p = _run(small_seq, tmp_path / "bd", "--birth-distinct", "1.5")
    assert p.returncode != 0 and "--birth-distinct" in p.stderr
    p = _run(small_seq, tmp_path / "mm", "--min-margin", "-1")
    assert p.returncode != 0 and "--min-margin" in p.stderr
    p = _run(small_seq, tmp_path / "y", "--fault", "bogus")
    assert p.returncode != 0 and "--fault" in p.stderr and not (tmp_path / "y").exists()
    p = _run(small_seq, tmp_path / "g", "--ground-sigma", "-1")
    assert p.returncode != 0 and "--ground-sigma" in p.stderr and not (tmp_path / "g").exists()
    p = _run(tmp_path / "nope", tmp_path / "z")
    assert p.returncode != 0 and not (tmp_path / "z").exists()


def test_euroc_static_stays_put(shared_data, tmp_path):
    """Real EuRoC V1_01 frames while the MAV sits on the ground: the estimate must not wander
    (indoor depth prior: 3 m; constant-velocity motion from rest)."""
    from tarmac.scene.euroc import import_euroc
    src = shared_data("vo_euroc_v1_01_static")
    seq = import_euroc(src, tmp_path / "seq")
    out = tmp_path / "o"
    p = _run(seq, out, "--camera", "vis", "--motion", "none", "--rho0", "0.3", "--sigma-rho", "0.3")
    assert p.returncode == 0, p.stderr
    est = np.loadtxt(out / "trajectory.tum")
    assert len(est) >= 10
    assert np.linalg.norm(est[:, 1:4] - est[0, 1:4], axis=1).max() < 0.01


def test_rendered_faults_nuc_drop_blur_gain(tmp_path):
    """Faults rendered by the scene generator (NUC shutter frames, a frame lost in transmission,
    motion blur, a thermal AGC gain switch) are recognised from the data alone (flat by contrast,
    gap by time stamps, blur by gradients, gain by the raw contrast jump), the filter predicts
    through them and stays on the ground truth."""
    from tarmac.scene.generate import generate_sequence
    seq = generate_sequence(tmp_path / "seq", preset="night", frames=18, seed=1, progress=False, scale=0.25,
                            start=12.0, nuc_period=8, drop_frames=(11,), cameras=("ir",),
                            blur_frames=(4,), blur_px=9, gain_jump=(10, 0.6))
    out = tmp_path / "o"
    p = _run(seq, out, "--camera", "ir")
    assert p.returncode == 0, p.stderr
    import csv
    rows = list(csv.DictReader((out / "frames.csv").read_text().splitlines()))
    assert len(rows) == 18  # every written frame is processed
    ev = {int(r["frame"]): r["events"] for r in rows if r["events"]}
    assert [k for k, e in ev.items() if "flat" in e] == [7, 14]   # NUC frames, numbered as written
    assert [k for k, e in ev.items() if "gap" in e] == [11]
    assert [k for k, e in ev.items() if "blur" in e] == [4]
    assert [k for k, e in ev.items() if "gain" in e] == [10]
    assert int(rows[4]["new"]) == 0                                # no signature from a blurred frame
    assert all(int(rows[k]["matched"]) >= 2 for k in (4, 10, 11))  # tracking goes on through them
    err, _ = _pos_err(out, seq)
    assert err.max() < 0.5


def test_generator_blur_and_gain_jump():
    from tarmac.scene.generate import ir_gain_jump, motion_blur
    img = np.zeros((5, 20), np.uint8)
    img[:, 10] = 90
    b = motion_blur(img, 9)
    assert b.dtype == np.uint8 and np.array_equal(b[:, 6:15], np.full((5, 9), 10)) and b[:, :6].max() == 0
    c = np.array([[1000, 2000], [3000, 4000]], np.uint16)
    g = ir_gain_jump(c, 0.5)
    assert g.dtype == np.uint16 and np.array_equal(g, [[1750, 2250], [2750, 3250]])


def test_ground_vehicle_height(small_seq, tmp_path):
    """--ground-sigma holds the height of a taxiing vehicle (the apron is flat)."""
    out = tmp_path / "g"
    assert _run(small_seq, out, "--camera", "ir", "--ground-sigma", "0.02", "--level-sigma", "0.005",
                "--ground-points", "0.05").returncode == 0
    err, est = _pos_err(out, small_seq)
    assert np.abs(est[:, 3] - est[0, 3]).max() < 0.05 and err.max() < 0.5
    assert np.abs(est[:, 4:6]).max() < 0.01                     # level: q_x, q_y (roll / 2, pitch / 2)
    import csv
    lm = list(csv.DictReader((out / "landmarks.csv").read_text().splitlines()))
    assert sum(r["ground"] != "" for r in lm) >= 5                    # rays below the horizon start on the ground
    assert all(abs(float(r["z"])) < 0.3 for r in lm if r["ground"] == "ground")  # confirmed ones stay there


def test_level_hold_alone_is_the_odometry_default(small_seq, tmp_path):
    """The level hold (roll = pitch = 0 within --level-sigma) works without the height hold and is
    on by default with the odometry (the planar ground-vehicle model), off with --level-sigma 0."""
    import yaml
    for name, extra in (("d", ()), ("off", ("--level-sigma", "0"))):
        assert _run(small_seq, tmp_path / name, "--camera", "vis", "--frames", "12", *extra).returncode == 0
    on, off = (np.loadtxt(tmp_path / n / "trajectory.tum") for n in ("d", "off"))
    assert yaml.safe_load((tmp_path / "d" / "stats.yaml").read_text())["level_sigma"] == 0.005
    assert np.abs(on[:, 4:6]).max() < 0.004                   # q_x, q_y: roll / 2, pitch / 2 within 0.46 deg
    assert np.abs(off[:, 4:6]).max() > np.abs(on[:, 4:6]).max()


def test_flat_field_removes_the_image_fixed_vignette(small_seq):
    """--flat-field: the lab two-point correction (calib/ir_flat_*.png) before the 8-bit stretch.
    The lens vignette (dark corners, fixed in the image: tracked as points at infinity it holds
    the heading while the vehicle turns) is in the raw counts of a uniform black body and gone
    after the correction; the frames the filter sees are the corrected ones."""
    import cv2
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig, to8
    seq = load_sequence(small_seq)
    assert Slam(seq, SlamConfig(camera="ir")).flat is None
    sl = Slam(seq, SlamConfig(camera="ir", flat_field=True))
    assert sl.flat is not None
    hot = seq.ir_flat()[1]

    def falloff(img):
        f = img.astype(float) - 4096.0 * (img is not hot)   # counts above the corrected level / raw
        h, w = f.shape
        return np.mean([f[:6, :6].mean(), f[-6:, -6:].mean()]) / f[h // 2 - 8:h // 2 + 8, w // 2 - 8:w // 2 + 8].mean()
    assert falloff(hot) < 0.97                              # the raw black body: dark corners
    assert abs(falloff(sl.flat.apply(hot)) - 1.0) < 0.01    # flat after the correction
    i, _, img, _, _ = next(sl.frames())
    ref = cv2.remap(to8(sl.flat.apply(seq.image("ir", 0))), *sl.maps, cv2.INTER_LINEAR)
    assert i == 0 and np.array_equal(img, ref)


def test_aperture_covariance_of_edges_and_corners():
    """--aperture-max: an edge signature's measurement sigma grows along the edge (up to the
    factor), a corner's stays isotropic-ish; across the edge it is pixel_sigma."""
    from tarmac.slam.run import Slam
    sl = Slam.__new__(Slam)
    from tarmac.slam.run import SlamConfig
    sl.cfg = SlamConfig(aperture_max=4.0, pixel_sigma=1.0)
    rng = np.random.default_rng(0)
    edge = np.full((11, 11), 40.0)
    edge[6:, :] = 200                                      # horizontal edge: slides along x
    corner = np.full((11, 11), 40.0)
    corner[6:, 6:] = 200
    R_e = sl._aperture_R((edge + rng.normal(0, 1, edge.shape)).clip(0, 255).astype(np.uint8))
    R_c = sl._aperture_R(corner.astype(np.uint8))
    assert np.isclose(R_e[0, 0], 16.0, rtol=0.05) and np.isclose(R_e[1, 1], 1.0, rtol=0.05)
    lam = np.linalg.eigvalsh(R_c)
    assert lam.max() < 4.0 and np.isclose(lam.min(), 1.0)


def test_min_separation_refuses_duplicate_births(small_seq):
    """--min-separation: the tile test alone lets a corner on a tile border be born again next to
    its own landmark (projected a fraction of a pixel into the neighbouring tile); with it every
    new landmark's projection at birth lies at least PX from every other landmark's."""
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig
    seq = load_sequence(small_seq)
    sl = Slam(seq, SlamConfig(camera="vis", min_separation=4.0))
    born = 0
    for i, t, img, tags, spread in sl.frames():
        if i >= 10:
            break
        st = sl.step(i, t, img, tags=tags, spread=spread)
        h, z = E.project(sl.cam, sl.ekf.x[:E.NR], sl.ekf.landmarks())
        n = len(h)
        for k in range(n - st["new"], n):
            d = np.hypot(*(h[:k] - h[k]).T)
            assert len(d) == 0 or d.min() >= 4.0 - 1e-6
        born += st["new"]
    assert born >= 10


def test_ransac_tiebreak_makes_the_seed_irrelevant(small_seq):
    """--ransac-tiebreak: with at most ransac_hyp matches every one is a hypothesis, and equal
    consensus sizes are decided by the inliers' residuals, not by the draw order: two RANSAC
    seeds give the same trajectory."""
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig
    seq = load_sequence(small_seq)
    out = []
    for seed in (0, 1):
        sl = Slam(seq, SlamConfig(camera="vis", max_landmarks=20, ransac_tiebreak=True, seed=seed))
        traj, _, rows, _ = sl.run()
        out.append(np.array([x for _, x in traj]))
        assert sum(r["inliers"] for r in rows) >= 20
    assert np.array_equal(out[0], out[1])


def test_default_ransac_does_not_depend_on_the_seed(small_seq):
    """The default 1-point RANSAC (MSAC cost, every match a hypothesis in match order): two
    seeds give one trajectory.  The same two seeds with the drawn hypotheses and the plain count
    (ransac_all=0, "count", fewer hypotheses than matches) give two, so the check can fail."""
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig
    seq = load_sequence(small_seq)

    def traj(**kw):
        sl = Slam(seq, SlamConfig(camera="vis", max_landmarks=20, **kw))
        t, _, rows, _ = sl.run()
        assert sum(r["inliers"] for r in rows) >= 20
        return np.array([x for _, x in t])

    assert np.array_equal(traj(seed=0), traj(seed=1))
    drawn = dict(ransac_all=0, ransac_score="count", ransac_hyp=3)
    assert not np.array_equal(traj(seed=0, **drawn), traj(seed=1, **drawn))


def test_imu_biases_estimated_in_the_state():
    """--motion imu: gyro and accelerometer biases are states (random walks).  A vehicle taxiing
    with a biased IMU (25 Hz here, to keep the test short) and a pose fix every 0.2 s (standing in
    for the camera): the filter recovers the yaw-gyro and forward-accelerometer biases and tracks
    better than the bias-free model."""
    from tarmac.scene.imu import ImuNoise, simulate_imu
    from tarmac.scene.trajectory import taxi_profile
    from tarmac.slam.run import Motion

    noise = ImuNoise(gyro_bias_sigma=2e-3, accel_bias_sigma=5e-2, gyro_bias_walk=0.0, accel_bias_walk=0.0)
    prof = taxi_profile(3)
    imu = simulate_imu(prof, 10.0, 26.0, noise=noise, seed=3, rate=25.0)
    st = prof.sample(imu.t)

    class Seq:
        path, odometry, meta = "synthetic", None, {"imu_noise": noise.as_dict()}
    Seq.imu = imu
    results = {}
    for bias in (True, False):
        m = Motion(Seq, "imu", estimate_bias=bias)
        q0 = E.quat_exp(np.array([0.0, 0.0, st.yaw[0]]))
        v0 = np.array([np.cos(st.yaw[0]), np.sin(st.yaw[0]), 0.0]) * st.speed[0]
        r0 = np.concatenate([st.position[0], q0, v0, np.zeros(7)])
        ekf = E.EKF(r0, np.diag(np.concatenate([[1e-6] * 7, [1e-4] * 3, m.P_bias])))
        err = []
        for k in range(1, len(imu.t)):
            dt = imu.t[k] - imu.t[k - 1]
            ekf.predict(E.step_imu, m.u[k], dt, m.Qu, m.q_add(dt))
            if k % 5 == 0:
                H = np.zeros((7, len(ekf.x)))
                H[:, :7] = np.eye(7)
                q = E.quat_exp(np.array([0.0, 0.0, st.yaw[k]]))
                q = q if q @ ekf.x[3:7] > 0 else -q
                ekf.update(H, np.concatenate([st.position[k], q]) - ekf.x[:7],
                           np.diag([0.02 ** 2] * 3 + [1e-3 ** 2] * 4))
                err.append(np.linalg.norm(ekf.x[:3] - st.position[k]))
        results[bias] = (ekf.x.copy(), float(np.sqrt(np.mean(np.square(err[-20:])))))
    x, _ = results[True]
    assert abs(x[12] - imu.gyro_bias[-1, 2]) < 0.3 * abs(imu.gyro_bias[-1, 2]) + 2e-4
    assert abs(x[13] - imu.accel_bias[-1, 0]) < 0.3 * abs(imu.accel_bias[-1, 0]) + 5e-3
    assert np.allclose(results[False][0][10:], 0)
    assert results[True][1] < results[False][1]


def test_zncc_engine_any_patch_equals_direct_integer_formula():
    """The model's one Numba engine (which ``zncc`` and the active-search core's
    model all run) is the integer definition for any PH x PW, flat cases included; the host's
    search on it finds a planted signature."""
    from tarmac.models import active_search as am
    rng = np.random.default_rng(6)
    for trial, (ph, pw) in enumerate([(11, 11), (11, 11), (8, 16), (16, 8), (5, 7), (1, 1), (3, 1)] * 4):
        sig = rng.integers(0, 256, (ph, pw), dtype=np.uint8)
        if trial % 4 == 0:
            sig[:] = 200
        reg = rng.integers(0, 256, (ph + int(rng.integers(0, 30)), pw + int(rng.integers(0, 30))), dtype=np.uint8)
        if trial % 3 == 0:
            reg[:ph + 4, :pw + 4] = 9
        n = ph * pw
        a = sig.astype(np.int64)
        W = np.lib.stride_tricks.sliding_window_view(reg.astype(np.int64), (ph, pw))
        sa, saa = int(a.sum()), int((a * a).sum())
        sb, sbb = W.sum((2, 3)), (W * W).sum((2, 3))
        num = n * np.einsum("ijkl,kl->ij", W, a) - sa * sb
        den = np.array([[math.isqrt(int(v)) for v in row] for row in (n * saa - sa * sa) * (n * sbb - sb * sb)])
        want = np.where(den == 0, 0, np.sign(num) * ((np.abs(num) << 14) // np.where(den == 0, 1, den)))
        assert np.array_equal(am.zncc_map(sig, reg), want), (ph, pw)
    sig = rng.integers(0, 256, (11, 11), dtype=np.uint8)
    img = rng.integers(0, 256, (60, 70), dtype=np.uint8)
    img[20:31, 30:41] = sig
    assert zncc.search(sig, img, 25, 15, 45, 40)[:3] == (35, 25, zncc.ONE)


def test_fast_helpers_bit_exact():
    """The float-scalar helpers and the Jacobians that skip known columns give bit for bit what
    the plain NumPy forms give (the speed-ups of bench/bench_slam.py change no result)."""
    def rot_ref(q):
        w, x, y, z = q / np.linalg.norm(q)
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])

    def qexp_ref(v):
        a = float(np.linalg.norm(v))
        if a < 1e-12:
            return np.array([1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]])
        s = np.sin(0.5 * a) / a
        return np.array([np.cos(0.5 * a), s * v[0], s * v[1], s * v[2]])

    def qmul_ref(a, b):
        w1, x1, y1, z1 = a
        w2, x2, y2, z2 = b
        return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])

    def odo_ref(r, u, dt):
        q = r[3:7] / np.linalg.norm(r[3:7])
        sp, w = u[0] * (1.0 + r[16]), u[1] - r[12]
        p = r[:3] + rot_ref(qmul_ref(q, qexp_ref(np.array([0.0, 0.0, 0.5 * w * dt])))) @ np.array([sp * dt, 0.0, 0.0])
        q = qmul_ref(q, qexp_ref(np.array([0.0, 0.0, w * dt])))
        return np.concatenate([p, q, rot_ref(q) @ np.array([sp, 0.0, 0.0]), r[10:E.NR]])

    def numjac_ref(f, x0, eps=1e-6):
        J = np.empty((len(f(x0)), len(x0)))
        for k in range(len(x0)):
            d = np.zeros(len(x0))
            d[k] = eps
            J[:, k] = (f(x0 + d) - f(x0 - d)) / (2 * eps)
        return J

    rng = np.random.default_rng(3)
    cam = E.Camera([[200.0, 0, 128], [0, 200.0, 96], [0, 0, 1]], (256, 192), np.eye(4))
    for _ in range(100):
        q = rng.normal(size=4) * rng.choice([1e-3, 1.0, 10.0])
        v = rng.normal(size=3) * rng.choice([1e-13, 1e-6, 1.0])
        a, b = rng.normal(size=4), rng.normal(size=4)
        r = rng.normal(size=E.NR)
        u, dt = rng.normal(size=2), float(rng.choice([1 / 30, 0.2]))
        assert np.array_equal(E.rot(q), rot_ref(q)) and np.array_equal(E.quat_exp(v), qexp_ref(v))
        assert np.array_equal(E.quat_mul(a, b), qmul_ref(a, b))
        assert np.array_equal(E.step_odometry(r, u, dt), odo_ref(r, u, dt))
        for step in (E.step_odometry, E.step_imu, E.step_constant_velocity):
            uu = rng.normal(size=6 if step is E.step_imu else 2)
            cols, copy = step.jac_cols
            assert np.array_equal(E.numjac(lambda s: step(s, uu, dt), r, cols=cols, copy=copy),
                                  numjac_ref(lambda s: step(s, uu, dt), r))
    r = np.concatenate([[1.0, 2.0, 1.5], [0.5, -0.5, 0.5, -0.5], np.zeros(10)])
    L = np.column_stack([rng.normal(size=(8, 3)), rng.uniform(-0.3, 0.3, 8), rng.uniform(-0.2, 0.2, 8),
                         rng.uniform(0.02, 0.2, 8)])
    h, z, Hr, Hl = E.project_jac(cam, r, L)
    for i in range(8):    # per landmark, against the plain Jacobian of the 2-pixel projection
        Jr = numjac_ref(lambda s: E.project(cam, s, L)[0][i], r)
        Jl = numjac_ref(lambda l: E.project(cam, r, np.vstack([L[:i], l, L[i + 1:]]))[0][i], L[i])
        assert np.array_equal(Hr[i], Jr) and np.array_equal(h[i], E.project(cam, r, L)[0][i])
        assert np.array_equal(Hl[i], Jl)


def test_image_fixed_landmarks_leave_and_their_pixels_refuse_births(small_seq):
    """--fixed-px: after the dead reckoning has turned the camera by more than PX pixels' worth, a
    landmark still matched at its birth pixel is fixed in the image (a sensor feature: it would
    say "no rotation" whatever the vehicle does): it is left out of the update, leaves the map
    and no new point is born at its pixel; a match where the rotation puts a point at infinity
    is kept, and below PX nothing is judged."""
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig
    seq = load_sequence(small_seq)
    sl = Slam(seq, SlamConfig(camera="ir", fixed_px=5.0))
    i, t, img, tags, spread = next(sl.frames())
    sl.step(i, t, img, tags=tags, spread=spread)
    assert sl.ekf.n_landmarks >= 2
    a, b = 0, 1
    q0 = sl.dr_x[3:7].copy()

    def turn(deg):                       # the dead reckoning's camera turned by deg about the vertical
        h = math.radians(deg) / 2
        sl.dr_x[3:7] = E.quat_mul(q0, np.array([math.cos(h), 0.0, 0.0, math.sin(h)]))
        R_wc, _ = sl.cam.world_pose(sl.dr_x)
        hc = sl.meta[b]["track"][0][2] @ R_wc
        return hc[:2] * sl.cam.f2 / hc[2] + sl.cam.c2   # where b's birth ray (a point at infinity) is now

    uva, uvb = (np.asarray(sl.meta[k]["uv"], float) for k in (a, b))
    inf_b = turn(0.5)                    # ~1.5 px at f = 176: too little rotation to judge
    assert np.linalg.norm(inf_b - uvb) < 5.0
    ev = []
    kept = sl._drop_image_fixed([(a, uva + 0.2), (b, inf_b)], sl.meta, {}, ev)
    assert [k for k, _ in kept] == [a, b] and not ev
    inf_b = turn(3.0)                    # ~9 px
    assert np.linalg.norm(inf_b - uvb) > 5.0
    kept = sl._drop_image_fixed([(a, uva + 0.2), (b, inf_b)], sl.meta, {}, ev)
    assert [k for k, _ in kept] == [b] and ev == ["fixed1"]
    assert sl.meta[a].get("fixed") and not sl.meta[b].get("fixed") and sl.n_fixed == 1
    assert a in sl._prune(sl.ekf, sl.meta) and b not in sl._prune(sl.ekf, sl.meta)
    assert np.allclose(sl.fixed_pixels, [uva])
    # with a gone, a new point on its pixel is refused; the same point once the pixel is no
    # longer marked is born (so the refusal is the mark's, not the tile's or the birth tests')
    sl.dr_x[3:7] = q0
    gone = sl._prune(sl.ekf, sl.meta)
    for j in sorted(gone, reverse=True):
        sl.meta.pop(j)
    sl.ekf.remove_landmarks(gone)
    n = sl.ekf.n_landmarks
    stat = dict(new=0)
    sl._init_landmarks(sl.ekf, img, sl.meta, stat, 1, points=np.array([uva + [0.5, 0.5]]))
    assert stat["new"] == 0 and sl.ekf.n_landmarks == n
    sl.fixed_pixels = np.zeros((0, 2))
    sl._init_landmarks(sl.ekf, img, sl.meta, stat, 1, points=np.array([uva + [0.5, 0.5]]))
    assert stat["new"] == 1 and sl.ekf.n_landmarks == n + 1


def test_image_fixed_pixels_keep_only_the_newest(small_seq):
    """The list of image-fixed pixels is bounded (fixed_keep): the newest stay, the count goes on."""
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam.run import Slam, SlamConfig
    sl = Slam(load_sequence(small_seq), SlamConfig(camera="ir", fixed_keep=2))
    for k in range(5):
        sl._mark_fixed((10.0 * k, 1.0 + k))
    assert np.array_equal(sl.fixed_pixels, [[30.0, 4.0], [40.0, 5.0]]) and sl.n_fixed == 5

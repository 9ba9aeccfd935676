"""``tarmac run`` end to end on a small synthetic sequence, checked against its ground truth."""

import json
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.sart import hmi
from tarmac.sart.aircraft import CLEAR

N = 16  # frames written; camera frame 3 is dropped, camera frame 11 is a NUC shutter frame
NUC_PERIOD, DROP = 12, 3


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    from tarmac.scene.generate import generate_sequence

    root = tmp_path_factory.mktemp("seq") / "s"
    # quarter-size sensors; 16.5 s into the route: taxiing at ~7 m/s towards the wing at x 136 m
    generate_sequence(root, preset="night-fog", frames=N, seed=0, progress=False, nuc_period=NUC_PERIOD,
                      scale=0.25, start=16.5, drop_frames=(DROP,))
    return root


@pytest.fixture(scope="module")
def run(sequence, tmp_path_factory):
    from tarmac.sart.run import run_sequence

    out = tmp_path_factory.mktemp("run")
    doc = run_sequence(sequence, out, progress=False, keep_arrays=True, log=lambda s: None)
    return out, doc


def test_registration_of_ground_pixels_is_below_a_pixel(run):
    _, doc = run
    r = doc["metrics"]["registration_ground_error_ir_px"]
    assert r["pixels"] > 1000
    assert r["max_px"] < 1.0 and r["mean_px"] < 0.1, r


def test_fused_frames_are_the_stage_functions_applied_by_hand(run, sequence):
    from tarmac.geometry.registration import pad_to, registration_for_sequence
    from tarmac.models.fusion import FusionSettings, fuse_frame
    from tarmac.models.clahe import ClaheModel
    from tarmac.models.remap import remap_model
    from tarmac.scene.sequence import load_sequence
    from tarmac.models.sobel import sobel_words
    from tarmac.sart.pipeline import SOBEL_THRESHOLD
    from tarmac.stages.clahe import SETTINGS as CS

    _, doc = run
    seq = load_sequence(sequence)
    reg = registration_for_sequence(seq)
    results = doc["_results"]
    from tarmac.sart.flatfield import FlatField

    flat = FlatField(*seq.ir_flat())  # the sequence's own lab flat-field frames (calib/ir_flat_*.png)
    assert [s["name"] for s in doc["stages"]["ran"]][0] == "ir_flat"
    nuc = [r.index for r in results if r.flags & hmi.FLAG_NUC]
    ir8_prev = None
    clahe = None
    for r in results:
        if r.index in nuc:
            ir8 = ir8_prev  # the shutter frame is replaced by the last scene frame (and CLAHE
        else:  # never sees it: one core, state across the scene frames)
            ir16 = flat.apply(seq.ir(r.index))
            clahe = clahe or ClaheModel(CS["tile"], CS["tile"], ir16.shape[1], ir16.shape[0])
            ir8 = clahe.frame(ir16, clip=CS["clip"], smooth=CS["smooth"], flat_bins=CS["flat_bins"])
        ir_reg = remap_model(pad_to(ir8, reg.out_size), reg.ir_table)
        vis = remap_model(pad_to(cv2.cvtColor(seq.vis(r.index), cv2.COLOR_BGR2RGB), reg.out_size), reg.vis_table)
        fused = fuse_frame(ir_reg, vis, FusionSettings("max"))
        assert np.array_equal(r.arrays["ir_reg"], ir_reg), r.index
        assert np.array_equal(r.arrays["fused"], fused), r.index
        # the display's contours are the Sobel model's contour byte of the fused frame
        assert np.array_equal(r.arrays["contour"], (sobel_words(fused, SOBEL_THRESHOLD) >> 24).astype(np.uint8))
        ir8_prev = ir8
    # the IR really is registered: where the visible ground is bright paint, so is the fused frame
    assert not np.array_equal(results[0].arrays["fused"], results[0].arrays["vis_u"])


def test_nuc_and_dropped_frame_are_found_and_reported(run, sequence):
    out, doc = run
    m = doc["metrics"]
    # camera frame 11 (NUC) is sequence frame 10 after the dropped camera frame 3
    assert m["nuc_frames"] == [NUC_PERIOD - 1 - 1]
    assert m["gaps"] == {str(DROP): 1}
    assert m["dropped_frames_in_meta"] == [DROP]
    f = doc["frames"]
    assert "GAP" in f[DROP]["flag_names"] and f[DROP]["frames_lost_before"] == 1
    assert all("GAP" not in x["flag_names"] for k, x in enumerate(f) if k != DROP)
    page = (out / "report.html").read_text()
    assert "NUC shutter frame" in page and "dropped frame" in page


def _world_boxes():
    from tarmac.scene.world import build_airport

    return {o.id: o.corners() for o in build_airport(0).obstacles}


def test_envelope_warning_against_the_world_geometry(run, sequence):
    """Warnings from the truth pixels (depth) agree with the obstacles' world boxes."""
    from tarmac.scene.sequence import load_sequence

    _, doc = run
    seq = load_sequence(sequence)
    env = doc["_pipeline"].envelope
    cal, T_vc = seq.calib["vis"], seq.T_vehicle_camera["vis"]
    boxes = _world_boxes()
    must_warn = 0
    for r in doc["_results"]:
        Tvw = np.linalg.inv(seq.poses[r.index])
        found = {o["id"]: o["zone"] for o in r.truth_obstacles}
        for oid, corners in boxes.items():
            pv = corners @ Tvw[:3, :3].T + Tvw[:3, 3]
            inside = ((pv[:, 0] > env.x_min + 1) & (pv[:, 0] < env.x_min + env.lookahead - 1)
                      & (np.abs(pv[:, 1]) < env.span / 2 - 1))
            # fully inside the corridor and fully in the visible camera's view: must warn
            pc = (np.linalg.inv(T_vc) @ np.c_[pv, np.ones(len(pv))].T).T[:, :3]
            uv, _ = cv2.projectPoints(pc, np.zeros(3), np.zeros(3), cal.camera_matrix, cal.dist_coeffs)
            uv = uv.reshape(-1, 2)
            in_view = (pc[:, 2] > 0).all() and ((uv >= 0) & (uv < [cal.width, cal.height])).all()
            if inside.all() and in_view:
                must_warn += 1
                assert found.get(oid, CLEAR) != CLEAR, (r.index, oid)
            # any warned obstacle's box overlaps the corridor
            if found.get(oid, CLEAR) != CLEAR:
                assert pv[:, 0].max() > env.x_min and pv[:, 0].min() < env.x_min + env.lookahead, (r.index, oid)
                assert pv[:, 1].min() < env.span / 2 and pv[:, 1].max() > -env.span / 2, (r.index, oid)
        assert r.truth_zone == max(found.values(), default=CLEAR)
        assert bool(r.flags & hmi.FLAG_WARNING) == (r.zone != CLEAR)  # the display warns on the detections
    assert must_warn >= N  # the wing across the taxiway is inside on every frame


def test_outputs_are_complete_and_readable(run):
    out, doc = run
    on_disk = json.loads((out / "run.json").read_text())
    assert len(on_disk["frames"]) == N
    stage_names = [s["name"] for s in on_disk["stages"]["ran"]]
    assert stage_names[:4] == ["ir_flat", "ir_8bit", "remap_ir", "remap_vis"]
    assert {"harris", "slam", "fusion", "sobel", "birdseye", "ipm", "hmi"} <= set(stage_names)
    for f in on_disk["frames"]:
        assert set(f["times_ms"]) == {"load", "frame", *stage_names}
        assert set(f["core_flags"]) >= {"remap_ir", "remap_vis", "fusion"}
        assert f["core_flags"]["remap_ir"]["reach_error"] is False
        assert f["pose"] is not None and f["pose_truth"] is not None
    assert on_disk["stages"]["ran"][0]["kind"] == "host"  # the flat field: no Tarmac core yet
    assert on_disk["stages"]["ran"][1]["kind"] in ("placeholder", "core")
    assert on_disk["pose_source"] == "slam"
    # the exact display PNGs decode to what run.json says
    for k in on_disk["key_frames"]:
        img = cv2.cvtColor(cv2.imread(str(out / f"hmi_{int(k):06d}.png")), cv2.COLOR_BGR2RGB)
        rec = hmi.decode_results(img)
        f = on_disk["frames"][int(k)]
        assert rec["frame"] == int(k) and rec["flags"] == f["flags"] and len(rec["obstacles"]) == f["n_obstacles"]
        assert rec["pose"] == pytest.approx(tuple(f["pose"]))
        assert rec["pose_source"] == "slam" and rec["ldf"]["landmarks"] == f["slam"]["landmarks"]
        assert all(o["source"] == "detector" for o in rec["obstacles"])
    cap = cv2.VideoCapture(str(out / "display.mp4"))
    frames = []
    while True:
        ok, fr = cap.read()
        if not ok:
            break
        frames.append(fr)
    assert len(frames) == N and frames[0].shape == (hmi.HEIGHT, hmi.WIDTH, 3)
    # the video is the picture form of the display: the same picture below the result lines
    ref = cv2.cvtColor(cv2.imread(str(out / "frame_000000.png")), cv2.COLOR_BGR2RGB)
    diff = np.abs(cv2.cvtColor(frames[0], cv2.COLOR_BGR2RGB).astype(int) - ref.astype(int))
    assert diff[hmi.DATA_LINES:].mean() < 6
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 2 + len(on_disk["key_frames"])
    assert "http://" not in page and "https://" not in page


def test_a_drive_without_truth_runs_and_says_so(sequence, tmp_path):
    from tarmac.sart.run import run_sequence

    real = tmp_path / "drive"
    shutil.copytree(sequence, real, ignore=shutil.ignore_patterns("truth", "groundtruth.csv", "meta.yaml"))
    said = []
    doc = run_sequence(real, tmp_path / "out", frames=3, progress=False, log=said.append)
    assert len(said) == 1 and "no ground truth" in said[0]
    assert "registration_ground_error_ir_px" not in doc["metrics"] and "pose_error_m" not in doc["metrics"]
    # the filter still runs (the frame times come from the odometry): started at the identity
    assert doc["pose_source"] in ("slam", "odometry")
    assert "detection" in doc["metrics"] and "not measured" in doc["metrics"]["detection"]
    assert (tmp_path / "out" / "report.html").is_file()


def test_not_a_sequence_is_a_clear_error(tmp_path):
    from tarmac.sart.run import run_sequence

    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "a.txt").write_text("x")
    with pytest.raises(TarmacError, match="not a usable sequence folder"):
        run_sequence(tmp_path / "junk", tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "run", str(tmp_path / "nothere"), "-o",
                        str(tmp_path / "o2")], capture_output=True, text=True)
    assert p.returncode != 0 and "not a folder" in p.stderr


def test_cli_on_a_sequence_and_on_the_builtin(sequence, tmp_path):
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "run", str(sequence), "-o", str(tmp_path / "a"),
                        "--frames", "2", "--no-progress"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert f"2 of {N} frames" in p.stdout and "registration of ground pixels" in p.stdout
    assert len(json.loads((tmp_path / "a" / "run.json").read_text())["frames"]) == 2
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "run", str(sequence), "--preset", "fog",
                        "-o", str(tmp_path / "b")], capture_output=True, text=True)
    assert p.returncode != 0 and "--preset is for the built-in sequence" in p.stderr
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "run", "-o", str(tmp_path / "c"), "--frames", "2",
                        "--no-progress"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "c" / "run.json").read_text())
    assert doc["metrics"]["frames"] == 2 and (tmp_path / "c" / "sequence" / "meta.yaml").is_file()
    assert doc["metrics"]["registration_ground_error_ir_px"]["max_px"] < 1.0


def test_dropped_frames_must_lie_inside_the_sequence(tmp_path):
    from tarmac.scene.generate import generate_sequence

    for bad in ((0,), (9,)):
        with pytest.raises(TarmacError, match="dropped frames must lie strictly inside"):
            generate_sequence(tmp_path / "x", preset="clear", frames=9, scale=0.1, progress=False, drop_frames=bad)


def test_scene_drop_option_is_parsed(tmp_path):
    p = subprocess.run([sys.executable, "-m", "tarmac.cli", "scene", "--frames", "2", "--drop", "a,b",
                        str(tmp_path / "s")], capture_output=True, text=True)
    assert p.returncode != 0 and "--drop: expected frame numbers" in p.stderr
    assert not (tmp_path / "s").exists()


def _person_in_vehicle_frame(seq, k):
    """The person standing 4 m left of the taxiway's centre line (world id 6), vehicle frame."""
    from tarmac.scene.world import build_airport

    o = {o.id: o for o in build_airport(0).obstacles}[6]
    assert o.cls == "person"
    p = o.primitives[0]
    Tvw = np.linalg.inv(seq.poses[k])
    return Tvw[:3, :3] @ np.array([p.cx, p.cy, 0.0]) + Tvw[:3, 3]


def test_ipm_detects_the_person_in_the_wingspan(run, sequence):
    """The mono IPM obstacles against the truth: the person 21 m ahead, 4 m left is found on
    every frame IPM runs, by a blob on its bearing beyond its foot (mono IPM responds along
    the obstacle's "shadow": its body above the ground lands farther out on the grid)."""
    from tarmac.scene.sequence import load_sequence

    _, doc = run
    seq = load_sequence(sequence)
    d = doc["metrics"]["detection"]
    # mono IPM needs frame n - 4, and neither n nor n - 4 may be the NUC frame (10) or one of the
    # CLAHE core's first two frames (no table yet)
    nuc = doc["metrics"]["nuc_frames"]
    expect = [i for i in range(N) if i - 4 >= 2 and i not in nuc and i - 4 not in nuc]
    assert [r.index for r in doc["_results"] if r.score] == expect
    for r in doc["_results"]:
        assert (r.score is None) == (r.core_flags["ipm"]["primed"] == 0)
    assert 6 in d["objects_detected_at_least_once"]
    per = [(r, o) for r in doc["_results"] if r.score for o in r.score["per_object"] if o["id"] == 6]
    # measured 6 of 8 with the IR flat field (all 8 without it; at the built-in run's half size
    # 31 of 32 with it, 28 of 32 without: docs/hmi.md)
    assert len(per) == len(expect) and sum(o["detected"] for _, o in per) >= len(expect) - 2
    # measured 2.9 and 0.62 % with the IR flat field (tarmac.sart.flatfield, level 4096); 2.1 and
    # 0.34 % without it
    assert d["false_alarms_per_frame"] < 3.5 and d["fp_pixel_rate"] < 0.01
    # the display's warning zone is the truth's (the wing across the taxiway: wing zone) on
    # every scored frame but at most one: with the moonlit night (docs/scene.md, session 13:
    # the visible half of the fused view is dark but for the lights) the first scored frame, 6,
    # measured a gear-track warning; all 8 matched under the old 130 lx night
    zones = [(r.index, r.zone, r.truth_zone) for r in doc["_results"] if r.score]
    assert sum(z != t for _, z, t in zones) <= 1, zones
    hits = 0
    for r, o in per:
        if not o["detected"]:
            continue
        px, py, _ = _person_in_vehicle_frame(seq, r.index)
        bearing = np.arctan2(py, px)
        for b in r.obstacles:
            g = b["_ground"]
            on_ray = np.abs(np.arctan2(g[:, 1], g[:, 0]) - bearing) < np.radians(2.0)
            if on_ray.mean() > 0.5 and b["x_near"] > px - 1.0:
                hits += 1
                break
    assert hits >= len(expect) - 2


def test_slam_pose_against_the_ground_truth(run):
    """The pose on the display is the EKF-SLAM's (Harris points, ZNCC active search): its
    error stays within centimetres over the 4 m driven, through the dropped frame."""
    _, doc = run
    e = doc["metrics"]["pose_error_m"]
    assert e["source"] == "slam" and e["path_length_m"] > 3.5
    assert e["ate_rmse"] < 0.05 and e["max"] < 0.1, e  # measured 0.008 / 0.014 m
    s = doc["metrics"]["slam"]
    assert s["mean_matched"] > 10 and not s["lost_frames"]
    assert all(r.slam["landmarks"] > 0 for r in doc["_results"])


def test_two_lanes_give_the_frames_of_one_thread(sequence):
    """The two-thread scheduler changes nothing, frame by frame (``run_frame``) or with frames
    in flight (``run_frames``: frame n + 1's front end beside frame n's back end): display
    frames, poses, flags and scores equal the in-order run, through the IPM's first frame (6)."""
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(sequence)
    out = {}
    interval = sys.getswitchinterval()
    for th, pipelined in ((1, False), (2, False), (2, True)):
        p = Pipeline(seq, envelope_for("A320"), threads=th)
        p.warm_up()
        out[th, pipelined] = list(p.run_frames(range(7))) if pipelined else [p.run_frame(i) for i in range(7)]
        p.close()
        # the scheduler's GIL switch interval (Pipeline.SWITCH_INTERVAL) holds only while it runs
        assert sys.getswitchinterval() == interval
    for other in ((2, False), (2, True)):
        assert [r.index for r in out[other]] == list(range(7))
        for a, b in zip(out[1, False], out[other]):
            assert np.array_equal(a.arrays["display"], b.arrays["display"]), (other, a.index)
            assert (a.pose, a.flags, a.zone, a.score) == (b.pose, b.flags, b.zone, b.score), (other, a.index)
            assert a.core_flags == b.core_flags and a.obstacles.__len__() == b.obstacles.__len__(), (other, a.index)
    assert out[2, True][6].score is not None


def test_visible_frame_is_read_into_the_remap_frame(sequence):
    """The load decodes the visible PNG straight into the remap core's padded RGB frame: the
    same array as the stored frame converted and padded (``pad_to``), which is what the remap
    stage took before; a frame the fast reader leaves (here: grey) is handed on as stored."""
    from tarmac.geometry.registration import pad_to
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import PaddedRGB, Pipeline
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(sequence)
    p = Pipeline(seq, envelope_for("A320"), threads=1, metrics=False)
    v = p._load_vis(2)
    assert isinstance(v, PaddedRGB)
    assert np.array_equal(v.rgb, pad_to(cv2.cvtColor(seq.vis(2), cv2.COLOR_BGR2RGB), p.view_size))
    p.seq = type("GreyVis", (), {"calib": seq.calib, "vis": lambda self, i: seq.vis(i)[..., 1],
                                 "image": lambda self, cam, i, **kw: seq.vis(i)[..., 1]})()
    g = p._load_vis(2)
    assert not isinstance(g, PaddedRGB) and g.ndim == 2
    p.close()

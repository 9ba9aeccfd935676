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

N = 10  # frames written; camera frame 3 is dropped, camera frame 5 is a NUC shutter frame
NUC_PERIOD, DROP = 6, 3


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
    from tarmac.models.remap import remap_model
    from tarmac.scene.render import ir_to_uint8
    from tarmac.scene.sequence import load_sequence

    _, doc = run
    seq = load_sequence(sequence)
    reg = registration_for_sequence(seq)
    results = doc["_results"]
    nuc = [r.index for r in results if r.flags & hmi.FLAG_NUC]
    ir8_prev = None
    for r in results:
        ir8 = ir_to_uint8(seq.ir(r.index))
        if r.index in nuc:
            ir8 = ir8_prev  # the shutter frame is replaced by the last scene frame
        ir_reg = remap_model(pad_to(ir8, reg.out_size), reg.ir_table)
        vis = remap_model(pad_to(cv2.cvtColor(seq.vis(r.index), cv2.COLOR_BGR2RGB), reg.out_size), reg.vis_table)
        fused = fuse_frame(ir_reg, vis, FusionSettings("max"))
        assert np.array_equal(r.arrays["ir_reg"], ir_reg), r.index
        assert np.array_equal(r.arrays["fused"], fused), r.index
        ir8_prev = ir8
    # the IR really is registered: where the visible ground is bright paint, so is the fused frame
    assert not np.array_equal(results[0].arrays["fused"], results[0].arrays["vis_u"])


def test_nuc_and_dropped_frame_are_found_and_reported(run, sequence):
    out, doc = run
    m = doc["metrics"]
    # camera frame 5 (NUC) is sequence frame 4 after the dropped camera frame 3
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
        found = {o["id"]: o["zone"] for o in r.obstacles}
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
        assert bool(r.flags & hmi.FLAG_WARNING) == any(z != CLEAR for z in found.values())
    assert must_warn >= N  # the wing across the taxiway is inside on every frame


def test_outputs_are_complete_and_readable(run):
    out, doc = run
    on_disk = json.loads((out / "run.json").read_text())
    assert len(on_disk["frames"]) == N
    stage_names = [s["name"] for s in on_disk["stages"]["ran"]]
    assert stage_names[:4] == ["ir_8bit", "remap_ir", "remap_vis", "fusion"]
    for f in on_disk["frames"]:
        assert set(f["times_ms"]) == {"load", *stage_names}
        assert set(f["core_flags"]) >= {"remap_ir", "remap_vis", "fusion"}
        assert f["core_flags"]["remap_ir"]["reach_error"] is False
        assert f["pose"] is not None and f["pose_truth"] is not None
    assert on_disk["stages"]["ran"][0]["kind"] in ("placeholder", "core")
    assert on_disk["metrics"]["pose_error_m"]["ate_rmse"] < 0.5  # odometry over 1/3 s
    # the exact display PNGs decode to what run.json says
    for k in on_disk["key_frames"]:
        img = cv2.cvtColor(cv2.imread(str(out / f"hmi_{int(k):06d}.png")), cv2.COLOR_BGR2RGB)
        rec = hmi.decode_results(img)
        f = on_disk["frames"][int(k)]
        assert rec["frame"] == int(k) and rec["flags"] == f["flags"] and len(rec["obstacles"]) == f["n_obstacles"]
        assert rec["pose"] == pytest.approx(tuple(f["pose"]))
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
    assert doc["pose_source"] == "odometry"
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
    assert "2 of 10 frames" in p.stdout and "registration of ground pixels" in p.stdout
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

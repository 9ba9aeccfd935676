"""``tarmac scene`` / ``tarmac show`` end to end, and ``tarmac calibrate`` on the rendered rig."""

from __future__ import annotations

import glob

import cv2
import numpy as np
import pytest

from tarmac.calib.camfile import load_calibration
from tarmac.cli import main
from tarmac.scene.sequence import load_sequence, validate_sequence

#: Calibration on the rendered rig must recover the true intrinsics within these tolerances
#: (full-size sensors, 12 views per camera, OpenCV's 5-coefficient model):
FOCAL_REL_TOL = 0.01  # fx, fy within 1 %
CENTRE_TOL_PX = 3.0  # cx, cy
K1_ABS_TOL = 0.01  # k1 (vis k1 = -0.248, ir k1 = -0.085); k2/k3 trade off against each other


def test_scene_then_show(tmp_path, capsys):
    seq = tmp_path / "fog"
    assert main(["scene", "--preset", "fog", "--frames", "2", "--scale", "0.25", "--seed", "4",
                 "--no-progress", str(seq)]) == 0
    out = capsys.readouterr().out
    assert "2 frames" in out and "ir 256x192" in out and "vis 240x180" in out
    rep = validate_sequence(seq)
    assert rep.frames == 2 and load_sequence(seq).meta["preset"] == "fog"
    sheet, gif = tmp_path / "sheet.png", tmp_path / "anim.gif"
    assert main(["show", str(seq), "-o", str(sheet), "--gif", str(gif), "--height", "120"]) == 0
    img = cv2.imread(str(sheet))
    assert img is not None and img.shape[0] == 2 * (120 + 22) + 4  # two labelled rows
    assert img.shape[1] > 4 * 120  # IR | visible | truth | depth
    ok, anim = cv2.imreadanimation(str(gif))
    assert ok and len(anim.frames) == 2 and anim.frames[0].shape[0] == 120 + 22
    # the truth tile shows green ground and red obstacles; the depth tile is not blank
    row = img[22:142]
    assert (row[..., 1] > row[..., 2] + 30).any() and (row[..., 2] > row[..., 1] + 60).any()
    # default sheet name sits next to the folder
    assert main(["show", str(seq), "--frames", "1", "--quick"]) == 0
    assert (tmp_path / "fog_sheet.png").is_file()


def test_cli_errors(tmp_path, capsys):
    assert main(["scene", "--preset", "clear", str(tmp_path / "x")]) == 2
    assert "--frames N is required" in capsys.readouterr().err
    for bad, msg in ((["--fps", "0"], "--fps must be positive"), (["--blur", "x"], "--blur: expected frame numbers"),
                     (["--gain-jump", "3"], "--gain-jump: expected K:A"), (["--gain-jump", "3:-1"], "gain jump: expected"),
                     (["--sun", "30"], "--sun: expected ELEV,AZ"), (["--sun=-5,0"], "sun elevation must be"),
                     (["--workers", "0"], "workers must be >= 1")):
        assert main(["scene", "--frames", "4", "--no-progress", *bad, str(tmp_path / "y")]) == 2
        assert msg in capsys.readouterr().err
    seq = tmp_path / "s"
    assert main(["scene", "--frames", "1", "--scale", "0.25", "--no-progress", "--sun", "30,180", "--ego-shadow",
                 str(seq)]) == 0
    capsys.readouterr()
    meta = (seq / "meta.yaml").read_text()
    assert "ego_body" in meta and "sun_elevation_deg: 30.0" in meta and "sun_azimuth_deg: 180.0" in meta
    assert main(["scene", "--frames", "1", "--scale", "0.25", "--no-progress", str(seq)]) == 2
    assert "is not empty (use --force" in capsys.readouterr().err
    assert main(["scene", "--frames", "1", "--scale", "0.25", "--no-progress", "--force", "--preset", "night", str(seq)]) == 0
    capsys.readouterr()
    assert main(["show", str(seq), "--frames", "5"]) == 2
    assert "frame 5 out of range (the sequence has 1 frames)" in capsys.readouterr().err
    assert main(["show", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (seq / "vis" / "000000.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert main(["show", str(seq)]) == 2
    assert "vis/000000.png: not a PNG file" in capsys.readouterr().err


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    root = tmp_path_factory.mktemp("rig") / "rig"
    assert main(["scene", "--calibration-rig", "--views", "12", "--no-progress", str(root)]) == 0
    return root


@pytest.mark.parametrize("cam,square", [("vis", "40"), ("ir", "30")])
def test_calibrate_recovers_the_rendered_lens(rig, tmp_path, cam, square):
    images = sorted(glob.glob(str(rig / cam / "*.png")))
    assert len(images) == 12
    out = tmp_path / f"{cam}.yaml"
    assert main(["calibrate", *images, "--board", "9x6", "--square", square, "-o", str(out), "--no-progress"]) == 0
    est, true = load_calibration(out), load_calibration(rig / "calib" / f"{cam}.yaml")
    assert est.image_size == true.image_size
    Ke, Kt = est.camera_matrix, true.camera_matrix
    assert abs(Ke[0, 0] / Kt[0, 0] - 1) < FOCAL_REL_TOL and abs(Ke[1, 1] / Kt[1, 1] - 1) < FOCAL_REL_TOL
    assert np.hypot(Ke[0, 2] - Kt[0, 2], Ke[1, 2] - Kt[1, 2]) < CENTRE_TOL_PX
    assert abs(est.dist_coeffs[0] - true.dist_coeffs[0]) < K1_ABS_TOL


def test_show_real_layout_without_truth(tmp_path, capsys):
    """A drive with only an IR camera, calibration and extrinsics (no truth, no tables)."""
    import shutil

    seq = tmp_path / "drive"
    assert main(["scene", "--frames", "2", "--scale", "0.25", "--no-progress", str(seq)]) == 0
    for name in ("truth", "vis"):
        shutil.rmtree(seq / name)
    for name in ("calib/vis.yaml", "meta.yaml", "groundtruth.csv", "imu.csv", "odometry.csv", "landmarks.csv"):
        (seq / name).unlink()
    capsys.readouterr()
    sheet = tmp_path / "drive.png"
    assert main(["show", str(seq), "-o", str(sheet)]) == 0
    out = capsys.readouterr().out
    assert "cameras: ir 256x192" in out and "absent (optional): groundtruth.csv" in out
    img = cv2.imread(str(sheet))
    assert img is not None and img.shape[0] == 2 * (240 + 22) + 4

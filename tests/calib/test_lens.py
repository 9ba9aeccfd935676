"""Lens models beyond the 5-coefficient one: rational and fisheye, files, calibration, tables."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.calib import lens
from tarmac.calib.calibrate import calibrate_camera, read_gray_images
from tarmac.calib.camfile import CameraCalibration, load_calibration, save_calibration
from tarmac.calib.quality import straightness
from tarmac.calib.tables import undistort_table
from tarmac.cli import main
from tarmac.errors import TarmacError
from tarmac.models.remap import remap_model

K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
OCAM = "fisheye_ocamcalib/calib_results_fisheye.txt"
FISHEYE_JPG = "fisheye_ocamcalib/test_fisheye.jpg"


def test_model_names_and_coefficient_counts():
    assert lens.model_name(None) == "plumb_bob"
    assert lens.model_name("equidistant") == "fisheye"
    assert lens.model_name("rational_polynomial") == "rational"
    with pytest.raises(TarmacError, match="unknown distortion model"):
        lens.model_name("polynomial9")
    assert lens.check_coeffs("plumb_bob", [0.1, 0, 0, 0]).size == 5  # OpenCV's short form
    with pytest.raises(TarmacError, match="fisheye distortion model has 4"):
        lens.check_coeffs("fisheye", np.zeros(5))
    with pytest.raises(TarmacError, match="rational distortion model has 8"):
        lens.check_coeffs("rational", np.zeros(5))


@pytest.mark.parametrize("model,coeffs", [
    ("plumb_bob", [-0.2, 0.05, 0.001, 0.0, 0.01]),
    ("rational", [-0.2, 0.05, 0.001, 0.0, 0.01, 0.1, 0.02, 0.001]),
    ("fisheye", [0.05, -0.01, 0.002, 0.0]),
])
def test_file_round_trip(tmp_path, model, coeffs):
    path = tmp_path / "cam.yaml"
    save_calibration(path, CameraCalibration(K, coeffs, (640, 480), model=model))
    text = path.read_text()
    # Files of the default model stay exactly as before (no new node for old readers).
    assert ("distortion_model" in text) == (model != "plumb_bob")
    back = load_calibration(path)
    assert back.model == model
    np.testing.assert_allclose(back.dist_coeffs, coeffs)


def test_file_with_wrong_count_for_its_model(tmp_path):
    path = tmp_path / "cam.yaml"
    save_calibration(path, CameraCalibration(K, np.zeros(5), (640, 480)))
    path.write_text(path.read_text() + 'distortion_model: "fisheye"\n')
    with pytest.raises(TarmacError, match=r"cam\.yaml: the fisheye distortion model has 4"):
        load_calibration(path)


@pytest.fixture(scope="module")
def left_views():
    from tarmac.paths import DataNotFound, shared_data_dir

    try:
        folder = shared_data_dir() / "calib_chessboard_opencv_stereo/images"
    except DataNotFound as exc:
        pytest.skip(str(exc))
    paths = sorted(folder.glob("left*.jpg"))
    if not paths:
        pytest.skip(f"no left*.jpg in {folder}")
    return read_gray_images(paths)


@pytest.mark.parametrize("model", ["plumb_bob", "rational", "fisheye"])
def test_calibration_per_model(left_views, model):
    """Each model fits OpenCV's set to about its plumb_bob RMS (0.178 px), and its table
    straightens the board through the bit-exact remap model."""
    images, names = left_views
    cal, rep = calibrate_camera(images, (9, 6), 25.0, names=names, model=model)
    assert cal.model == model and cal.dist_coeffs.size == lens.MODELS[model][0]
    assert rep.rms < 0.2, f"{model}: RMS {rep.rms:.3f} px"
    table, stats = undistort_table(cal, n_lines=256)
    assert stats["beyond_reach"] == 0
    before = straightness(images[0], (9, 6))
    after = straightness(remap_model(images[0], table, n_lines=256), (9, 6))
    assert after < 0.15 < before, f"{model}: straightness {before:.3f} -> {after:.3f} px"


def test_fisheye_from_ocamcalib(shared_data):
    """The published OCamCalib model, converted to OpenCV's fisheye model, agrees with it to a
    fraction of a pixel; the fisheye table makes the board's rows and columns straight."""
    ocam = lens.load_ocamcalib(shared_data(OCAM))
    Kf, D, fit_err = lens.fisheye_from_ocam(ocam)
    assert fit_err < 0.5
    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, 1024, 3000), rng.uniform(0, 768, 3000)
    rays = ocam.rays(u, v)
    proj = lens.project_points(rays * 4.0, np.zeros(3), np.zeros(3), Kf, D, "fisheye")
    err = np.hypot(proj[:, 0] - u, proj[:, 1] - v)
    assert err.max() < 0.5, f"OCamCalib vs fisheye: max {err.max():.3f} px"

    img = cv2.imread(str(shared_data(FISHEYE_JPG)), cv2.IMREAD_GRAYSCALE)
    cal = CameraCalibration(Kf, D, (1024, 768), model="fisheye")
    # A pinhole view of focal 300 px: wide (118 deg across) and within a 256-line core's reach.
    cal.R = np.eye(3)
    cal.P = np.array([[300.0, 0, 511.5, 0], [0, 300.0, 383.5, 0], [0, 0, 1, 0]])
    table, stats = undistort_table(cal, rectify=True, n_lines=256)
    assert stats["beyond_reach"] == 0
    out = remap_model(img, table, n_lines=256)
    board = (5, 8)
    before, after = straightness(img, board), straightness(out, board)
    assert after is not None and after < 0.3 and before > 10 * after, f"{before} -> {after} px"


def test_cli_calibrate_fisheye_then_undistort(left_views, shared_data, tmp_path, capsys):
    from tarmac.paths import shared_data_dir

    folder = shared_data_dir() / "calib_chessboard_opencv_stereo/images"
    imgs = [str(p) for p in sorted(folder.glob("left*.jpg"))]
    cam = tmp_path / "fe.yaml"
    assert main(["calibrate", *imgs, "--board", "9x6", "--square", "25", "--model", "fisheye",
                 "-o", str(cam), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "fisheye" in printed and "k4" in printed
    assert load_calibration(cam).model == "fisheye"
    out = tmp_path / "u.png"
    assert main(["undistort", "--calib", str(cam), imgs[0], str(out)]) == 0
    assert straightness(cv2.imread(str(out), cv2.IMREAD_GRAYSCALE), (9, 6)) < 0.15

"""The calibrate / table / undistort / rectify commands end to end, and their errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from _chess import SET
from tarmac.calib.camfile import CameraCalibration, load_calibration, save_calibration
from tarmac.calib.tables import read_hex, undistort_table
from tarmac.cli import main
from tarmac.models.remap import remap_model


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def chess(shared_data):
    return shared_data(SET) / "images"


@pytest.fixture
def small_cal(tmp_path):
    """A made-up 160x120 calibration file and a matching textured image (no data needed)."""
    cal = CameraCalibration([[150.0, 0, 80.2], [0, 150.0, 59.6], [0, 0, 1]], [-0.3, 0.08, 0.001, 0, 0], (160, 120))
    path = tmp_path / "small.yaml"
    save_calibration(path, cal)
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.integers(0, 256, (120, 160), dtype=np.uint8), (5, 5), 1.0)
    cv2.imwrite(str(tmp_path / "small.png"), img)
    return path, tmp_path / "small.png", cal, img


def test_calibrate_mono_cli(chess, tmp_path, capsys):
    images = sorted(chess.glob("left*.jpg"))
    code, out, err = run(["calibrate", *images, "--board", "9x6", "--square", "25", "-o", tmp_path / "cam.yaml",
                          "--no-progress"], capsys)
    assert code == 0, err
    assert "RMS reprojection error" in out and "left01.jpg:" in out
    cal = load_calibration(tmp_path / "cam.yaml")
    assert cal.image_size == (640, 480) and cal.rms < 0.4


def test_calibrate_stereo_cli(chess, tmp_path, capsys):
    code, out, err = run(["calibrate", "--stereo", "--left", *sorted(chess.glob("left*.jpg")),
                          "--right", *sorted(chess.glob("right*.jpg")), "--board", "9x6", "--square", "25",
                          "-o", tmp_path / "rig.yaml", "--no-progress"], capsys)
    assert code == 0, err
    assert "baseline" in out
    left = load_calibration(tmp_path / "rig_left.yaml")
    right = load_calibration(tmp_path / "rig_right.yaml")
    assert left.R is not None and left.P is not None and right.R is not None and right.P is not None
    fs = cv2.FileStorage(str(tmp_path / "rig_left.yaml"), cv2.FILE_STORAGE_READ)
    T = fs.getNode("stereo_T").mat()
    fs.release()
    assert T.shape == (3, 1) and abs(T[0, 0]) > 50  # mm
    # The stereo file drives a rectification table; a mono file cannot.
    code, out, err = run(["table", "--calib", tmp_path / "rig_left.yaml", "--rectify", "-o", tmp_path / "l.npy"], capsys)
    assert code == 0, err
    want, _ = undistort_table(left, rectify=True)
    np.testing.assert_array_equal(np.load(tmp_path / "l.npy"), want)
    save_calibration(tmp_path / "mono.yaml", CameraCalibration(left.camera_matrix, left.dist_coeffs, left.image_size))
    code, _, err = run(["table", "--calib", tmp_path / "mono.yaml", "--rectify", "-o", tmp_path / "m.npy"], capsys)
    assert code == 2 and "rectification_matrix" in err


def test_calibrate_cli_errors(chess, tmp_path, capsys):
    code, _, err = run(["calibrate", "--board", "9x6", "--square", "25", "-o", tmp_path / "c.yaml"], capsys)
    assert code == 2 and "no images given" in err
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"\xff\xd8 not really a jpeg")
    code, _, err = run(["calibrate", bad, "--board", "9x6", "--square", "25", "-o", tmp_path / "c.yaml"], capsys)
    assert code == 2 and "could not be read" in err and "bad.jpg" in err
    code, _, err = run(["calibrate", tmp_path / "nope.jpg", "--board", "9x6", "--square", "25", "-o", "c.yaml"], capsys)
    assert code == 2 and "does not exist" in err
    code, _, err = run(["calibrate", "--stereo", "--left", chess / "left01.jpg", "--board", "9x6", "--square", "25",
                        "-o", tmp_path / "s"], capsys)
    assert code == 2 and "--left and --right" in err
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((240, 320), np.uint8))
    code, _, err = run(["calibrate", chess / "left01.jpg", small, "--board", "9x6", "--square", "25",
                        "-o", tmp_path / "c.yaml"], capsys)
    assert code == 2 and "different sizes" in err and "640x480" in err and "320x240" in err
    code, _, err = run(["calibrate", chess / "left01.jpg", "--board", "9by6", "--square", "25", "-o", "c.yaml"], capsys)
    assert code == 2 and "COLSxROWS" in err


def test_table_cli_writes_npy_and_hex(small_cal, tmp_path, capsys):
    calpath, _, cal, _ = small_cal
    code, out, err = run(["table", "--calib", calpath, "-o", tmp_path / "t.npy", "--hex", tmp_path / "t.hex"], capsys)
    assert code == 0, err
    assert "fill" in out and "dy" in out
    t = np.load(tmp_path / "t.npy")
    want, _ = undistort_table(cal)
    assert t.dtype == np.uint32
    np.testing.assert_array_equal(t, want)
    np.testing.assert_array_equal(read_hex(tmp_path / "t.hex", t.shape), t)
    code, _, err = run(["table", "--calib", calpath, "--n-lines", "8", "-o", tmp_path / "u.npy"], capsys)
    assert code == 2 and "beyond the reach" in err
    code, _, err = run(["table", "--calib", calpath, "--n-lines", "8", "--allow-reach-fill", "-o", tmp_path / "u.npy"],
                       capsys)
    assert code == 0, err


def test_undistort_cli_mono_and_colour(small_cal, tmp_path, capsys):
    calpath, imgpath, cal, img = small_cal
    code, out, err = run(["undistort", "--calib", calpath, imgpath, tmp_path / "o.png",
                          "--compare", tmp_path / "cmp.png"], capsys)
    assert code == 0, err
    table, _ = undistort_table(cal)
    got = cv2.imread(str(tmp_path / "o.png"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(got, remap_model(img, table))
    cmp_ = cv2.imread(str(tmp_path / "cmp.png"))
    assert cmp_.shape == (120, 2 * 160 + 6, 3)
    # Colour: the RGB888 path, each channel as its own mono image.
    bgr = np.dstack([img, 255 - img, img // 2])
    cv2.imwrite(str(tmp_path / "c.png"), bgr)
    code, out, err = run(["undistort", "--calib", calpath, tmp_path / "c.png", tmp_path / "co.png", "--fill", "9"],
                         capsys)
    assert code == 0, err and "RGB888" in out
    got = cv2.imread(str(tmp_path / "co.png"), cv2.IMREAD_UNCHANGED)
    for c in range(3):
        np.testing.assert_array_equal(got[:, :, c], remap_model(np.ascontiguousarray(bgr[:, :, c]), table, fill=9))


def test_rectify_cli(chess, shared_data, tmp_path, capsys):
    from _chess import stereo_calibration

    _, _, cal_l, cal_r, _ = stereo_calibration(shared_data)
    save_calibration(tmp_path / "l.yaml", cal_l)
    save_calibration(tmp_path / "r.yaml", cal_r)
    code, out, err = run(["rectify", "--calib-left", tmp_path / "l.yaml", "--calib-right", tmp_path / "r.yaml",
                          chess / "left03.jpg", chess / "right03.jpg", tmp_path / "ol.png", tmp_path / "or.png",
                          "--compare", tmp_path / "pair.png"], capsys)
    assert code == 0, err
    left = cv2.imread(str(chess / "left03.jpg"), cv2.IMREAD_GRAYSCALE)
    tl, _ = undistort_table(load_calibration(tmp_path / "l.yaml"), rectify=True)
    np.testing.assert_array_equal(cv2.imread(str(tmp_path / "ol.png"), cv2.IMREAD_UNCHANGED), remap_model(left, tl))
    assert (tmp_path / "or.png").is_file() and (tmp_path / "pair.png").is_file()
    # A mono calibration has no R/P.
    mono = CameraCalibration(cal_l.camera_matrix, cal_l.dist_coeffs, cal_l.image_size)
    save_calibration(tmp_path / "mono.yaml", mono)
    code, _, err = run(["rectify", "--calib-left", tmp_path / "mono.yaml", "--calib-right", tmp_path / "r.yaml",
                        chess / "left03.jpg", chess / "right03.jpg", tmp_path / "a.png", tmp_path / "b.png"], capsys)
    assert code == 2 and "mono.yaml" in err and "projection_matrix" in err


def test_bad_calibration_files(small_cal, tmp_path, capsys):
    _, imgpath, cal, _ = small_cal
    text = (tmp_path / "small.yaml").read_text()
    missing = tmp_path / "missing_node.yaml"
    start = text.index("camera_matrix")
    end = text.index("distortion_coefficients")
    missing.write_text(text[:start] + text[end:])
    garbage = tmp_path / "garbage.yaml"
    garbage.write_text("this is { not: [ a calibration\n\x00\x01")
    not_matrix = tmp_path / "not_matrix.yaml"
    not_matrix.write_text(text[:start] + "camera_matrix: 5\n" + text[end:])
    cases = [
        (missing, "node 'camera_matrix' is missing"),
        (not_matrix, "node 'camera_matrix' is not a matrix"),
        (garbage, "garbage.yaml"),
        (tmp_path / "nonexistent.yaml", "does not exist"),
    ]
    for path, message in cases:
        for cmd in (["undistort", "--calib", path, imgpath, tmp_path / "o.png"],
                    ["table", "--calib", path, "-o", tmp_path / "t.npy"]):
            code, _, err = run(cmd, capsys)
            assert code == 2, (path, err)
            assert message in err and err.count("\n") == 1, err  # one clear line, no traceback


def test_wrong_image_size_and_corrupt_image(small_cal, tmp_path, capsys):
    calpath, _, _, _ = small_cal
    cv2.imwrite(str(tmp_path / "big.png"), np.zeros((100, 200), np.uint8))
    code, _, err = run(["undistort", "--calib", calpath, tmp_path / "big.png", tmp_path / "o.png"], capsys)
    assert code == 2 and "200x100" in err and "160x120" in err
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(50)))
    code, _, err = run(["undistort", "--calib", calpath, tmp_path / "corrupt.png", tmp_path / "o.png"], capsys)
    assert code == 2 and "corrupt.png" in err and "could not be read" in err
    cv2.imwrite(str(tmp_path / "deep.png"), np.zeros((120, 160), np.uint16))
    code, _, err = run(["undistort", "--calib", calpath, tmp_path / "deep.png", tmp_path / "o.png"], capsys)
    assert code == 2 and "uint16" in err


@pytest.mark.rtl
@pytest.mark.slow  # one Verilator build per pixel format (≈ 30 s each) the first time
@pytest.mark.parametrize("colour", [False, True], ids=["mono8", "rgb888"])
def test_undistort_rtl_backend_equals_model(small_cal, tmp_path, capsys, colour):
    """End to end through the Verilator-built core: the same pixels as the golden model.

    64 lines (reach −31 … +30) are plenty for this table (dy −7 … +7) and keep the
    core's buffer below the image height. The colour case uses alpha = 1, so that the
    corners are fill pixels."""
    calpath, imgpath, cal, img = small_cal
    extra = []
    if colour:
        img = np.dstack([img, 255 - img, img // 2])  # RGB as the commands see it
        imgpath = tmp_path / "colour.png"
        cv2.imwrite(str(imgpath), img[:, :, ::-1])
        extra = ["--new-camera", "optimal", "--alpha", "1", "--fill", "7"]
    code, out, err = run(["undistort", "--calib", calpath, imgpath, tmp_path / "rtl.png", "--backend", "rtl",
                          "--n-lines", "64", *extra], capsys)
    assert code == 0, err
    table, stats = undistort_table(cal, n_lines=64, **({"new_camera": "optimal", "alpha": 1.0} if colour else {}))
    if colour:
        assert stats["filled"] > 0
    got = cv2.imread(str(tmp_path / "rtl.png"), cv2.IMREAD_UNCHANGED)
    if colour:
        got = got[:, :, ::-1]
    want = remap_model(img, table, fill=7 if colour else 0)
    mism = np.argwhere(got != want)
    assert mism.size == 0, (f"first mismatch at (x, y) = {tuple(mism[0][1::-1])}: "
                            f"rtl {got[tuple(mism[0])]}, model {want[tuple(mism[0])]}")

"""``tarmac warp``: the golden model through the CLI; bad input writes nothing."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

from tarmac.geometry.homography import rotation_about, save_homography
from tarmac.models.warp import warp_model


def tarmac(*args):
    return subprocess.run([sys.executable, "-m", "tarmac.cli", *map(str, args)], capture_output=True, text=True)


@pytest.fixture
def files(tmp_path):
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.integers(0, 256, (60, 80), dtype=np.uint8), (5, 5), 1)
    cv2.imwrite(str(tmp_path / "in.png"), img)
    H = rotation_about((40, 30), 0.1, 1.1, (3, -2))
    save_homography(tmp_path / "H.txt", H)
    return tmp_path, img, H


def test_warp_model_and_size(files):
    d, img, H = files
    r = tarmac("warp", "--homography", d / "H.txt", d / "in.png", d / "out.png")
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(cv2.imread(str(d / "out.png"), cv2.IMREAD_UNCHANGED), warp_model(img, H))
    r = tarmac("warp", "--homography", d / "H.txt", d / "in.png", d / "big.png", "--size", "100x70", "--fill", "9")
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(cv2.imread(str(d / "big.png"), cv2.IMREAD_UNCHANGED),
                                  warp_model(img, H, size=(100, 70), fill=9))


@pytest.mark.parametrize("case", ["bad_h", "not_3x3", "16bit", "bad_size", "bad_fill"])
def test_warp_errors_write_nothing(files, case):
    d, img, H = files
    args = ["warp", "--homography", d / "H.txt", d / "in.png", d / "out.png"]
    if case == "bad_h":
        (d / "H.txt").write_text("1 0 0\n0 one 0\n0 0 1\n")
    elif case == "not_3x3":
        (d / "H.txt").write_text("1 0\n0 1\n")
    elif case == "16bit":
        cv2.imwrite(str(d / "in.png"), img.astype(np.uint16) * 200)
    elif case == "bad_size":
        args += ["--size", "100by70"]
    else:
        args += ["--fill", "300"]
    r = tarmac(*args)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and r.stderr.strip()
    assert not (d / "out.png").exists()

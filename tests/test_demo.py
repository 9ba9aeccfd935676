"""The README's main job: ``tarmac demo`` writes before/after pictures that show a correction."""

from __future__ import annotations

import re

import cv2
import numpy as np

from tarmac.cli import main


def test_demo_writes_pictures_and_straightens_the_chessboard(tmp_path, capsys, shared_data):
    shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")  # skip with a reason if absent
    assert main(["demo", str(tmp_path)]) == 0
    out = capsys.readouterr().out

    synth = cv2.imread(str(tmp_path / "synthetic_fog_undistort.png"))
    board = cv2.imread(str(tmp_path / "chessboard_left01_undistort.png"))
    assert synth is not None and synth.shape == (720, 2 * 960 + 8, 3)
    assert board is not None and board.shape == (480, 2 * 640 + 8, 3)
    # the two halves differ: the correction did something
    left, right = board[:, :640].astype(int), board[:, 648:].astype(int)
    assert np.abs(left - right).mean() > 2.0

    m = re.search(r"before ([0-9.]+) px, after ([0-9.]+) px", out)
    assert m, out
    before, after = float(m.group(1)), float(m.group(2))
    assert after < 0.5 * before, (before, after)


def test_demo_rejects_an_unknown_preset(tmp_path, capsys):
    assert main(["demo", str(tmp_path), "--preset", "sunny-with-clouds"]) == 2
    assert "unknown preset" in capsys.readouterr().err

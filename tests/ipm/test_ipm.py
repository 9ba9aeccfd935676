"""Mono and stereo IPM on a small rendered stereo scene, and ``tarmac ipm``.

The scene (visible cameras only, 240x180, 7 frames from 3.5 s in, the vehicle moving at a few
m/s) has a tug 8-11 m ahead and a person, cone and fuel truck further: exact truth.
"""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from tarmac.ipm.pipeline import Ipm, IpmSettings, morph_aligned
from tarmac.ipm.truth import GridTruth
from tarmac.models.warp import warp_model
from tarmac.scene.generate import generate_sequence
from tarmac.scene.sequence import load_sequence


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    root = tmp_path_factory.mktemp("ipm") / "seq"
    generate_sequence(root, preset="clear", frames=7, seed=0, scale=0.25, start=3.5, progress=False,
                      cameras=("vis", "vis_right"), baseline=0.3)
    return root


def tarmac(*args):
    return subprocess.run([sys.executable, "-m", "tarmac.cli", *map(str, args)], capture_output=True, text=True)


def test_grid_motion_aligns_the_ground(scene):
    """The ego-motion homography lines the previous grid view up with the current one: over
    the ground (truth regions left out) the difference is smallest at the true motion, not at
    a motion 0.1 / 0.3 m longer or shorter, nor without the warp (the floor is sensor noise)."""
    seq = load_sequence(scene)
    ipm = Ipm(seq, IpmSettings(mode="mono", step=6))
    a, p = ipm.grid_view("vis", 6), ipm.grid_view("vis", 0)
    dx, dy, dyaw = ipm.motion(0, 6)
    assert dx > 0.4
    ground = GridTruth(ipm).region(6) == 0
    errs = {}
    for e in (-0.3, -0.1, 0.0, 0.1, 0.3, -dx):
        h = ipm.grid_motion(dx + e, dy, dyaw)
        b = warp_model(p, h)
        v = ipm.valid["vis"] & (warp_model(ipm.valid["vis"].astype(np.uint8) * 255, h) == 255) & ground
        errs[e] = np.abs(a.astype(int) - b)[v].mean()
    assert min(errs, key=errs.get) == 0.0, errs
    assert errs[0.0] < 0.85 * errs[-dx], errs


@pytest.mark.parametrize("mode", ["mono", "stereo"])
def test_detects_the_tug(scene, mode):
    seq = load_sequence(scene)
    ipm = Ipm(seq, IpmSettings(mode=mode))
    gt = GridTruth(ipm)
    fs, objs = gt.score(ipm.detect(6))
    tug = [o for o in objs if o.cls == "vehicle" and o.range_m < 15]
    assert tug and tug[0].detected, objs
    assert fs.false_alarms <= (4 if mode == "mono" else 2), fs


def test_stage_chain_equals_opencv(scene):
    """The pipeline's erosion / dilation through the stream stage == cv2 (centred)."""
    rng = np.random.default_rng(3)
    m = ((rng.random((40, 30)) < 0.4) * 255).astype(np.uint8)
    for size, op in ((3, "erode"), (5, "dilate")):
        np.testing.assert_array_equal(morph_aligned(m, size, op),
                                      getattr(cv2, op)(m, np.ones((size, size), np.uint8)))


def test_command_mono_and_stereo(scene, tmp_path):
    for mode in ("mono", "stereo"):
        out = tmp_path / mode
        r = tarmac("ipm", "--mode", mode, scene, out, "--no-progress")
        assert r.returncode == 0, r.stderr
        n = 3 if mode == "mono" else 7
        assert len(list((out / "mask").glob("*.png"))) == n
        assert len(list((out / "overlay").glob("*.png"))) == n
        mask = cv2.imread(str(out / "mask" / "000006.png"), cv2.IMREAD_UNCHANGED)
        assert mask.shape == (260, 160) and set(np.unique(mask)) <= {0, 255}
        met = json.loads((out / "metrics.json").read_text())
        assert met["summary"]["frames"] == n and met["summary"]["objects"] > 0
        assert (out / "blobs.csv").read_text().startswith("frame,blob,")
        assert "objects detected" in r.stdout


@pytest.mark.parametrize("case", ["not_a_sequence", "threshold", "erode", "step", "no_right", "frames"])
def test_command_errors_write_nothing(scene, tmp_path, case):
    seq, out = scene, tmp_path / "out"
    args = ["ipm", "--mode", "mono", seq, out]
    if case == "not_a_sequence":
        (tmp_path / "empty").mkdir()
        args[3] = tmp_path / "empty"
    elif case == "threshold":
        args += ["--threshold", "300"]
    elif case == "erode":
        args += ["--erode", "4"]
    elif case == "step":
        args += ["--step", "7"]
    elif case == "no_right":
        mono = tmp_path / "mono"
        generate_sequence(mono, preset="clear", frames=1, scale=0.125, progress=False, cameras=("vis",))
        args = ["ipm", "--mode", "stereo", mono, out]
    else:
        args += ["--frames", "0:2"]
    r = tarmac(*args)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and r.stderr.strip(), r.stderr
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.rtl
@pytest.mark.parametrize("mode", ["stereo", "mono"])
def test_rtl_backend_equals_model(scene, mode):
    """Every pixel stage on the simulated RTL (remap, warp, ipm_diff, morph): same mask."""
    seq = load_sequence(scene)
    got = Ipm(seq, IpmSettings(mode=mode, backend="rtl")).detect(6)
    want = Ipm(seq, IpmSettings(mode=mode)).detect(6)
    np.testing.assert_array_equal(got.raw, want.raw)
    np.testing.assert_array_equal(got.mask, want.mask)


def test_summary_counts_only_scored_objects():
    from tarmac.ipm.truth import FrameScore, ObjectScore, summary

    objs = [ObjectScore(0, 1, "vehicle", 9.0, 1.6, 0.0, 500, 80, True, 0.2),
            ObjectScore(0, 2, "cone", 11.0, 0.7, 0.0, 30, 0, False, 0.0),
            ObjectScore(0, 3, "wing", 20.0, 3.7, 3.3, 0, 0, False, 0.0, scored=False)]
    frames = [FrameScore(0, 2, 1, 3, 1, 40, 4000, 0.1), FrameScore(1, 0, 0, 0, 0, 0, 4000, 0.0)]
    s = summary(frames, objs)
    assert (s["objects"], s["detected"], s["no_region"]) == (2, 1, 1)
    assert s["detection_rate"] == 0.5 and s["false_alarms_per_frame"] == 0.5
    assert s["fp_pixel_rate"] == 40 / 8000 and s["mean_iou"] == pytest.approx(0.05)


def test_command_without_truth(scene, tmp_path):
    """A sequence without truth/ (a real drive): masks and blobs, no metrics, said so."""
    import shutil

    seq = tmp_path / "seq"
    shutil.copytree(scene, seq)
    shutil.rmtree(seq / "truth")
    r = tarmac("ipm", "--mode", "stereo", seq, tmp_path / "out", "--frames", "5:7", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "no metrics" in r.stdout
    assert sorted(p.name for p in (tmp_path / "out" / "mask").iterdir()) == ["000005.png", "000006.png"]
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_components_equal_opencv_with_stats():
    """``components``: the labels of ``cv2.connectedComponents`` with the boxes and areas of a
    Numba pass; the blobs (order, area, box, pixels) and the mask are those the same function
    gives from ``cv2.connectedComponentsWithStats``, on random masks of many densities and
    shapes (single rows and columns, touching the borders, empty, full)."""
    import cv2

    from tarmac.ipm.pipeline import components

    def reference(m, min_area):
        n, lab, st, _ = cv2.connectedComponentsWithStats((m > 0).astype(np.uint8), connectivity=8)
        mask, out = np.zeros_like(m), []
        for k in range(1, n):
            if st[k, cv2.CC_STAT_AREA] < min_area:
                continue
            x0, y0, w, h = (int(v) for v in st[k, :4])
            sel = lab[y0:y0 + h, x0:x0 + w] == k
            mask[y0:y0 + h, x0:x0 + w][sel] = 255
            out.append((int(st[k, cv2.CC_STAT_AREA]), (x0, y0, w, h), sel))
        return mask, out

    rng = np.random.default_rng(5)
    masks = [np.zeros((7, 9), np.uint8), np.full((5, 4), 255, np.uint8), np.ones((1, 13), np.uint8),
             np.ones((11, 1), np.uint8)]
    for _ in range(200):
        h, w = (int(v) for v in rng.integers(1, 50, 2))
        masks.append(((rng.random((h, w)) < rng.uniform(0.02, 0.8)) * rng.integers(1, 256)).astype(np.uint8))
    found = 0
    for m in masks:
        for min_area in (1, 12):
            got, want = components(m, min_area), reference(m, min_area)
            assert np.array_equal(got[0], want[0])
            assert len(got[1]) == len(want[1])
            for a, b in zip(got[1], want[1]):
                assert a[:2] == b[:2] and np.array_equal(a[2], b[2])
            found += len(got[1])
    assert found > 500  # the masks really have blobs

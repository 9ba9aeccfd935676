"""Golden model of the CLAHE core: arithmetic by hand, frame-to-frame state, references, CLI."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

from tarmac.models.clahe import (
    FLAG_FLAT,
    FLAG_SHORT_BLANK,
    ClaheModel,
    _apply,
    _build,
    _histograms,
    clahe_image,
    clahe_sequence,
    clip_factor,
    msb_shift,
    prehist,
)
from tarmac.models.clahe_ref import opencv_clahe, quality, zuiderveld

CSQ = "thermal_raw16/thermimage_csq1024_frame00001.png"


def test_clip_factor_eq_2_16():
    assert clip_factor(0, 1) == 256  # alpha = 0: the uniform bin height n/1024
    assert clip_factor(100, 4) == 4 * 256  # alpha = 100: Smax times it
    assert clip_factor(50, 3) == 512
    for bad in ((-1, 2), (101, 2), (50, 0.5), (100, 300)):
        with pytest.raises(ValueError):
            clip_factor(*bad)


def test_msb_shift_keeps_ten_bits():
    assert msb_shift(0) == -1
    assert msb_shift(1023) == 0
    assert msb_shift(1024) == 1
    assert msb_shift(16295) == 4  # CSQ frame: bits 13..4
    assert msb_shift(65535) == 6


def _hand_lut(hist, n, clip):
    """The datasheet's LUT arithmetic written out in plain Python, one bin at a time."""
    beta = max(1, (n * clip) >> 18)
    e = sum(max(h - beta, 0) for h in hist)
    nb = sum(1 for h in hist if h < beta)
    incr = e // nb if nb else 0
    r = (255 << 24) // n
    cdf, out = 0, []
    for h in hist:
        hh = beta if h >= beta else min(h + incr, beta)
        cdf += hh
        out.append((cdf * r + (1 << 23)) >> 24)
    return out


@pytest.mark.parametrize("shape", [(16, 16), (11, 7), (1, 1)])
def test_build_matches_hand_arithmetic(shape):
    rng = np.random.default_rng(sum(shape))
    h, w = shape
    hist = np.zeros((1, 1, 1024), dtype=np.int64)
    vals = np.concatenate([rng.integers(300, 340, h * w // 2 + 1), rng.integers(0, 1024, h * w)])[:h * w]
    np.add.at(hist[0, 0], vals, 1)
    for clip in (0, 256, 700, 5000, 65535):
        lut, _ = _build(hist, w, h, 16, 16, clip)
        assert lut[0, 0].tolist() == _hand_lut(hist[0, 0].tolist(), h * w, clip)


def test_uniform_histogram_is_identity_ramp():
    """Every bin at the clip limit exactly: nothing is clipped, lut = round(255 (v+1)/1024)."""
    hist = np.full((1, 1, 1024), 64, dtype=np.int64)
    lut, spread = _build(hist, 256, 256, 256, 256, 256)
    want = (np.arange(1, 1025) * 64 * ((255 << 24) // 65536) + (1 << 23)) >> 24
    assert (lut[0, 0] == want).all() and lut[0, 0, -1] == 255
    assert spread == 1024  # every bin holds more than n >> 12 pixels


def test_second_excess_is_dropped():
    """A bin pushed over the limit by the redistribution is clipped again (§2.6.1)."""
    hist = np.zeros((1, 1, 1024), dtype=np.int64)
    hist[0, 0, 0] = 60000
    hist[0, 0, 1] = 5000
    lut, _ = _build(hist, 256, 256, 256, 256, 256 * 8)  # beta = 512
    # excess 60000-512 + 5000-512 = 63976 over 1022 bins: 62 each; bins 2.. get 62
    assert lut[0, 0, 1] - lut[0, 0, 0] == pytest.approx(512 * 255 / 65536, abs=1)
    # mass after: 512 + 512 + 1022*62 < 65536, so the LUT tops out below 255
    assert lut[0, 0, -1] == ((512 * 2 + 1022 * 62) * ((255 << 24) // 65536) + (1 << 23)) >> 24 < 255


def test_histograms_follow_tiles_and_saturate():
    f = np.zeros((20, 36), dtype=np.uint16)
    f[:, 16:] = 5000
    f[17:, 32:] = 65535
    hist, mx = _histograms(f, 2, 4, 4, 3, 2)
    assert mx == 65535
    assert hist[0, 0, 0] == 256 and hist[0, 1, 1023] == 256  # 5000 >> 2 = 1250 -> 1023
    assert hist[1, 2].sum() == 4 * 4 and hist[1, 2, 1023] == 16  # partial corner tile


@pytest.mark.parametrize("tile,size", [((256, 256), (1024, 768)), ((16, 8), (70, 37)), ((2, 4), (9, 13))])
def test_apply_matches_hand_interpolation(tile, size):
    """The output pass against the four-LUT bilinear interpolation written out in NumPy (the
    datasheet's weights in 1/(2·TILE), border tiles clamped, one rounding half up)."""
    rng = np.random.default_rng(tile[0] + size[0])
    (tw, th), (w, h) = tile, size
    ntx, nty = -(-w // tw), -(-h // th)
    lut = rng.integers(0, 256, (nty, ntx, 1024)).astype(np.int64)
    frame = rng.integers(0, 65536, (h, w), dtype=np.uint16)
    shift = 5
    out = np.empty((h, w), np.uint8)
    _apply(frame, lut, shift, tw, th, out)

    def axis(n, t, nt):
        fb = int(np.ceil(np.log2(2 * t)))
        d = 2 * np.arange(n) + 1 - t
        t0 = d >> fb
        return np.clip(t0, 0, nt - 1), np.clip(t0 + 1, 0, nt - 1), d & ((1 << fb) - 1), fb

    xa, xb, fx, fbx = axis(w, tw, ntx)
    ya, yb, fy, fby = axis(h, th, nty)
    v = np.minimum(frame.astype(np.int64) >> shift, 1023)
    Y = np.arange(h)[:, None]
    top = lut[ya[Y], xa[None, :], v] * ((1 << fbx) - fx) + lut[ya[Y], xb[None, :], v] * fx
    bot = lut[yb[Y], xa[None, :], v] * ((1 << fbx) - fx) + lut[yb[Y], xb[None, :], v] * fx
    want = (top * ((1 << fby) - fy[:, None]) + bot * fy[:, None] + (1 << (fbx + fby - 1))) >> (fbx + fby)
    assert np.array_equal(out, want.astype(np.uint8))


def test_first_frames_and_steady_state(shared_data):
    f = cv2.imread(str(shared_data(CSQ)), cv2.IMREAD_UNCHANGED)
    outs, flags = clahe_sequence([f, f, f, f], tile=(256, 256))
    assert flags == 0
    assert (outs[0] == (np.minimum(f >> 6, 1023) >> 2)).all()  # linear before any LUT
    assert (outs[2] == outs[3]).all()  # steady state from the third frame
    assert np.ptp(outs[2]) > np.ptp(outs[1]) > np.ptp(outs[0])
    assert (clahe_image(f) == outs[2]).all()


def test_black_frame_keeps_scope():
    m = ClaheModel(16, 16, 64, 48)
    rng = np.random.default_rng(3)
    scene = rng.integers(9000, 12000, (48, 64)).astype(np.uint16)
    black = np.zeros((48, 64), dtype=np.uint16)
    for _ in range(2):
        m.frame(scene, clip=4096, flat_bins=4)
    shift = m.hist_shift
    m.frame(black, clip=4096, flat_bins=4)
    m.frame(scene, clip=4096, flat_bins=4)
    assert m.flags & FLAG_FLAT  # the black frame is flat: its LUTs are not used
    assert m.hist_shift == shift


def test_flat_frame_detection_and_smoothing(shared_data):
    f = cv2.imread(str(shared_data(CSQ)), cv2.IMREAD_UNCHANGED)[:256, :256]
    flat = np.full_like(f, int(f.mean()))
    m = ClaheModel(64, 64, 256, 256)
    a = [m.frame(x, clip=8320, flat_bins=4) for x in (f, f, f, flat, f)]
    assert m.flags & FLAG_FLAT
    assert (a[4] == a[2]).all()  # the flat frame changed nothing for the frame after it
    # smoothing: a step in the scene reaches the new LUTs gradually
    g = np.ascontiguousarray(np.flipud(f))
    s = ClaheModel(64, 64, 256, 256)
    for x in (f, f, f):
        s.frame(x, clip=8320, smooth=2)
    steps = [s.frame(g, clip=8320, smooth=2) for _ in range(40)]
    ref = ClaheModel(64, 64, 256, 256)
    for x in (f, f, g, g):
        target = ref.frame(x, clip=8320)
    d = [np.abs(o.astype(int) - target).mean() for o in steps]
    assert d[1] > d[4] > d[8] and d[-1] == 0  # gradual, and exactly there in the end


def test_short_blanking_keeps_luts():
    rng = np.random.default_rng(4)
    fr = [rng.integers(0, 60000, (32, 32)).astype(np.uint16) for _ in range(4)]
    m = ClaheModel(16, 16, 32, 32)
    m.frame(fr[0], clip=2000)
    lut = None
    m.frame(fr[1], clip=2000)
    lut = m.lut
    m.frame(fr[2], clip=2000, blank_ok=False)  # frame 1's build abandoned
    assert m.lut is lut and m.flags & FLAG_SHORT_BLANK
    m.frame(fr[3], clip=2000)  # frame 2's histograms were dirty: still the same LUTs
    assert m.lut is lut


def test_bad_frames_rejected():
    m = ClaheModel(16, 16, 32, 32)
    for bad in (np.zeros((4, 4), np.uint8), np.zeros((4, 4, 3), np.uint16), np.zeros((33, 4), np.uint16)):
        with pytest.raises(ValueError):
            m.frame(bad, clip=256)
    with pytest.raises(ValueError):
        ClaheModel(24, 16)


@pytest.mark.parametrize("alpha,smax,psnr_min,mean_max", [(50, 8, 40, 2.5), (50, 64, 40, 2.5), (100, 255, 55, 0.5)])
def test_quality_against_float_reference(shared_data, alpha, smax, psnr_min, mean_max):
    """Model vs textbook Zuiderveld (float) on the same 10-bit values; OpenCV beside it."""
    f = cv2.imread(str(shared_data(CSQ)), cv2.IMREAD_UNCHANGED)
    c = clip_factor(alpha, smax)
    v = prehist(f, msb_shift(f.max()))
    ref = zuiderveld(v, tile=(256, 256), clip=c / 256)
    q = quality(clahe_image(f, clip=c), ref)
    assert q["psnr_db"] > psnr_min and q["mean_abs"] < mean_max, q
    qo = quality(opencv_clahe(v, tile=(256, 256), clip=c / 256), ref)
    assert qo["mean_abs"] >= q["mean_abs"] * 0.5  # recorded in the datasheet; OpenCV redistributes differently


def test_cli_enhance(tmp_path, shared_data):
    src = shared_data(CSQ)
    out = tmp_path / "o.png"
    run = [sys.executable, "-m", "tarmac.cli", "enhance"]
    p = subprocess.run(run + [str(src), str(out), "--clip", "50", "--smax", "64"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    got = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert got.dtype == np.uint8 and (got == clahe_image(cv2.imread(str(src), -1), clip=clip_factor(50, 64))).all()
    # 8-bit and colour inputs: a clear error, nothing written
    cv2.imwrite(str(tmp_path / "g8.png"), np.zeros((8, 8), np.uint8))
    cv2.imwrite(str(tmp_path / "c16.png"), np.zeros((8, 8, 3), np.uint16))
    for bad, word in (("g8.png", "uint8"), ("c16.png", "channel")):
        o = tmp_path / f"out_{bad}"
        p = subprocess.run(run + [str(tmp_path / bad), str(o)], capture_output=True, text=True)
        assert p.returncode != 0 and word in p.stderr and not o.exists()
    # a sequence with an 8-bit frame in it writes nothing
    seq, dst = tmp_path / "seq", tmp_path / "dst"
    seq.mkdir()
    f = cv2.imread(str(src), -1)[:64, :64]
    for i in range(3):
        cv2.imwrite(str(seq / f"f{i}.png"), f)
    cv2.imwrite(str(seq / "f3.png"), np.zeros((64, 64), np.uint8))
    p = subprocess.run(run + ["--sequence", str(seq), str(dst), "--tile", "32"], capture_output=True, text=True)
    assert p.returncode != 0 and not dst.exists()
    (seq / "f3.png").unlink()
    p = subprocess.run(run + ["--sequence", str(seq), str(dst), "--tile", "32"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert sorted(x.name for x in dst.iterdir()) == ["f0.png", "f1.png", "f2.png"]

"""tarmac_line_buffer: exact vertical window columns, framing, row validity, malformed lines."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.line_buffer import line_buffer_columns, line_buffer_model
from tarmac.sim.check import assert_stream, frames_to_beats
from tarmac.sim.video_tb import Out, VideoTB, unpack_lanes

pytestmark = pytest.mark.rtl
DATA_W = 8


def run(lines: int, max_w: int, beats: np.ndarray, width: int, height: int, stalls,
        seed: int = 3):
    """Stream ``beats``: as whole frames when ``width`` > 0 (framing checked), else raw."""
    tb = VideoTB("common/line_buffer", {"DATA_W": DATA_W, "MAX_W": max_w, "LINES": lines},
                 outputs=[Out("m_axis", lanes=lines, bits=DATA_W, sideband=("m_rows_valid",))],
                 status=["err_long_line"], pins={"err_clear": 0})
    tb.beats(beats)
    if width:
        for _ in range(len(beats) // (width * height)):
            tb.expect(height, width)
    else:
        tb.expect_beats(len(beats))
    return tb.run(stalls, seed, timeout_s=300)


def check(res, beats: np.ndarray, lines: int, max_w: int, width: int = 0) -> None:
    """Every known column slice, tuser/tlast/rows_valid of every beat, the flag at the end."""
    assert res.errors == "", res.errors
    want_cols, want_flags, want_err = line_buffer_model(beats, lines, max_w)
    out = res.frames["m_axis"]
    if width:
        got_cols = np.concatenate([f.reshape(-1, lines) for f in out])
        # whole frames: the sink checked tuser/tlast against the framing rule
        got_flags = np.stack([beats[:, 1], beats[:, 2]], axis=1)
    else:
        got_cols = unpack_lanes(out[0][:, 0], lines, DATA_W)
        got_flags = out[0][:, 1:3]
    rows_valid = np.concatenate([np.ravel(v) for v in res.sideband["m_axis"]["m_rows_valid"]])
    assert len(got_cols) == len(beats), f"got {len(got_cols)} output beats for {len(beats)} inputs"
    bad = np.argwhere((want_cols >= 0) & (got_cols != want_cols))
    if bad.size:
        k, i = (int(v) for v in bad[0])
        where = f"beat {k}" + (f" (x={k % width}, y={(k // width)})" if width else "")
        pytest.fail(f"{len(bad)} column mismatches; first at {where}, slice {i} (row y-{i}): "
                    f"got {got_cols[k, i]}, expected {want_cols[k, i]}")
    got_flags = np.concatenate([got_flags, rows_valid[:, None]], axis=1)
    for j, name in enumerate(("tuser", "tlast", "rows_valid")):
        bad = np.flatnonzero(got_flags[:, j] != want_flags[:, j])
        assert bad.size == 0, (f"{name}: {bad.size} mismatches; first at beat {bad[0]}: "
                               f"got {got_flags[bad[0], j]}, expected {want_flags[bad[0], j]}")
    assert res.final["err_long_line"] == want_err


@pytest.mark.parametrize("lines", [3, 5])
def test_stalls(lines, stalls2):
    """Three 37x9 frames (below MAX_W=64): every column exact, framing exact, 1.00 cycle/pixel."""
    rng = np.random.default_rng(lines)
    h, w = 9, 37
    frames = rng.integers(0, 256, size=(3, h, w), dtype=np.int64)
    beats = frames_to_beats(frames)
    res = run(lines, 64, beats, w, h, stalls2)
    check(res, beats, lines, 64, width=w)
    # The frame face of the model: slices above the frame (rows_valid bit 0) hold the
    # previous frame in the RTL and 0 in the model; the rows_valid masks must agree.
    want = [line_buffer_columns(f, lines) for f in frames]
    for k, (cols, valid) in enumerate(want):
        side = res.sideband["m_axis"]["m_rows_valid"][k]
        assert (side == valid).all(), f"frame {k}: rows_valid differs from the frame model"
        bits = (side[..., None] >> np.arange(lines)) & 1
        res.frames["m_axis"][k] = np.where(bits == 1, res.frames["m_axis"][k], 0)
    assert_stream(res, [c for c, _ in want], stalls=stalls2)


@pytest.mark.parametrize("w", [1, 2, 3, 64])
def test_widths(w):
    """Lines of one, two and three pixels (a read meets writes of its column still in flight:
    the bypasses) and lines of exactly MAX_W."""
    rng = np.random.default_rng(w)
    frames = rng.integers(0, 256, size=(2, 7, w), dtype=np.int64)
    beats = frames_to_beats(frames)
    for stalls in (("none", "none"), ("random", "random"), ("periodic", "none"),
                   ("none", "periodic")):
        check(run(3, 64, beats, w, 7, stalls, seed=w), beats, 3, 64, width=w)


@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "periodic")], ids="-".join)
def test_malformed(stalls):
    """Short lines, a missing tlast (line too long for MAX_W), a tuser mid-frame, no tuser."""
    rng = np.random.default_rng(7)

    def line(n, last=True, user=False):
        b = np.zeros((n, 3), dtype=np.int64)
        b[:, 0] = rng.integers(0, 256, size=n)
        b[0, 1] = int(user)
        b[-1, 2] = int(last)
        return b

    beats = np.concatenate([
        line(10), line(10),                      # pixels before any tuser
        line(20, user=True), line(12), line(20), line(5),   # short lines
        line(90),                                # longer than MAX_W=64: err_long_line
        line(20), line(7, last=False),           # line cut by ...
        line(20, user=True), line(20), line(20), # ... a new start of frame
    ])
    res = run(4, 64, beats, 0, 0, stalls)
    check(res, beats, 4, 64)
    assert res.final["err_long_line"] == 1


@pytest.mark.slow
def test_vga_frames_random():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(2, 480, 640), dtype=np.int64)
    beats = frames_to_beats(frames)
    check(run(5, 1024, beats, 640, 480, ("random", "random")), beats, 5, 1024, width=640)

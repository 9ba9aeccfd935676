"""tarmac_line_buffer: exact vertical window columns, framing, row validity, malformed lines."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.axis import STALL_KINDS, cycles_per_beat
from tarmac.sim.runner import core_sources, run_sim

SOURCES = core_sources("common/line_buffer")
DATA_W = 8


def line_buffer_model(beats: np.ndarray, lines: int, max_w: int):
    """Bit-exact model of tarmac_line_buffer on any beat stream.

    Parameters
    ----------
    beats : (N, 3) int array of (pixel, tuser, tlast).

    Returns
    -------
    cols : (N, lines) int64, cols[k, i] = pixel (x, y - i) for beat k, or -1 where the RAM
        word was never written since reset (the hardware's value is then undefined).
    flags : (N, 3) int64, (tuser, tlast, rows_valid) of each output beat.
    err : int, the sticky long-line flag after the stream.

    The column address follows the stream: 0 at tuser, +1 per pixel, back to 0 after tlast,
    held at max_w - 1 (and err set) when a line runs longer; the row counter restarts at
    tuser and counts lines (saturating at lines - 1); rows_valid bit i = (i <= row).
    """
    ram: dict[int, list[int]] = {}
    x = row = err = 0
    cols = np.full((len(beats), lines), -1, dtype=np.int64)
    flags = np.zeros((len(beats), 3), dtype=np.int64)
    for k, (d, u, last) in enumerate(np.asarray(beats, dtype=np.int64).tolist()):
        px, prow = (0, 0) if u else (x, row)
        word = ram.get(px, [-1] * (lines - 1))
        cols[k] = [d] + word
        flags[k] = (u, last, sum(1 << i for i in range(lines) if i <= prow))
        ram[px] = [d] + word[:-1]
        if last:
            x, row = 0, min(prow + 1, lines - 1)
        else:
            row = prow
            if px == max_w - 1:
                err = 1
            else:
                x = px + 1
    return cols, flags, err


def frames_to_beats(frames: np.ndarray) -> np.ndarray:
    n, h, w = frames.shape
    k = np.arange(h * w)
    user = np.tile((k == 0).astype(np.int64), n)
    last = np.tile((k % w == w - 1).astype(np.int64), n)
    return np.stack([frames.reshape(-1), user, last], axis=1)


def unpack_cols(words: np.ndarray, lines: int) -> np.ndarray:
    words = np.asarray(words, dtype=np.int64)
    return np.stack([(words >> (DATA_W * i)) & ((1 << DATA_W) - 1) for i in range(lines)], axis=1)


def run(lines: int, max_w: int, beats: np.ndarray, width: int, height: int,
        src: str, snk: str, seed: int = 3) -> dict:
    return run_sim("tarmac_line_buffer", SOURCES,
                   {"DATA_W": DATA_W, "MAX_W": max_w, "LINES": lines},
                   "tarmac.sim.tb_line_buffer",
                   {"beats": beats, "width": width, "height": height,
                    "src_stall": src, "snk_stall": snk, "seed": seed}, timeout_s=300)


def check(out: dict, beats: np.ndarray, lines: int, max_w: int, width: int = 0) -> None:
    assert out["errors"] == "", out["errors"]
    want_cols, want_flags, want_err = line_buffer_model(beats, lines, max_w)
    got = out["out"]
    assert got.shape == (len(beats), 4), f"got {got.shape[0]} output beats for {len(beats)} inputs"
    got_cols = unpack_cols(got[:, 0], lines)
    known = want_cols >= 0
    bad = np.argwhere(known & (got_cols != want_cols))
    if bad.size:
        k, i = (int(v) for v in bad[0])
        where = f"beat {k}" + (f" (x={k % width}, y={(k // width)})" if width else "")
        pytest.fail(f"{len(bad)} column mismatches; first at {where}, slice {i} (row y-{i}): "
                    f"got {got_cols[k, i]}, expected {want_cols[k, i]}")
    for j, name in enumerate(("tuser", "tlast", "rows_valid")):
        bad = np.flatnonzero(got[:, 1 + j] != want_flags[:, j])
        assert bad.size == 0, (f"{name}: {bad.size} mismatches; first at beat {bad[0]}: "
                               f"got {got[bad[0], 1 + j]}, expected {want_flags[bad[0], j]}")
    assert out["err_long_line"] == want_err


@pytest.mark.rtl
@pytest.mark.parametrize("snk_stall", STALL_KINDS)
@pytest.mark.parametrize("src_stall", STALL_KINDS)
@pytest.mark.parametrize("lines", [3, 5])
def test_stalls(lines, src_stall, snk_stall):
    """Three 37x9 frames (below MAX_W=64): every column exact, framing exact, 1.00 cycle/pixel."""
    rng = np.random.default_rng(lines)
    h, w = 9, 37
    frames = rng.integers(0, 256, size=(3, h, w), dtype=np.int64)
    beats = frames_to_beats(frames)
    out = run(lines, 64, beats, w, h, src_stall, snk_stall)
    check(out, beats, lines, 64, width=w)
    if src_stall == snk_stall == "none":
        rates = cycles_per_beat(out["cycles"], w * h)
        assert rates and all(r == 1.0 for r in rates), f"expected exactly 1.00 cycle per pixel, got {rates}"


@pytest.mark.rtl
@pytest.mark.parametrize("w", [1, 2, 3, 64])
def test_widths(w):
    """Lines of one, two and three pixels (a read meets writes of its column still in flight:
    the bypasses) and lines of exactly MAX_W."""
    rng = np.random.default_rng(w)
    frames = rng.integers(0, 256, size=(2, 7, w), dtype=np.int64)
    beats = frames_to_beats(frames)
    for src, snk in (("none", "none"), ("random", "random"), ("periodic", "none"),
                     ("none", "periodic")):
        out = run(3, 64, beats, w, 7, src, snk, seed=w)
        check(out, beats, 3, 64, width=w)


@pytest.mark.rtl
@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "periodic")])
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
    out = run(4, 64, beats, 0, 0, *stalls)
    check(out, beats, 4, 64)
    assert out["err_long_line"] == 1


@pytest.mark.rtl
@pytest.mark.slow
def test_vga_frames_random():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(2, 480, 640), dtype=np.int64)
    beats = frames_to_beats(frames)
    out = run(5, 1024, beats, 640, 480, "random", "random")
    check(out, beats, 5, 1024, width=640)

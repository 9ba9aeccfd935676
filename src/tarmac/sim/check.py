"""Checks every RTL test shares: stall combinations, one stream assertion, framing helpers.

Pure NumPy (no simulator): ``tests/rtl/conftest.py`` turns the stall lists into fixtures,
tests import :func:`assert_stream` from here, and the framing rule itself is
:func:`tarmac.sim.axis.frame_flags` (tuser on the first beat, tlast per line), used by the
source, the sink's framing check, the beat-level models and :func:`frames_to_beats`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from tarmac.sim.axis import STALL_KINDS, first_difference, frame_flags
from tarmac.sim.video_tb import Result

STALLS2 = list(itertools.product(STALL_KINDS, repeat=2))
STALLS3 = list(itertools.product(STALL_KINDS, repeat=3))
SMOKE2 = [("none", "none"), ("random", "random")]
SMOKE3 = [("none", "none", "none"), ("random", "random", "random")]


def stall_id(stalls: Sequence[str]) -> str:
    return "-".join(stalls)


def frames_to_beats(frames: np.ndarray) -> np.ndarray:
    """N x H x W frames -> (N*H*W) x 3 beats (data, tuser, tlast) by the framing rule."""
    f = np.asarray(frames, dtype=np.int64)
    if f.ndim == 2:
        f = f[None]
    n, h, w = f.shape
    user, last = frame_flags(h, w, n)
    return np.stack([f.reshape(-1), user, last], axis=1)


def mismatch(got: np.ndarray, want: np.ndarray, what: str = "frame") -> str | None:
    """First differing element (coordinates and both values), or None when equal."""
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape:
        return f"{what}: shape {got.shape}, expected {want.shape}"
    found = first_difference(got, want)
    if found is None:
        return None
    n, idx = found
    names = ("y", "x", "c") if got.ndim <= 3 else tuple(f"i{k}" for k in range(got.ndim))
    where = ", ".join(f"{n}={i}" for n, i in zip(names, idx))
    if got.ndim == 1:
        where = f"beat {idx[0]}"
    return (f"{what}: {n} values differ; first at ({where}): rtl {got[idx].tolist()}, "
            f"model {want[idx].tolist()}")


def assert_stream(res: Result, want: Sequence, port: str | None = None, *,
                  stalls: Sequence[str] | None = None, skip: Sequence[int] = (),
                  rate_frames: Sequence[int] | None = None) -> None:
    """Check one output stream of a run against the model.

    Parameters
    ----------
    res
        What :meth:`VideoTB.run` returned.
    want
        Expected frames (or n x 3 beat arrays), one per expectation, in order; ``None``
        entries and indices in ``skip`` are not compared (a malformed frame's output).
    port
        Output prefix (default: the first output of the run).
    stalls
        The run's stall kinds; when all are ``"none"``, every compared frame (or those in
        ``rate_frames``) must take exactly one clock per beat, first to last beat.
    """
    assert res.errors == "", f"stream monitor / framing errors:\n{res.errors}"
    port = port or next(iter(res.frames))
    got = res.frames[port]
    assert len(got) == len(want), f"{port}: {len(got)} outputs, expected {len(want)}"
    for k, (g, w) in enumerate(zip(got, want)):
        if w is None or k in skip:
            continue
        msg = mismatch(g, w, f"{port} output {k}")
        assert msg is None, msg
    if stalls is not None and all(s == "none" for s in stalls):
        check = rate_frames if rate_frames is not None else [
            k for k, w in enumerate(want) if w is not None and k not in skip]
        for k in check:
            first, last = (int(c) for c in res.cycles[port][k])
            beats = res.beat_counts[port][k]
            rate = (last - first + 1) / beats
            assert rate == 1.0, (f"{port} output {k}: {last - first + 1} clocks for {beats} "
                                 f"beats ({rate:.4f} clocks per beat), expected exactly 1.00")


__all__ = ["STALLS2", "STALLS3", "SMOKE2", "SMOKE3", "stall_id", "frames_to_beats", "mismatch",
           "assert_stream", "frame_flags"]

"""Per-frame settings of ``tarmac_remap``: captured at the ``s_axis`` start-of-frame handshake.

The rule (docs/cores/common.md, "Per-frame settings"): ``cfg_width``, ``cfg_height`` and
``cfg_fill`` are read in the clock where the frame's first beat is accepted
(``s_axis_tvalid && s_axis_tready && s_axis_tuser``) and travel with that frame, however long
it then waits inside the core. These tests write each frame's settings only once the
previous frames have been taken (``lead`` clocks before the frame's first beat is offered)
and, with ``scramble_cfg``, drive random values on the cfg pins right after every SOF
handshake, so a core that reads its settings at any other time gets them wrong.

Self-contained on purpose (own helpers, the 48x32 / N_LINES 16 build of test_remap.py), so
it moves to the declarative testbench as one file.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tarmac.models.remap import FILL_WORD, pack_words, reach, remap_model
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.remap_rtl import RemapScript, parameters, run_script

pytestmark = pytest.mark.rtl

W, H, NL = 48, 32, 16
PARAMS = parameters(1, W, H, NL)
ALL_STALLS = list(itertools.product(STALL_KINDS, repeat=3))


def identity(h: int, w: int) -> np.ndarray:
    y = np.zeros((h, w), dtype=np.int64)
    x = np.arange(w)[None, :] + y
    return pack_words(x, y, y, y)


def random_table(rng, h: int, w: int) -> np.ndarray:
    """Words in reach of every kind: interior, borders, outside the frame, fill words."""
    up, down = reach(NL)
    x0 = rng.integers(0, w + 2, (h, w))  # some beyond the right edge (filled)
    dy = rng.integers(-min(up, 3), min(down, 3) + 1, (h, w))  # some above / below the frame
    tab = pack_words(x0, dy, rng.integers(0, 64, (h, w)), rng.integers(0, 64, (h, w)))
    return np.where(rng.random((h, w)) < 0.1, np.uint32(FILL_WORD), tab).astype(np.uint32)


def first_mismatch(got: np.ndarray, want: np.ndarray, what: str) -> str | None:
    if got.shape != want.shape:
        return f"{what}: shape {got.shape} != {want.shape}"
    bad = np.argwhere(got != want)
    if bad.size == 0:
        return None
    y, x = (int(v) for v in bad[0])
    return (f"{what}: {len(bad)} pixels differ; first at x={x}, y={y}: "
            f"rtl {int(got[y, x])}, model {int(want[y, x])}")


def check(res: dict, expected: list) -> None:
    """Frames exact, no monitor error, no beat beyond them, status_err 0 throughout."""
    assert res["errors"] == "", f"stream monitor/sink errors:\n{res['errors']}"
    assert len(res["frames"]) == len(expected)
    for k, (got, want) in enumerate(zip(res["frames"], expected)):
        msg = first_mismatch(got, want, f"frame {k} ({want.shape[1]}x{want.shape[0]})")
        assert msg is None, msg
    seen = int(np.bitwise_or.reduce(res["status"])) | int(res["status_final"])
    assert seen == 0, f"status_err {seen:#x} on well-formed input"


def test_issue7_reproduction():
    """The probe's case: three 1x1 frames (fill 5), one 2x1 (fill 6), settings 1 clock ahead.

    Reading cfg when the SOF leaves the input slice gave 6 beats
    ``[10][20][30 tlast=0][6][40][50]`` and status_err 0x5.
    """
    script = RemapScript(1)
    expected = []
    for pixels, fill in (([10], 5), ([20], 5), ([30], 5), ([40, 50], 6)):
        img = np.asarray([pixels], dtype=np.uint8)
        script.frame(img, fill, lead=1).coef(identity(*img.shape)).expect(*img.shape)
        expected.append(img)
    res = run_script(script, PARAMS)
    check(res, expected)


TINY = [(1, 1), (1, 2), (2, 1), (1, 1), (2, 2), (3, 1), (1, 3), (1, 1), (2, 1), (1, 2),
        (5, 1), (1, 1), (1, 4), (2, 3), (1, 1), (1, 1)]  # (h, w)


def _tiny_script(rng, scramble: bool):
    script, expected = RemapScript(1, scramble_cfg=scramble), []
    for k, (h, w) in enumerate(TINY):
        img = rng.integers(0, 256, (h, w), dtype=np.uint8)
        tab = random_table(rng, h, w)
        fill = int(rng.integers(0, 256))
        expected.append(remap_model(img, tab, n_lines=NL, fill=fill))
        script.frame(img, fill, lead=1 + k % 3).coef(tab).expect(h, w)
    return script, expected


TINY_STALLS = [("none", "none", "none"), ("none", "none", "random"),
               ("random", "none", "periodic"), ("periodic", "random", "random"),
               ("random", "random", "random")]


@pytest.mark.parametrize("stalls", TINY_STALLS, ids=["-".join(s) for s in TINY_STALLS])
def test_tiny_frames_back_to_back(stalls):
    """1x1, 2x1, 1x2 ... frames back to back, each with its own size and fill."""
    idx = TINY_STALLS.index(stalls)
    rng = np.random.default_rng(700 + idx)
    script, expected = _tiny_script(rng, scramble=idx % 2 == 1)
    res = run_script(script, PARAMS, stalls=stalls, seed=idx)
    check(res, expected)


@pytest.mark.slow
@pytest.mark.parametrize("stalls", ALL_STALLS, ids=["-".join(s) for s in ALL_STALLS])
def test_tiny_frames_all_stalls(stalls):
    idx = ALL_STALLS.index(stalls)
    rng = np.random.default_rng(800 + idx)
    script, expected = _tiny_script(rng, scramble=True)
    res = run_script(script, PARAMS, stalls=stalls, seed=idx)
    check(res, expected)


BLOCKED_STALLS = [("none", "none", "periodic"), ("random", "periodic", "random"),
                  ("none", "random", "random")]


@pytest.mark.parametrize("stalls", BLOCKED_STALLS, ids=["-".join(s) for s in BLOCKED_STALLS])
def test_settings_change_while_blocked(stalls):
    """Settings rewritten (then scrambled) while earlier frames still wait inside the core.

    Frames taller than the line buffer and a stalled output hold the input back: each next
    frame's first beat is offered 1-3 clocks after its settings, while the frames before it
    are still being written or drained, and the pins carry random values after every SOF.
    """
    idx = BLOCKED_STALLS.index(stalls)
    rng = np.random.default_rng(900 + idx)
    sizes = [(32, 48, 0), (3, 5, 17), (1, 1, 99), (24, 40, 250), (1, 2, 3), (32, 47, 128),
             (2, 1, 64)]
    script, expected = RemapScript(1, scramble_cfg=True), []
    for k, (h, w, fill) in enumerate(sizes):
        img = rng.integers(0, 256, (h, w), dtype=np.uint8)
        tab = random_table(rng, h, w)
        expected.append(remap_model(img, tab, n_lines=NL, fill=fill))
        script.frame(img, fill, lead=1 + k % 3).coef(tab).expect(h, w)
    res = run_script(script, PARAMS, stalls=stalls, seed=idx)
    check(res, expected)

"""Per-frame settings of ``tarmac_remap``: captured at the ``s_axis`` start-of-frame handshake.

The rule (docs/cores/common.md, "Per-frame settings"): ``cfg_width``, ``cfg_height`` and
``cfg_fill`` are read in the clock where the frame's first beat is accepted
(``s_axis_tvalid && s_axis_tready && s_axis_tuser``) and travel with that frame, however long
it then waits inside the core. On the declarative testbench (``remap_tb`` with
``cfg_when="sof"``): each frame's settings are written once every earlier pixel has been
taken, ``cfg_lead`` clocks before the frame's first beat is offered, and with
``cfg_scramble=True`` the pins are complemented right after every SOF handshake, so a core
that reads its settings at any other time gets them wrong. Every run must also leave
``status_err`` at 0 (well-formed input) and produce no beat beyond the expected frames.
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.remap import FILL_WORD, pack_words, reach, remap_model
from tarmac.sim.check import STALLS3, assert_stream, stall_id
from tarmac.sim.remap_rtl import remap_tb, run_tb, settings
from tarmac.syn.cores import get_core

pytestmark = pytest.mark.rtl

# The 48x32, N_LINES 16 mono build of test_remap.py (a test configuration of the .core).
PARAMS = get_core("remap").test_params("small_mono")
NL = PARAMS["N_LINES"]


def identity(h: int, w: int) -> np.ndarray:
    zero = np.zeros((h, w), dtype=np.int64)
    return pack_words(np.arange(w)[None, :] + zero, zero, zero, zero).astype(np.uint32)


def random_table(rng, h: int, w: int) -> np.ndarray:
    """Words in reach of every kind: interior, borders, outside the frame, fill words."""
    up, down = reach(NL)
    x0 = rng.integers(0, w + 2, (h, w))  # some beyond the right edge (filled)
    dy = rng.integers(-min(up, 3), min(down, 3) + 1, (h, w))  # some above / below the frame
    tab = pack_words(x0, dy, rng.integers(0, 64, (h, w)), rng.integers(0, 64, (h, w)))
    return np.where(rng.random((h, w)) < 0.1, np.uint32(FILL_WORD), tab).astype(np.uint32)


def script(frames, *, cfg_lead: int, scramble: bool):
    """A remap run of ``(image, table, fill)`` frames back to back, and the model's output."""
    tb, expected = remap_tb(PARAMS, cfg_when="sof", cfg_lead=cfg_lead, cfg_scramble=scramble), []
    for img, tab, fill in frames:
        h, w = img.shape
        expected.append(remap_model(img, tab, n_lines=NL, fill=fill))
        tb.frame(img, settings(w, h, fill, 1)).frame(tab, port="s_coef").expect(h, w)
    return tb, expected


def check(res, expected, stalls=None) -> None:
    """Frames exact, no monitor error or stray beat, status_err 0 throughout."""
    assert_stream(res, expected, stalls=stalls)
    seen = int(np.bitwise_or.reduce(res.status["status_err"])) | res.final["status_err"]
    assert seen == 0, f"status_err {seen:#x} on well-formed input"


@pytest.mark.parametrize("cfg_lead", [1, 2])
def test_issue7_probe_pins_scrambled(cfg_lead):
    """Issue 7's probe (three 1x1 frames with fill 5, one 2x1 with fill 6, identity tables),
    with the pins complemented after every SOF handshake.

    Reading cfg when the SOF leaves the input slice gave 6 beats
    ``[10][20][30 tlast=0][6][40][50]`` and status_err 0x5 (the unscrambled probe is
    ``test_remap.py::test_issue7_settings_one_clock_before_sof``).
    """
    frames = [(np.asarray([p], dtype=np.uint8), identity(1, len(p)), f)
              for p, f in (([10], 5), ([20], 5), ([30], 5), ([40, 50], 6))]
    tb, expected = script(frames, cfg_lead=cfg_lead, scramble=True)
    res = run_tb(tb, PARAMS)
    check(res, expected)
    assert [f.ravel().tolist() for f in res.frames["m_axis"]] == [[10], [20], [30], [40, 50]]


TINY = [(1, 1), (1, 2), (2, 1), (1, 1), (2, 2), (3, 1), (1, 3), (1, 1), (2, 1), (1, 2),
        (5, 1), (1, 1), (1, 4), (2, 3), (1, 1), (1, 1)]  # (h, w)


def _tiny_frames(rng):
    return [(rng.integers(0, 256, (h, w), dtype=np.uint8), random_table(rng, h, w),
             int(rng.integers(0, 256))) for h, w in TINY]


TINY_STALLS = [("none", "none", "none"), ("none", "none", "random"),
               ("random", "none", "periodic"), ("periodic", "random", "random"),
               ("random", "random", "random")]


@pytest.mark.parametrize("stalls", TINY_STALLS, ids=stall_id)
def test_tiny_frames_back_to_back(stalls):
    """1x1, 2x1, 1x2 ... frames back to back, each with its own size and fill.

    The settings' lead (1..3 clocks) and the scramble vary with the stall mix.
    """
    idx = TINY_STALLS.index(stalls)
    rng = np.random.default_rng(700 + idx)
    tb, expected = script(_tiny_frames(rng), cfg_lead=1 + idx % 3, scramble=idx % 2 == 1)
    check(run_tb(tb, PARAMS, stalls=stalls, seed=idx), expected)


@pytest.mark.slow
@pytest.mark.parametrize("stalls", STALLS3, ids=stall_id)
def test_tiny_frames_all_stalls(stalls):
    idx = STALLS3.index(stalls)
    rng = np.random.default_rng(800 + idx)
    tb, expected = script(_tiny_frames(rng), cfg_lead=1 + idx % 3, scramble=True)
    check(run_tb(tb, PARAMS, stalls=stalls, seed=idx), expected)


BLOCKED_STALLS = [("none", "none", "periodic"), ("random", "periodic", "random"),
                  ("none", "random", "random")]


@pytest.mark.parametrize("stalls", BLOCKED_STALLS, ids=stall_id)
def test_settings_change_while_blocked(stalls):
    """Settings rewritten (then scrambled) while earlier frames still wait inside the core.

    Frames taller than the line buffer and a stalled output hold the input back: each next
    frame's settings are written as soon as the previous frame's last pixel is taken (the
    frames before it are still being written or drained) and its first beat is offered
    1-3 clocks later, so the new settings stand while ``s_axis_tready`` is low; the pins
    carry their complement after every SOF.
    """
    idx = BLOCKED_STALLS.index(stalls)
    rng = np.random.default_rng(900 + idx)
    sizes = [(32, 48, 0), (3, 5, 17), (1, 1, 99), (24, 40, 250), (1, 2, 3), (32, 47, 128),
             (2, 1, 64)]
    frames = [(rng.integers(0, 256, (h, w), dtype=np.uint8), random_table(rng, h, w), fill)
              for h, w, fill in sizes]
    tb, expected = script(frames, cfg_lead=1 + idx % 3, scramble=True)
    check(run_tb(tb, PARAMS, stalls=stalls, seed=idx), expected)

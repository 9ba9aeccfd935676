"""RTL of ``tarmac_fusion`` against the golden model ``tarmac.models.fusion``.

Through the declarative testbench (``tarmac.sim.fusion_rtl.run_fusion`` on ``VideoTB``):
whole frames compared bit for bit, monitors silent on the three ports, no stray beat, and the
settings pins scrambled right after each start-of-frame handshake (so a core that read them
later would fail). Small builds (MAX 64x48) for random frames under every stall mix,
back-to-back frames, settings changes and malformed input; one full-size build (1024x768)
for the real pairs.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tarmac.models.fusion import MODES, FusionSettings, fuse_sequence, ir_stats
from tarmac.sim.axis import STALL_KINDS, pack_rgb
from tarmac.sim.check import assert_stream, mismatch
from tarmac.sim.fusion_rtl import OUT, run_fusion

pytestmark = pytest.mark.rtl

H, W = 12, 16
ALL_STALLS = list(itertools.product(STALL_KINDS, repeat=3))
DEFAULT_STALLS = [("none", "none", "none"), ("random", "random", "random"),
                  ("periodic", "random", "none"), ("none", "periodic", "random"),
                  ("random", "none", "periodic")]
#: The datasheet's minimum blanking: clocks from a frame's last IR handshake to the next
#: frame's SOF handshake from which the next frame sees this frame's statistics. With
#: ``lead`` idle clocks after the last handshake, the SOF handshake comes ``lead + 1`` later.
MIN_BLANK = 41


def random_pairs(rng, n, h=H, w=W):
    irs = [rng.integers(0, 256, (h, w), dtype=np.uint8) for _ in range(n)]
    for ir in irs:  # a warm patch, so the inlay mode has something to inlay
        ir[: h // 3, : w // 3] = rng.integers(220, 256, (h // 3, w // 3))
    viss = [rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for _ in range(n)]
    return irs, viss


def every_mode(rng, n):
    modes = list(MODES) * ((n + 3) // 4)
    return [FusionSettings(modes[k], weight=int(rng.integers(0, 257)), k4=int(rng.integers(0, 16)))
            for k in range(n)]


def flags(res) -> int:
    return int(res.final["status_err"])


def _random_case(stalls):
    idx = ALL_STALLS.index(stalls)
    rng = np.random.default_rng(100 + idx)
    irs, viss = random_pairs(rng, 5)
    sets = every_mode(rng, 5)
    res = run_fusion(irs, viss, sets, stalls=stalls, seed=idx)
    assert_stream(res, fuse_sequence(irs, viss, sets))
    assert flags(res) == 0


@pytest.mark.parametrize("stalls", DEFAULT_STALLS, ids=["-".join(s) for s in DEFAULT_STALLS])
def test_random_frames_every_mode(stalls):
    _random_case(stalls)


SLOW_STALLS = [s for s in ALL_STALLS if s not in DEFAULT_STALLS]


@pytest.mark.slow
@pytest.mark.parametrize("stalls", SLOW_STALLS, ids=["-".join(s) for s in SLOW_STALLS])
def test_random_frames_every_mode_all_stalls(stalls):
    _random_case(stalls)


def test_inlay_inlays_and_uses_the_previous_frame():
    rng = np.random.default_rng(5)
    irs, viss = random_pairs(rng, 3)
    sets = [FusionSettings("inlay", weight=256, k4=4)] * 3
    res = run_fusion(irs, viss, sets)
    want = fuse_sequence(irs, viss, sets)
    assert_stream(res, want)
    assert np.array_equal(want[0], viss[0])  # no statistics yet: nothing inlaid
    assert (want[1] != viss[1]).any(axis=2).sum() >= (H // 3) * (W // 3)  # the warm patch


def test_one_pixel_per_clock_back_to_back():
    rng = np.random.default_rng(7)
    irs, viss = random_pairs(rng, 4)
    sets = [FusionSettings("max")] * 4
    res = run_fusion(irs, viss, sets, lead=0)
    assert_stream(res, fuse_sequence(irs, viss, sets), stalls=("none",) * 3)
    cyc = res.cycles[OUT]
    assert all(cyc[k + 1][0] == cyc[k][1] + 1 for k in range(len(cyc) - 1)), "gap between frames"


def test_statistics_need_the_minimum_blanking():
    """Back to back, a frame's statistics are ready one frame late (flag 1); with MIN_BLANK
    clocks of blanking, every frame uses its predecessor's."""
    rng = np.random.default_rng(8)
    irs, viss = random_pairs(rng, 4)
    sets = [FusionSettings("inlay", weight=200, k4=2)] * 4
    late = run_fusion(irs, viss, sets, lead=0)
    assert_stream(late, fuse_sequence(irs, viss, sets, stats_from=[None, None, 0, 1]))
    assert flags(late) & 0b010
    ok = run_fusion(irs, viss, sets, lead=MIN_BLANK - 1)
    assert_stream(ok, fuse_sequence(irs, viss, sets))
    assert flags(ok) == 0
    # One clock less and the statistics miss each next frame: the bound is exact.
    short = run_fusion(irs, viss, sets, lead=MIN_BLANK - 2)
    assert_stream(short, fuse_sequence(irs, viss, sets, stats_from=[None, None, 0, 1]))
    assert flags(short) & 0b010


def test_settings_change_while_output_blocked():
    """Back to back with the output stalling: each frame's settings are written while the core
    holds its input back, and scrambled right after the SOF handshake."""
    rng = np.random.default_rng(9)
    irs, viss = random_pairs(rng, 4)
    sets = every_mode(rng, 4)
    res = run_fusion(irs, viss, sets, lead=0, stalls=("random", "random", "random"))
    assert_stream(res, fuse_sequence(irs, viss, sets, stats_from=[None, None, 0, 1]))


@pytest.mark.parametrize("size", [(1, 1), (2, 1), (1, 2), (3, 2)], ids=lambda s: f"{s[1]}x{s[0]}")
def test_tiny_frames_get_their_own_settings(size):
    h, w = size
    rng = np.random.default_rng(10 + h * 7 + w)
    irs = [rng.integers(0, 256, (h, w), dtype=np.uint8) for _ in range(6)]
    viss = [rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for _ in range(6)]
    # Modes without statistics: the inlay threshold of tiny back-to-back frames depends on
    # the engine's timing, which the blanking test covers.
    modes = ["ycbcr", "max", "hsv", "max", "ycbcr", "hsv"]
    sets = [FusionSettings(m, weight=int(rng.integers(0, 257))) for m in modes]
    res = run_fusion(irs, viss, sets, lead=0)
    assert_stream(res, fuse_sequence(irs, viss, sets))
    assert flags(res) & 0b001 == 0


def test_streams_out_of_step_resynchronise():
    """The visible frame loses its last 5 beats: the core pairs what it can, drops the IR
    beats left over when the visible stream reaches its next start of frame, flags it, and the
    next frame is exact (frame 1 of the streams, here the first regular frame)."""
    rng = np.random.default_rng(11)
    irs, viss = random_pairs(rng, 2)
    n = H * W
    ir0 = irs[0].ravel().astype(np.int64)
    vis0 = pack_rgb(viss[0]).ravel()
    framing = [(int(i == 0), int(i % W == W - 1)) for i in range(n)]
    raw_ir = [(int(ir0[i]), *framing[i]) for i in range(n)]
    raw_vis = [(int(vis0[i]), *framing[i]) for i in range(n - 5)]
    s0 = FusionSettings("ycbcr", weight=90)
    sets = [FusionSettings("max")]
    res = run_fusion([irs[1]], [viss[1]], sets, lead=0, raw_ir=raw_ir, raw_vis=raw_vis,
                     raw_settings=s0, raw_expect=n - 5)
    want0 = pack_rgb(fuse_sequence([irs[0]], [viss[0]], [s0])[0]).ravel()[: n - 5]
    raw = res.frames[OUT][0]  # (data, tuser, tlast) per beat
    assert mismatch(raw[:, 0], want0) is None
    assert raw[0, 1] == 1 and raw[1:, 1].sum() == 0
    assert_stream(res, [None] + fuse_sequence([irs[1]], [viss[1]], sets))
    assert flags(res) & 0b001, "out-of-step streams not flagged"


def test_short_frame_drops_its_statistics():
    """A frame that ends (next SOF) before cfg_height lines raises flag 2 and leaves no
    statistics: the following inlay frame inlays nothing."""
    rng = np.random.default_rng(12)
    irs, viss = random_pairs(rng, 2)
    n = H * W
    ir0 = irs[0].ravel().astype(np.int64)
    vis0 = pack_rgb(viss[0]).ravel()
    beats = n - W  # one line short of cfg_height
    framing = [(int(i == 0), int(i % W == W - 1)) for i in range(beats)]
    s = FusionSettings("inlay", weight=256, k4=0)
    res = run_fusion([irs[1]], [viss[1]], [s], lead=MIN_BLANK,
                     raw_ir=[(int(ir0[i]), *framing[i]) for i in range(beats)],
                     raw_vis=[(int(vis0[i]), *framing[i]) for i in range(beats)],
                     raw_settings=s, raw_height=H, raw_expect=beats)
    raw = res.frames[OUT][0]
    assert mismatch(raw[:, 0], pack_rgb(viss[0]).ravel()[:beats]) is None  # no stats yet
    assert_stream(res, [None, viss[1]])  # no statistics: the visible frame unchanged
    assert flags(res) & 0b100


# --------------------------------------------------------------------------- real pairs

BIG = {"max_w": 1024, "max_h": 768}


def _real_sequence(shared_data, names):
    from tarmac.commands.fuse import load_pair

    irs, viss = [], []
    for name in names:
        ir, vis = load_pair(shared_data(f"ir_vis_roadscene/ir/{name}.jpg"),
                            shared_data(f"ir_vis_roadscene/vis/{name}.jpg"))
        irs.append(ir[:240, :320])
        viss.append(vis[:240, :320])
    return irs, viss


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "random", "random")],
                         ids=["none", "random"])
def test_real_roadscene_sequence(shared_data, stalls):
    """Three RoadScene night pairs (320x240 crops) as a sequence, every mode in turn."""
    irs, viss = _real_sequence(shared_data, ["FLIR_08865", "FLIR_00006", "FLIR_09437"])
    sets = [FusionSettings("inlay"), FusionSettings("hsv"), FusionSettings("max")]
    res = run_fusion(irs, viss, sets, stalls=stalls, seed=3, **BIG)
    assert_stream(res, fuse_sequence(irs, viss, sets), stalls=stalls)


@pytest.mark.slow
@pytest.mark.parametrize("mode", list(MODES))
def test_real_tno_full_size(shared_data, mode):
    from tarmac.commands.fuse import load_pair

    ir, vis = load_pair(shared_data("ir_vis_tno/ir/01.png"), shared_data("ir_vis_tno/vis/01.png"))
    sets = [FusionSettings(mode)] * 2
    res = run_fusion([ir, ir], [vis, vis], sets, stalls=("random", "random", "random"), **BIG)
    assert_stream(res, fuse_sequence([ir, ir], [vis, vis], sets))
    assert ir_stats(ir).sigma16 > 0


def test_statistics_at_the_extremes():
    """Deviation 0 (flat frames at 0 and 255) and the largest an 8-bit frame has (half 0, half
    255: sigma 127.5, sigma16 2040): the engine's widths hold both ends."""
    rng = np.random.default_rng(13)
    half = np.zeros((H, W), np.uint8)
    half[:, W // 2:] = 255
    irs = [np.zeros((H, W), np.uint8), np.full((H, W), 255, np.uint8), half, half,
           rng.integers(0, 256, (H, W), dtype=np.uint8)]
    viss = [rng.integers(0, 256, (H, W, 3), dtype=np.uint8) for _ in irs]
    assert ir_stats(half).sigma16 == 2040
    sets = [FusionSettings("inlay", weight=256, k4=k) for k in (0, 3, 0, 15, 1)]
    res = run_fusion(irs, viss, sets)
    assert_stream(res, fuse_sequence(irs, viss, sets))


def test_stage_entry_point_rtl_equals_model():
    """tarmac.stages.run("fusion", ..., backend="rtl") (what tarmac fuse --backend rtl runs)."""
    from tarmac import stages

    rng = np.random.default_rng(14)
    irs, viss = random_pairs(rng, 2, h=8, w=10)
    settings = {"mode": "inlay", "weight": 180, "k4": 3}
    rtl, info = stages.run("fusion", {"irs": irs, "viss": viss}, settings, backend="rtl")
    model, _ = stages.run("fusion", {"irs": irs, "viss": viss}, settings, backend="model")
    assert all(np.array_equal(a, b) for a, b in zip(rtl, model)) and info["status"] == 0

"""RTL of ``tarmac_active_search`` against ``tarmac.models.active_search``, bit for bit.

Through the declarative testbench (``VideoTB``): EuRoC frames (crops) on the video input,
random request sets (16 per frame, overlapping rectangles, SAD and ZNCC, signatures cut from
the frame near their rectangle, from elsewhere, and flat) on the request input, result packets
compared word for word with the model; stalls none / periodic / random on all three ports.
The video input takes 1.00 pixel per clock: ``s_axis_tready`` never falls inside a frame.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import active_search as am
from tarmac.sim.active_search_rtl import active_search_tb, search_rtl

pytestmark = pytest.mark.rtl

CONFIGS = {"p11": dict(pw=11, ph=11, cap=512, pos=64),
           "p16x8": dict(pw=16, ph=8, cap=512, pos=64)}
EUROC = "vo_euroc_v1_01_static/mav0/cam0/data"


def euroc_frames(shared_data, n, h, w, seed):
    files = sorted(shared_data(EUROC).glob("*.png"))
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        img = cv2.imread(str(files[k % len(files)]), cv2.IMREAD_GRAYSCALE)
        y, x = rng.integers(0, img.shape[0] - h), rng.integers(0, img.shape[1] - w)
        out.append(np.ascontiguousarray(img[y:y + h, x:x + w]))
    return out


def random_requests(rng, frame, cfg, n=16, max_side=6):
    """n requests inside the frame; some share a centre (overlap), signatures from the frame
    near the rectangle (a true match), from anywhere, or flat; random SAD/ZNCC."""
    pw, ph = cfg["pw"], cfg["ph"]
    h, w = frame.shape
    reqs = []
    hot = None
    while len(reqs) < n:
        nx, ny = (int(v) for v in rng.integers(1, max_side + 1, 2))
        if (nx + pw - 1) * (ny + ph - 1) > cfg["cap"] or nx * ny > cfg["pos"]:
            continue
        if hot is not None and rng.random() < 0.4:        # overlap an earlier rectangle
            x0 = int(np.clip(hot[0] + rng.integers(-3, 4), 0, w - nx - pw + 1))
            y0 = int(np.clip(hot[1] + rng.integers(-3, 4), 0, h - ny - ph + 1))
        else:
            x0 = int(rng.integers(0, w - nx - pw + 2))
            y0 = int(rng.integers(0, h - ny - ph + 2))
            hot = (x0, y0)
        kind = rng.random()
        if kind < 0.6:                                    # the frame near the rectangle
            sx = int(np.clip(x0 + rng.integers(0, nx), 0, w - pw))
            sy = int(np.clip(y0 + rng.integers(0, ny), 0, h - ph))
            sig = frame[sy:sy + ph, sx:sx + pw].copy()
            if rng.random() < 0.3:                        # gain / offset change
                sig = np.clip(sig.astype(np.int32) * 3 // 4 + 20, 0, 255).astype(np.uint8)
        elif kind < 0.9:
            sig = rng.integers(0, 256, (ph, pw), dtype=np.uint8)
        else:
            sig = np.full((ph, pw), int(rng.integers(0, 256)), np.uint8)
        r = am.Request(int(rng.integers(0, 3)), x0, y0, nx, ny, sig)   # SAD, ZNCC, BRIEF
        am.check_request(r, frame.shape, pw, ph, cfg["cap"], cfg["pos"])
        reqs.append(r)
    return reqs


def run_search(config, frames, sets, stalls, seed=1, first_blank=4000, blank=0, watch=()):
    tb, want = active_search_tb(config, frames, sets, first_blank=first_blank, blank=blank,
                                watch=watch)
    res = tb.run(stalls, seed=seed, timeout_cycles=2_000_000)
    return res, want, CONFIGS[config]


def assert_results(res, want):
    assert not res.errors, res.errors
    for k, (got, exp) in enumerate(zip(res.frames["m_axis"], want)):
        if not np.array_equal(got, exp):
            bad = np.nonzero((got != exp).any(axis=1))[0][0]
            r = bad // am.RESULT_WORDS
            g = am.parse_result(got[r * 8:(r + 1) * 8, 0])
            e = am.parse_result(exp[r * 8:(r + 1) * 8, 0])
            raise AssertionError(f"frame {k} request {r}: got {g}, expected {e}")


def tready_low_inside_frames(res, sizes):
    """Clocks at which s_axis_tready fell between a frame's SOF and its last pixel."""
    ch = res.watch["s_axis_tready"]
    falls = ch[(ch[:, 1] == 0), 0]
    bad = []
    for sof, (h, w) in zip(res.sof_cycles["s_axis"], sizes):
        bad += [int(c) for c in falls if sof < c < sof + h * w]
    return bad


KINDS = ["none", "periodic", "random"]


@pytest.mark.parametrize("kind", KINDS)
def test_euroc_random_requests(shared_data, kind):
    """16 requests a frame on three EuRoC crops, 11x11 patches, every port under ``kind``."""
    rng = np.random.default_rng(KINDS.index(kind) + 10)
    frames = euroc_frames(shared_data, 3, 48, 64, seed=KINDS.index(kind))
    sets = [random_requests(rng, f, CONFIGS["p11"]) for f in frames]
    res, want, _ = run_search("p11", frames, sets, (kind, kind, kind), seed=3,
                              watch=["s_axis_tready"])
    assert_results(res, want)
    assert res.final["status_err"] == 0
    if kind == "none":   # 1.00 pixel per clock: never held inside a frame
        assert tready_low_inside_frames(res, [f.shape for f in frames]) == []


@pytest.mark.slow
def test_thesis_patch_16x8(shared_data):
    rng = np.random.default_rng(20)
    frames = euroc_frames(shared_data, 2, 40, 72, seed=7)
    sets = [random_requests(rng, f, CONFIGS["p16x8"]) for f in frames]
    res, want, _ = run_search("p16x8", frames, sets, ("random", "random", "random"), seed=5)
    assert_results(res, want)


def test_frames_back_to_back_and_empty_set(shared_data):
    """No blanking: the next SOF waits for the engine (the only place the video is held);
    a frame without a set gives no results; ties on a flat frame pick the first position."""
    rng = np.random.default_rng(30)
    frames = euroc_frames(shared_data, 2, 48, 64, seed=9)
    flat = np.full((48, 64), 77, np.uint8)
    cfg = CONFIGS["p11"]
    sets = [random_requests(rng, frames[0], cfg, n=5), random_requests(rng, flat, cfg, n=4),
            random_requests(rng, frames[1], cfg, n=16)]
    res, want, _ = run_search("p11", [frames[0], flat, frames[1]], sets,
                              ("none", "none", "none"), seed=2, blank=0)
    assert_results(res, want)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_euroc_large_frames_slow(shared_data, kind):
    """Bigger crops and rectangles up to the test build's limits (64 positions)."""
    rng = np.random.default_rng(KINDS.index(kind) + 40)
    frames = euroc_frames(shared_data, 4, 120, 160, seed=KINDS.index(kind) + 40)
    sets = [random_requests(rng, f, CONFIGS["p11"], max_side=8) for f in frames]
    res, want, _ = run_search("p11", frames, sets, (kind, kind, kind), seed=4)
    assert_results(res, want)


def test_model_packets_round_trip():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (30, 40), dtype=np.uint8)
    req = am.Request(am.ZNCC, 3, 4, 7, 5, img[6:17, 5:16].copy())
    r = am.search(img, req, 3)
    assert (r.x, r.y, r.score) == (5, 6, am.ONE)
    assert am.parse_result(am.result_words(r)) == r
    words = am.request_words(req, last=True)
    assert len(words) == 3 + 31 and words[0] >> 31 == 1


def test_search_rtl_backend(shared_data):
    """The RTL backend returns the model's Result objects."""
    rng = np.random.default_rng(50)
    frames = euroc_frames(shared_data, 1, 48, 64, seed=50)
    sets = [random_requests(rng, frames[0], CONFIGS["p11"], n=3)]
    assert search_rtl(frames, sets) == [am.search_frame(frames[0], sets[0])]


def test_malformed_and_excess_requests(shared_data):
    """A request packet cut short and a 17th request are dropped (sticky flag); the others
    keep their order and are exact; the next frame's set is unaffected."""
    from tarmac.sim.video_tb import In, Out, VideoTB
    rng = np.random.default_rng(60)
    frames = euroc_frames(shared_data, 2, 48, 64, seed=60)
    cfg = CONFIGS["p11"]
    reqs = random_requests(rng, frames[0], cfg, n=18)
    w0, w1 = am.request_words(reqs[0], False), am.request_words(reqs[1], False)[:-1]
    beats = [(w, 0, int(k == len(w0) - 1)) for k, w in enumerate(w0)]
    beats += [(w, 0, int(k == len(w1) - 1)) for k, w in enumerate(w1)]  # one word short
    good = [reqs[0]] + reqs[2:18]                      # 17 intact requests: 16 fit
    beats += am.request_beats(reqs[2:18])
    sets1 = random_requests(rng, frames[1], cfg, n=4)
    tb = VideoTB("active_search", "p11", inputs=[In("s_axis"), In("s_req", bits=32, video=False)],
                 outputs=[Out("m_axis", bits=32)], status=["status_err"], clear="err_clear",
                 status_after="last")
    tb.beats(beats, port="s_req")
    tb.frame(frames[0], port="s_axis", blank=4000)
    tb.expect_beats(8 * 16, port="m_axis")
    tb.beats(am.request_beats(sets1), port="s_req")
    tb.frame(frames[1], port="s_axis")
    tb.expect_beats(8 * 4, port="m_axis")
    res = tb.run(("random", "none", "random"), seed=6, timeout_cycles=2_000_000)
    want = [am.search_frame(frames[0], good[:16]), am.search_frame(frames[1], sets1)]
    got = [[am.parse_result(f[i:i + 8, 0]) for i in range(0, len(f), 8)] for f in res.frames["m_axis"]]
    assert not res.errors, res.errors
    assert got == want
    assert res.status["status_err"][-1] == 1


def test_engine_clocks_per_request(shared_data):
    """The engine's clocks per request once its capture is complete, measured between the
    last words of consecutive result packets (no stalls), equal ``engine_cycles`` in every
    mode; BRIEF requests with a host descriptor that is not a window's (random bits)."""
    rng = np.random.default_rng(70)
    frame = euroc_frames(shared_data, 1, 48, 64, seed=70)[0]
    nb = am.brief_bits(11, 11)
    reqs = []
    for k, (mode, nx, ny) in enumerate([(am.SAD, 3, 2), (am.SAD, 2, 3), (am.ZNCC, 3, 2),
                                        (am.BRIEF, 3, 2), (am.BRIEF, 2, 1), (am.ZNCC, 1, 1),
                                        (am.SAD, 1, 1), (am.BRIEF, 4, 2)]):
        x0 = 4 * k
        desc = rng.random(nb) < 0.5 if k == 7 else None
        reqs.append(am.Request(mode, x0, 0, nx, ny, frame[1:12, x0 + 1:x0 + 12].copy(), desc))
    res, want, _ = run_search("p11", [frame], [reqs], ("none", "none", "none"), seed=1,
                              watch=["m_axis_tlast"])
    assert_results(res, want)
    ch = res.watch["m_axis_tlast"]
    ends = ch[ch[:, 1] == 1, 0]
    assert len(ends) == len(reqs)
    got = np.diff(ends).tolist()
    assert got == [am.engine_cycles(r) for r in reqs[1:]]


@pytest.mark.slow
@pytest.mark.formal
def test_bound_checker_rejects_a_result_word_moving_while_stalled(shared_data, tmp_path):
    """The formal checker is in every simulation of the core: a copy of the RTL whose result
    word advances while m_axis is stalled stops the run with the checker's stable_out."""
    from tarmac.sim.runner import SimulationFailed
    from tarmac.syn.cores import core_sources
    from tarmac.sim.video_tb import In, Out, VideoTB

    srcs = core_sources("active_search")
    top = next(p for p in srcs if p.name == "tarmac_active_search.sv")
    good = "        E_OUT: if (m_axis_tready) begin"
    assert top.read_text().count(good) == 1
    bad = tmp_path / top.name
    bad.write_text(top.read_text().replace(good, "        E_OUT: begin"))
    rng = np.random.default_rng(80)
    frame = euroc_frames(shared_data, 1, 48, 64, seed=80)[0]
    reqs = random_requests(rng, frame, CONFIGS["p11"], n=2)
    tb = VideoTB("active_search", "p11", inputs=[In("s_axis"), In("s_req", bits=32, video=False)],
                 outputs=[Out("m_axis", bits=32)], sources=[p if p != top else bad for p in srcs])
    tb.beats(am.request_beats(reqs), port="s_req")
    tb.frame(frame, port="s_axis", blank=4000)
    tb.expect_beats(8 * len(reqs), port="m_axis")
    with pytest.raises(SimulationFailed, match="stable_out"):
        tb.run(("none", "none", "random"), seed=3, timeout_cycles=2_000_000)

"""RTL of ``tarmac_remap`` against the golden model ``tarmac.models.remap.remap_model``.

Every output frame is compared whole, bit for bit; the stream monitors on the three ports
must stay silent; each test runs under none/periodic/random stalls on the pixel input, the
coefficient input and the output. Builds are cached per parameter set, and only four are
used: small mono/RGB (48x32, N_LINES 16: every case in a few thousand clocks) and large
mono/RGB (N_LINES 256) for the real images.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.calib.camfile import load_calibration
from tarmac.models.remap import FILL_WORD, encode_maps, pack_words, reach, remap_model
from tarmac.sim.check import SMOKE3, STALLS3, assert_stream, frames_to_beats, mismatch, stall_id
from tarmac.sim.remap_rtl import parameters, remap_tb, run_remap_rtl, run_tb, settings, to_words
from tarmac.syn.cores import get_core

CORE = get_core("remap")

pytestmark = pytest.mark.rtl

W, H, NL = 48, 32, 16
# The builds are the test configurations of rtl/remap/tarmac_remap.core.
SMALL = {1: CORE.test_params("small_mono"), 3: CORE.test_params("small_rgb")}
BIG_MONO = CORE.test_params("big_mono")
BIG_RGB = CORE.test_params("big_rgb")
ALL_STALLS = STALLS3


# --------------------------------------------------------------------------- helpers


def add(tb, img, tab=None, fill=0):
    """Queue a pixel frame with its settings, its table (if any) and its output frame."""
    h, w = img.shape[:2]
    tb.frame(img, settings(w, h, fill, 3 if img.ndim == 3 else 1))
    if tab is not None:
        tb.frame(tab, port="s_coef")
    return tb.expect(h, w)


def random_image(rng, channels: int, h: int = H, w: int = W) -> np.ndarray:
    shape = (h, w) if channels == 1 else (h, w, 3)
    return rng.integers(0, 256, shape, dtype=np.uint8)


def random_table(rng, h: int, w: int, n_lines: int, *, beyond_reach: bool) -> np.ndarray:
    """Words of every kind: in reach, borders, out of frame, fill words, (beyond reach)."""
    up, down = reach(n_lines)
    y = np.arange(h)[:, None] + np.zeros((1, w), dtype=np.int64)
    x0 = rng.integers(0, w, (h, w))
    dy = rng.integers(-up, down + 1, (h, w))
    fx = rng.integers(0, 64, (h, w))
    fy = rng.integers(0, 64, (h, w))
    kind = rng.random((h, w))
    # right border column, bottom border row (when in reach), corner
    x0 = np.where(kind < 0.08, w - 1, x0)
    last_dy = np.clip(h - 1 - y, -up, down)
    dy = np.where((kind >= 0.08) & (kind < 0.16), last_dy, dy)
    corner = (kind >= 0.16) & (kind < 0.19)
    x0, dy = np.where(corner, w - 1, x0), np.where(corner, last_dy, dy)
    # outside the frame: columns beyond W, rows above 0 / below H-1
    x0 = np.where((kind >= 0.19) & (kind < 0.23), rng.integers(w, 2048, (h, w)), x0)
    dy = np.where((kind >= 0.23) & (kind < 0.27), -y - rng.integers(1, 4, (h, w)), dy)
    dy = np.where((kind >= 0.27) & (kind < 0.31), h - y + rng.integers(0, 3, (h, w)), dy)
    # Without beyond_reach, rows outside the frame are only those within the reach.
    dy = np.clip(dy, -256, 255) if beyond_reach else np.clip(dy, -up, down)
    table = pack_words(x0, dy, fx, fy)
    table = np.where((kind >= 0.31) & (kind < 0.35), np.uint32(FILL_WORD), table)
    if beyond_reach:
        far = np.where(rng.random((h, w)) < 0.5, rng.integers(down + 1, 256, (h, w)),
                       rng.integers(-256, -up, (h, w)))
        sel = (kind >= 0.35) & (kind < 0.38)
        table = np.where(sel, pack_words(x0, np.where(sel, far, 0), fx, fy), table)
    return table.astype(np.uint32)


def model(frame, table, n_lines, fill):
    return remap_model(frame, table, n_lines=n_lines, fill=fill, return_flags=True)


# --------------------------------------------------------------------------- random frames


@pytest.mark.parametrize("channels", [1, 3], ids=["mono8", "rgb888"])
def test_random_frames(channels, stalls3):
    """Two frames back to back, random pixels, tables of every word kind, every stall mix."""
    stalls = stalls3
    idx = ALL_STALLS.index(stalls)
    rng = np.random.default_rng(1000 * channels + idx)
    script = remap_tb(SMALL[channels])
    expected, reach_flag = [], False
    fills = [0, 200] if channels == 1 else [(10, 20, 30), 255]
    for k in range(2):
        img = random_image(rng, channels)
        tab = random_table(rng, H, W, NL, beyond_reach=(idx + k) % 2 == 0)
        out, flags = model(img, tab, NL, fills[k])
        expected.append(out)
        reach_flag |= flags["reach_error"]
        add(script, img, tab, fills[k])
    res = run_tb(script, SMALL[channels], stalls=stalls, seed=idx)
    assert_stream(res, expected)
    # status_err: only the reach flag (bit 3) may be set, and only if the model says so.
    seen = int(np.bitwise_or.reduce(res.status["status_err"])) | res.final["status_err"]
    assert seen == (8 if reach_flag else 0), f"status_err {seen:#x}, model reach {reach_flag}"


# --------------------------------------------------------------------------- real images


def _undistort_table(shared_data):
    img = cv2.imread(str(shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")),
                     cv2.IMREAD_GRAYSCALE)
    cal = load_calibration(shared_data("calib_chessboard_opencv_stereo/published/left_intrinsics.yml"))
    h, w = img.shape
    mx, my = cv2.initUndistortRectifyMap(cal.camera_matrix, cal.dist_coeffs, None,
                                         cal.camera_matrix, (w, h), cv2.CV_32FC1)
    table, stats = encode_maps(mx, my, n_lines=256)
    assert stats["beyond_reach"] == 0
    return img, table, 0


def _sinus_table(shared_data):
    # Thesis Fig. 5.4: a sinusoidal test warp (amplitude 6 px, period 96 px on each axis).
    img = cv2.imread(str(shared_data("fisheye_ocamcalib/test_fisheye.jpg")), cv2.IMREAD_GRAYSCALE)
    h, w = img.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    mx = xx + 6.0 * np.sin(2 * np.pi * yy / 96.0)
    my = yy + 6.0 * np.sin(2 * np.pi * xx / 96.0)
    table, stats = encode_maps(mx, my, n_lines=256)
    assert stats["beyond_reach"] == 0
    return img, table, 128


def _rotation_table(shared_data):
    bgr = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_COLOR)
    img = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    h, w = img.shape[:2]
    a = np.deg2rad(5.0)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    cx, cy = (w - 1) / 2, (h - 1) / 2
    mx = cx + np.cos(a) * (xx - cx) - np.sin(a) * (yy - cy)
    my = cy + np.sin(a) * (xx - cx) + np.cos(a) * (yy - cy)
    table, stats = encode_maps(mx, my, n_lines=256)
    assert stats["beyond_reach"] == 0 and stats["outside"] > 0
    return img, table, (255, 0, 255)


REAL = {
    "left01_undistort": (_undistort_table, BIG_MONO),
    "fisheye_sinus": (_sinus_table, BIG_MONO),
    "graf_rgb_rotate": (_rotation_table, BIG_RGB),
}


def _run_real(shared_data, name, stalls):
    make, params = REAL[name]
    img, table, fill = make(shared_data)
    h, w = img.shape[:2]
    want, flags = model(img, table, params["N_LINES"], fill)
    channels = 3 if img.ndim == 3 else 1
    res = run_tb(add(remap_tb(params), img, table, fill), params, stalls=stalls, seed=7)
    # Without stalls: 1 clock per output pixel within the frame (these tables never wait
    # for a column).
    assert_stream(res, [want], stalls=stalls)
    assert int(res.status["status_err"][0]) == 0 and not flags["reach_error"]


# One real image per build in the default run (the big mono build under random stalls, with the
# 640x480 image as a run-time size; the RGB build without stalls, which also checks 1.00 px/clk);
# every other image x stall mix is slow.
DEFAULT_REAL = [("left01_undistort", SMOKE3[1]), ("graf_rgb_rotate", SMOKE3[0])]
SLOW_REAL = [(n, s) for n in REAL for s in ALL_STALLS if (n, s) not in DEFAULT_REAL]


def _real_id(case):
    return f"{case[0]}-{stall_id(case[1])}"


@pytest.mark.parametrize("case", DEFAULT_REAL, ids=_real_id)
def test_real_image(shared_data, case):
    _run_real(shared_data, *case)


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW_REAL, ids=_real_id)
def test_real_image_all_stalls(shared_data, case):
    _run_real(shared_data, *case)


def test_run_remap_rtl_api():
    """The CLI entry point: one frame (odd width), MAX_W rounding, clear size errors."""
    rng = np.random.default_rng(5)
    img = random_image(rng, 1, 20, 31)
    tab = random_table(rng, 20, 31, NL, beyond_reach=False)
    # MAX_W/MAX_H given so that the small build is reused; their defaults are checked below.
    out, info = run_remap_rtl(img, tab, n_lines=NL, max_w=W, max_h=H, fill=9)
    want = remap_model(img, tab, n_lines=NL, fill=9)
    assert mismatch(out, want, "run_remap_rtl") is None
    assert info["parameters"] == SMALL[1] and info["status_err"] == 0
    assert parameters(1, 31, 20, NL) == {"DATA_W": 8, "MAX_W": 32, "MAX_H": 20, "N_LINES": NL}
    from tarmac.errors import TarmacError  # noqa: PLC0415

    with pytest.raises(TarmacError, match="table must have the image's size"):
        run_remap_rtl(img, tab[:, :30], n_lines=NL)
    with pytest.raises(TarmacError, match="uint32"):
        run_remap_rtl(img, tab.astype(np.int64), n_lines=NL)


# --------------------------------------------------------------------------- throughput


def _smooth_table(h, w, n_lines, phase):
    """A warp that uses the full reach down and up (dy from -REACH_UP to +REACH_DOWN)."""
    up, down = reach(n_lines)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    amp = (up + down) / 2 - 0.5
    my = yy + (down - up) / 2 + amp * np.sin(2 * np.pi * (xx / w + phase))
    mx = xx + 1.5 * np.cos(2 * np.pi * yy / h)
    table, _ = encode_maps(np.clip(mx, 0, w - 1), np.clip(my, 0, h - 1), n_lines=n_lines)
    return table


def test_throughput_back_to_back():
    """No stalls: exactly one clock per output pixel within each frame; report back to back."""
    rng = np.random.default_rng(3)
    script, expected = remap_tb(SMALL[1]), []
    n = 3
    for k in range(n):
        img = random_image(rng, 1)
        tab = _smooth_table(H, W, NL, k / n)
        expected.append(remap_model(img, tab, n_lines=NL))
        add(script, img, tab)
    res = run_tb(script, SMALL[1])
    assert_stream(res, expected, stalls=("none", "none", "none"))  # W*H clocks per frame
    cyc = res.cycles["m_axis"]
    per_frame = [int(b - a + 1) for a, b in cyc]
    total = int(cyc[-1][1] - cyc[0][0] + 1)
    ratio = total / (n * W * H)
    print(f"\nremap throughput {W}x{H}, N_LINES {NL}: {per_frame} clocks per frame, "
          f"{n} frames back to back {total} clocks = {ratio:.4f} clocks/pixel")
    assert ratio < 1.0 + 8 * W / (n * W * H) + 0.05  # a few lines of refill per frame at most


# --------------------------------------------------------------------------- malformed input


def _good(rng):
    img = random_image(rng, 1)
    tab = random_table(rng, H, W, NL, beyond_reach=False)
    return img, tab, remap_model(img, tab, n_lines=NL)


def _beats(words: np.ndarray):
    return frames_to_beats(words).tolist()


MALFORMED = ["short_line", "missing_tlast", "missing_sof", "sof_mid_frame"]


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "random", "random")],
                         ids=["none", "random"])
@pytest.mark.parametrize("case", MALFORMED)
def test_malformed(case, stalls):
    """A bad frame then a good one: no hang, good frame exact, right flag set and cleared."""
    rng = np.random.default_rng(MALFORMED.index(case))
    bad_img, bad_tab, _ = _good(rng)
    img, tab, want = _good(rng)
    beats = _beats(to_words(bad_img))
    script = remap_tb(SMALL[1])
    if case == "short_line":
        row = 5 * W
        del beats[row + 30:row + W]  # row 5 ends after 30 pixels
        beats[row + 29][2] = 1
        bit, bad_output = 1, True
    elif case == "missing_tlast":
        row = 7 * W
        beats[row + W - 1][2] = 0  # no tlast at column W-1: 5 extra pixels, then tlast
        extra = [[int(v), 0, 0] for v in rng.integers(0, 256, 5)]
        extra[-1][2] = 1
        beats[row + W:row + W] = extra
        bit, bad_output = 1, True
    elif case == "missing_sof":
        beats[0][1] = 0  # the whole frame is dropped: no output for it
        bit, bad_output = 2, False
    else:
        del beats[10 * W:]  # 10 rows, then the next frame's SOF
        bit, bad_output = 2, True
    script.beats(beats, settings(W, H, 0, 1))
    if bad_output:
        script.frame(bad_tab, port="s_coef").expect(H, W)
    add(script, img, tab)
    res = run_tb(script, SMALL[1], stalls=stalls, seed=11)
    good = len(res.frames["m_axis"]) - 1
    assert_stream(res, ([None] if bad_output else []) + [want])
    status = res.status["status_err"].tolist()
    cleared = res.status_cleared["status_err"].tolist()
    # The flag is raised before the first frame out is complete (the bad input precedes it).
    assert status[0] == bit, f"status_err after frame 0: {status[0]:#x}, want {bit:#x}"
    assert cleared[0] == 0, f"err_clear left {cleared[0]:#x}"
    assert status[good] == (bit if good == 0 else 0)
    assert res.final["status_err"] == 0


def test_coefficient_tuser_misplaced():
    """Coefficient frame too long (stray words dropped) and too short (rest filled)."""
    rng = np.random.default_rng(21)
    imgs = [random_image(rng, 1) for _ in range(3)]
    tabs = [random_table(rng, H, W, NL, beyond_reach=False) for _ in range(3)]
    want = [remap_model(i, t, n_lines=NL, fill=50) for i, t in zip(imgs, tabs)]
    long_tab = np.concatenate([tabs[0].ravel(), tabs[0].ravel()[:7]])  # 7 stray words after
    short_tab = tabs[1].ravel()[:-10]  # 10 words short: frame 1 ends in fill
    script = remap_tb(SMALL[1])
    for i in imgs:
        add(script, i, fill=50)
    for t in (long_tab.reshape(1, -1), short_tab.reshape(1, -1), tabs[2]):
        script.frame(t, port="s_coef")
    res = run_tb(script, SMALL[1], stalls=("random", "random", "random"), seed=3)
    want[1] = want[1].copy()
    want[1].ravel()[-10:] = 50
    assert_stream(res, want)
    assert int(np.bitwise_or.reduce(res.status["status_err"])) == 4


# --------------------------------------------------------------------------- cfg changes


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "periodic", "random")],
                         ids=["none", "stalled"])
def test_size_change_between_frames(stalls):
    """Frames of different sizes (and fills) in one run; each sized by its own cfg."""
    rng = np.random.default_rng(8)
    script, expected = remap_tb(SMALL[1]), []
    for k, (h, w, fill) in enumerate([(32, 48, 0), (24, 40, 99), (9, 6, 7), (32, 48, 255)]):
        img = random_image(rng, 1, h, w)
        tab = random_table(rng, h, w, NL, beyond_reach=False)
        expected.append(remap_model(img, tab, n_lines=NL, fill=fill))
        add(script, img, tab, fill)
    res = run_tb(script, SMALL[1], stalls=stalls, seed=4)
    assert_stream(res, expected)
    assert int(np.bitwise_or.reduce(res.status["status_err"])) == 0


def test_issue7_settings_one_clock_before_sof():
    """Issue 7's probe: three 1x1 frames (fill 5) then a 2x1 frame (fill 6), identity tables,
    each frame's settings written one clock before its SOF is offered: five beats, each frame
    its own (the cfg capture at the input slice's output gave six and status_err 0x5)."""
    script, expected = remap_tb(SMALL[1], cfg_when="sof", cfg_lead=1), []
    for pix, fill in [([[10]], 5), ([[20]], 5), ([[30]], 5), ([[40, 50]], 6)]:
        img = np.array(pix, dtype=np.uint8)
        h, w = img.shape
        zero = np.zeros((h, w), dtype=np.int64)
        tab = pack_words(np.arange(w)[None].repeat(h, 0), zero, zero, zero).astype(np.uint32)
        expected.append(remap_model(img, tab, n_lines=NL, fill=fill))
        add(script, img, tab, fill)
    res = run_tb(script, SMALL[1])
    assert_stream(res, expected)
    assert res.status["status_err"].tolist() == [0, 0, 0, 0]

"""tarmac_sart_top == the model pipeline (tarmac.models.sart), bit for bit.

A quarter-size synthetic airport scene (256x192, tarmac.scene) streams through the whole top:
16-bit IR and RGB visible cameras, both remap tables from their own streams, every frame's
settings written through the AXI4-Lite port by the register layer (tarmac.sart.regs) while
the camera waits before that frame. Display and points packets are compared whole with the
model's, with no stall and with random stalls on all six external streams; long holds of
each output show that nothing deadlocks; the register block is read and written through
the AXI4-Lite port.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import harris as hm
from tarmac.models.remap import encode_maps, remap_model
from tarmac.models.sart import PARAMS, SartModel, SartSettings, decode_points
from tarmac.sart import regs
from tarmac.sart.regmap import REGISTERS
from tarmac.sim.axis import HOLD_CYCLES
from tarmac.sim.check import assert_stream
from tarmac.models import active_search as am
from tarmac.sart.detect import grey
from tarmac.sim.sart_rtl import CNT, FB, OBS, OUT, PREV, PTS, RES, queue_frames, sart_tb
from tarmac.sim.tb_axil import run_ops

#: Clocks before each IPM frame for its register writes (up to 46 of them: 36 warp coefficients).
IPM_LEAD = 320

SETTINGS = [SartSettings(mode="max"),
            SartSettings(mode="hsv", weight=160, fill_ir=17, fill_vis=0x102030, threshold=1000, sobel=40),
            SartSettings(mode="ycbcr", weight=200, clip=4096, smooth=2, sobel=0)]


@pytest.fixture(scope="module")
def scene():
    """Three frames of the night taxi scene at a quarter of the full sensor size, with the
    bird's-eye homography of its visible view and the ego motions between the frames."""
    from tarmac.geometry.registration import pad_to, registration_tables
    from tarmac.scene.generate import render_views, scene_cameras
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    cams = scene_cameras(0.25)
    reg = registration_tables(cams["ir"].calib, cams["ir"].T_vehicle_camera, cams["vis"].calib,
                              cams["vis"].T_vehicle_camera, n_lines=64)
    airport, weather = build_airport(3), get_weather("night")
    traj = taxi_trajectory(3, fps=30.0, seed=3, t0=20.0)
    irs, viss = [], []
    for i in range(3):
        im, _ = render_views(airport, cams, weather, traj.poses[i], frame=i, seed=3)
        irs.append(pad_to(im["ir"], reg.out_size))
        viss.append(pad_to(cv2.cvtColor(im["vis"], cv2.COLOR_BGR2RGB), reg.out_size))
    return irs, viss, reg.ir_table, reg.vis_table, _scene_ipm(reg, cams, traj)


def _scene_ipm(reg, cams, traj, n_lines: int = 128):
    """The grid of the quarter-size view: 4 .. 28 m ahead at 0.125 m (256 x 192), moved down
    in the warp's frame so that its 128-line cache reaches the source rows
    (``cache_row_offset``, as ``tarmac run`` places its view); per frame the grid motion
    ``A'^-1 M^-1 A'`` from the previous pose (``BevIpm.grid_motion`` on the shifted grid)."""
    from tarmac.geometry.homography import BirdsEye, cache_row_offset, planar_motion, relative_planar_motion

    w, h = reg.out_size
    r = 24.0 / h
    bev = BirdsEye((4.0, 28.0), (-w * r / 2, w * r / 2), r)
    H = bev.homography(reg.K_out, cams["vis"].T_vehicle_camera)
    H2, _, off, fits = cache_row_offset(H, (w, h), (w, h), n_lines)
    assert fits
    A = bev.A @ np.array([[1.0, 0, 0], [0, 1, -off], [0, 0, 1]])
    egos = [np.eye(3)] + [np.linalg.inv(A) @ np.linalg.inv(planar_motion(*relative_planar_motion(traj.poses[i - 1], traj.poses[i]))) @ A
                          for i in range(1, 3)]
    return _warp_regs(H2, w, h), [_warp_regs(m, w, h) for m in egos]


def _warp_regs(H, w: int, h: int) -> tuple:
    from tarmac.models.warp import quantize

    return tuple(quantize(np.asarray(H, np.float64), (w, h), (w, h)).registers())


def _ipm_sets(sets, w: int, h: int, seed: int = 0, **kw):
    """The settings with IPM on: a keystone bird's-eye homography within the small build's
    16-line caches, and per frame a small ego motion (rotation about the grid's centre and
    a shift of 1 .. 2 px), threshold, normalisation and fills varying."""
    import dataclasses

    rng = np.random.default_rng(seed)
    bev = _warp_regs([[1.0, 0.06, -1.5], [0.01, 0.93, 1.0], [0.0, 6e-4, 1.0]], w, h)
    out = []
    for k, s in enumerate(sets):
        a = np.deg2rad(rng.uniform(-1.5, 1.5))
        tx, ty = rng.uniform(-2, 2), rng.uniform(1, 2)
        c, sn, cx, cy = np.cos(a), np.sin(a), w / 2, h / 2
        ego = _warp_regs([[c, -sn, cx - c * cx + sn * cy + tx], [sn, c, cy - sn * cx - c * cy + ty], [0, 0, 1]], w, h)
        out.append(dataclasses.replace(s, ipm=True, bev=bev, ego=ego, ipm_thresh=[12, 30, 0, 20][k % 4],
                                       ipm_gain=[256, 240, 300, 256][k % 4], ipm_offset=[0, 5, -7, 0][k % 4],
                                       fill_bev=[0, 9][k % 2], fill_ego=[0, 9][k % 2], **kw))
    return out


def _small_frames(n: int, seed: int = 0, h: int = 48):
    """Random 64 x h frames with a gentle remap (the small build's 16-line reach)."""
    w = 64
    rng = np.random.default_rng(seed)
    mx, my = np.meshgrid(np.arange(w, dtype=np.float32) * 0.98 + 0.3,
                         np.arange(h, dtype=np.float32) * 0.97 + 0.5)
    t, _ = encode_maps(mx, my, n_lines=16)
    irs = [(rng.integers(0, 4000, (h, w)) + 3000 * k).astype(np.uint16) for k in range(n)]
    viss = [rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for _ in range(n)]
    return irs, viss, t


def _requests(rng, viss, table, sets, tb, n: int = 6, side: int = 8, rows: int | None = None):
    """One active search set per frame: ``n`` windows within the build's capture memory and
    position count, every mode, signatures cut near the window from the grey level of the
    remapped visible frame the search sees, inside the window (so the best position is the
    signature's own: SAD 0). ``side``: the largest window side in positions; ``rows``: the
    windows end above this row."""
    p = {**PARAMS, **{k: int(v) for k, v in tb.parameters.items()}}
    pw, ph, cap, pos = p["AS_PW"], p["AS_PH"], 1 << p["AS_CAP_AW"], 1 << p["AS_POS_AW"]
    out = []
    for vis, s in zip(viss, sets):
        g = grey(remap_model(vis, table, n_lines=p["N_LINES"], fill=[(s.fill_vis >> (8 * c)) & 0xFF for c in range(3)]))
        h, w = g.shape
        reqs = []
        for k in range(n):
            nx = int(rng.integers(1, side + 1))
            ny = int(rng.integers(1, side + 1))
            while nx * ny > pos or (nx + pw - 1) * (ny + ph - 1) > cap:
                nx, ny = max(1, nx - 1), max(1, ny - 1)
            x0 = int(rng.integers(0, w - (nx + pw - 1) + 1))
            y0 = int(rng.integers(0, (rows or h) - (ny + ph - 1) + 1))
            sx = x0 + int(rng.integers(0, nx))
            sy = y0 + int(rng.integers(0, ny))
            r = am.Request(k % 3, x0, y0, nx, ny, g[sy:sy + ph, sx:sx + pw].copy())
            am.check_request(r, g.shape, pw, ph, cap, pos)
            reqs.append(r)
        out.append(reqs)
    return out


def _check(res, frames, flags: int = 0):
    assert_stream(res, [f.points for f in frames], port=PTS)
    assert_stream(res, [f.contour for f in frames], port=CNT)
    if any(len(f.results) for f in frames):
        assert_stream(res, [f.results for f in frames], port=RES)
    if any(f.obs is not None for f in frames):
        assert_stream(res, [f.bev for f in frames if f.bev is not None], port=FB)
        assert_stream(res, [f.obs for f in frames if f.obs is not None], port=OBS)
    n = len(frames)
    for f in frames:
        flags |= f.status
    assert res.final["status_err"] == flags, f"status_err {res.final['status_err']:#06x}, expected {flags:#06x}"
    fr = regs.decode("FRAMES", res.final[regs.axil_name("FRAMES")])
    assert (fr["frames_in"], fr["frames_out"]) == (n, n)
    pts = regs.decode("POINTS", res.final[regs.axil_name("POINTS")])
    assert (pts["sent"], pts["dropped"]) == (n, 0)


@pytest.mark.slow  # about 2 minutes each on the shared machine (the default run has the small build)
@pytest.mark.parametrize("stalls", ["none", "random"])
def test_scene_matches_model(scene, stalls):
    """Three scene frames through the whole top, every chain: display, contours, points and
    descriptors, search results, and (IPM on) the bird's-eye grid of the visible view's ground
    and the obstacle map of each frame against the previous frame's grid warped by the
    trajectory's motion (frame 0 against a black grid)."""
    import dataclasses

    irs, viss, ir_t, vis_t, (bev, egos) = scene
    # 16 searches of up to 2x2 positions a frame in its top half: the engine (at most 16 x 1087
    # clocks) is done before the frame ends, so the display keeps 1 px/clk without stalls
    tb = sart_tb("qxga", lead=IPM_LEAD)
    model = SartModel(ir_t, vis_t, {k: int(v) for k, v in tb.parameters.items()})
    sets = [dataclasses.replace(s, ipm=True, bev=bev, ego=e, ipm_thresh=16 + 8 * k, ipm_gain=256 - 4 * k)
            for k, (s, e) in enumerate(zip(SETTINGS, egos))]
    frames = queue_frames(tb, model, irs, viss, sets, _requests(np.random.default_rng(4), viss, vis_t, SETTINGS, tb, 16, side=2, rows=96))
    res = tb.run(stalls, seed=5)
    assert_stream(res, [f.display for f in frames], port=OUT, stalls=[stalls] * 9)
    _check(res, frames)
    # the grid shows the ground (most of it is seen; its top rows, ground beyond 28 m, lie
    # beyond the 128-line cache: filled, STATUS.bev_err bit 3, as the model predicts), and
    # frame 1's motion-compensated difference marks almost nothing where frame 0's against
    # black marks the whole seen ground (frame 2's display changes its fusion mode: ycbcr)
    assert all(np.count_nonzero(f.bev) > 0.5 * f.bev.size for f in frames)
    assert all(f.status == 1 << 22 for f in frames)
    assert np.count_nonzero(frames[1].diff) < 0.05 * np.count_nonzero(frames[0].diff)
    # the checks see something: contours (binary at thresholds 96, 40; the magnitude at 0)
    assert all(np.count_nonzero(f.contour) > 100 for f in frames)
    assert set(np.unique(frames[0].contour)) == {0, 255} and len(np.unique(frames[2].contour)) > 10
    # valid points in every frame, and frame 1's threshold (1000) invalidates some tiles but not all
    brief = int(tb.parameters["BRIEF"])
    valid = [len(decode_points(f.points, brief)) for f in frames]
    tiles = (len(frames[0].points) - 1) // (1 + brief // 64)
    assert valid[0] == valid[2] == tiles and 0 < valid[1] < valid[0], valid
    # and descriptors: 18 of the 48 tile points of frame 0 lie far enough from the border
    assert sum(1 for q in decode_points(frames[0].points, brief) if q["descriptor"]) >= 10


# Each case costs about two minutes of cocotb (12 streams, the IPM chain on): the default run
# holds the display, the points packets and the obstacle map (the IPM chain's end, which
# also backs up the grid's fork); contours, search results and the grid port hold in `slow`.
@pytest.mark.parametrize("held", [OUT, PTS, pytest.param(CNT, marks=pytest.mark.slow),
                                  pytest.param(RES, marks=pytest.mark.slow),
                                  pytest.param(FB, marks=pytest.mark.slow), OBS])
def test_long_hold(held):
    """One output blocked for 50 000 clocks at a time (HOLD_CYCLES), the other streams random
    (the previous-grid input too): the chain backs up and resumes, nothing lost or reordered
    (two point packets fit the FIFO). Both frames with the bird's-eye grid and mono IPM: the
    grid (m_fb_axis) and obstacle map (m_obs_axis) equal the model's; the second frame's
    previous grid is the first's, as the frame buffer gives it back."""
    irs, viss, t = _small_frames(2, seed=7)
    tb = sart_tb("small", lead=IPM_LEAD)
    model = SartModel(t, t, {k: int(v) for k, v in tb.parameters.items()})
    sets = _ipm_sets(SETTINGS[:2], 64, 48, seed=7)
    rng = np.random.default_rng(70)
    prevs = [rng.integers(0, 256, (48, 64), dtype=np.uint8), None]
    frames = queue_frames(tb, model, irs, viss, sets, _requests(np.random.default_rng(7), viss, t, sets, tb), prevs)
    stalls = {p: "random" for p in ("s_ir_axis", "s_vis_axis", "s_ir_coef", "s_vis_coef", "s_req_axis", PREV,
                                    OUT, PTS, CNT, RES, FB, OBS)}
    stalls[held] = "hold"
    res = tb.run(stalls, seed=2, timeout_cycles=900_000)
    assert_stream(res, [f.display for f in frames], port=OUT)
    _check(res, frames)
    assert res.n_cycles > HOLD_CYCLES
    # the map is neither empty nor full, and the previous grid reached frame 1 from frame 0
    assert all(0 < np.count_nonzero(f.obs) < f.obs.size for f in frames)
    assert np.array_equal(frames[1].prev, frames[0].bev)


#: Four short frames (64x4: two fit the remap buffers) with different fusion modes and Harris
#: thresholds, the display held: frames N+1 and N+2 enter, and their registers are written,
#: while fusion and Harris are still on frame N.
QUEUE_SETS = [SartSettings(mode="max", threshold=0, sobel=0), SartSettings(mode="hsv", threshold=50, sobel=200),
              SartSettings(mode="ycbcr", weight=40, threshold=-(1 << 31), sobel=20),
              SartSettings(mode="hsv", weight=250)]


def _queue_run(tb):
    irs, viss, t = _small_frames(4, seed=8, h=4)
    model = SartModel(t, t, {k: int(v) for k, v in tb.parameters.items()})
    frames = queue_frames(tb, model, irs, viss, QUEUE_SETS)
    stalls = {p: "none" for p in ("s_ir_axis", "s_vis_axis", "s_ir_coef", "s_vis_coef", OUT, PTS, CNT)}
    stalls[OUT] = "hold"
    return tb.run(stalls, seed=2, timeout_cycles=600_000), frames


def test_settings_travel_with_their_frame():
    """Settings queued at the IR start of frame reach each core with its frame, although the
    host has written the next frames' registers by the time fusion and Harris start it."""
    res, frames = _queue_run(sart_tb("small"))
    assert_stream(res, [f.display for f in frames], port=OUT)
    # fusion's "statistics late" (bit 12): 4-line frames back to back leave its statistics
    # engine no blanking; only the inlay mode, not used here, reads them (docs/cores/fusion.md)
    _check(res, frames, flags=1 << 12)


def test_small_frames_settings_change():
    """Small build, four frames whose every setting changes, no stall: exact and 1 px/clock.
    Three one-position searches a frame (every mode) in the frame's top half: the engine
    finishes them (668 clocks) before the frame ends, so the search core never holds the next visible SOF (it would, and the display
    with it, when a frame's requests take longer than the frame: docs/cores/sart.md)."""
    irs, viss, t = _small_frames(4, seed=3)
    tb = sart_tb("small")
    model = SartModel(t, t, {k: int(v) for k, v in tb.parameters.items()})
    sets = SETTINGS + [SartSettings(mode="inlay", weight=256, k4=2, flat_bins=0, threshold=0)]
    frames = queue_frames(tb, model, irs, viss, sets, _requests(np.random.default_rng(3), viss, t, sets, tb, 3, side=1, rows=24))
    res = tb.run("none", seed=1)
    assert_stream(res, [f.display for f in frames], port=OUT, stalls=["none"] * 9)
    # the search sees the frames: every SAD request finds its signature's own window
    sad = [r for f in frames for r in [am.parse_result(f.results[k:k + 8, 0])
                                       for k in range(0, len(f.results), 8)] if r.mode == am.SAD]
    assert len(sad) == 4 and all(r.score == 0 for r in sad), sad
    _check(res, frames)


def test_registers():
    """Reset values, read-back of every writable field, read-only and write-1-pulse fields,
    through the AXI4-Lite port of the top (no frame in flight)."""
    rw = {n: (off, fs) for n, (off, fs) in REGISTERS.items()
          if any(f[2] == "rw" and not f[4] for f in fs.values())}
    rng = np.random.default_rng(11)
    ops = [("r", off) for off, _ in REGISTERS.values()]
    values = {}
    for n, (off, fs) in rw.items():
        v = int(rng.integers(0, 1 << 32))
        values[n] = v
        ops.append(("w", off, v))
    ops += [("r", off) for off, _ in rw.values()]
    ops += [("w", regs.offset("ID"), 0x12345678), ("r", regs.offset("ID")),
            ("w", regs.offset("CTRL"), 1), ("r", regs.offset("CTRL")),
            ("wait", 40_000), ("r", regs.offset("STATUS")), ("r", regs.offset("FRAMES"))]
    res = run_ops("sart", "small", ops)
    data, resp = res["data"].tolist(), res["resp"].tolist()
    assert resp == [0] * len(ops), "every access answers OKAY"
    k = len(REGISTERS)
    for (n, (off, fs)), got in zip(REGISTERS.items(), data[:k]):
        if n in ("STATUS",):
            continue  # CLAHE's clear sweep after reset: busy may read 1
        want = regs.reset_value(n) if n != "FRAMES" and n != "POINTS" else 0
        assert got == want, f"{n} after reset: {got:#x}, expected {want:#x}"
    back = data[k + len(rw):k + 2 * len(rw)]
    for (n, (off, fs)), got in zip(rw.items(), back):
        mask = sum(((1 << f[1]) - 1) << f[0] for f in fs.values() if f[2] == "rw" and not f[4])
        assert got == values[n] & mask, f"{n}: wrote {values[n]:#x}, read {got:#x} (mask {mask:#x})"
        assert regs.decode(n, got) == {f: (values[n] >> v[0]) & ((1 << v[1]) - 1) if not v[4] else 0
                                       for f, v in fs.items()}
    idv, ctrl, status, frames = data[-6], data[-4], data[-2], data[-1]
    assert idv == regs.reset_value("ID"), "ID is read-only"
    assert regs.decode("ID", idv) == {"version": 2, "magic": 0x534152}
    assert ctrl == 0, "err_clear is a one-clock pulse, it reads back 0"
    st = regs.decode("STATUS", status)
    assert st["err"] == 0 and st["clahe_busy"] == 0, st
    assert frames == 0


def test_harris_threshold_register_is_signed():
    assert regs.encode("HARRIS", threshold=hm.INT32_MIN) == 0x80000000
    assert regs.encode("HARRIS", threshold=-1) == 0xFFFFFFFF


def test_ir_pixels_before_sof_are_dropped():
    """Stray IR beats before the first start of frame: CLAHE drops them and raises its
    malformed flag (status bit 0, sticky), no settings are queued for them, and the frames
    after are exact."""
    from tarmac.sim.sart_rtl import IR

    irs, viss, t = _small_frames(2, seed=9)
    tb = sart_tb("small")
    model = SartModel(t, t, {k: int(v) for k, v in tb.parameters.items()})
    tb.beats([(123, 0, 0), (456, 0, 0), (789, 0, 1)], port=IR)
    frames = queue_frames(tb, model, irs, viss, SETTINGS[:2])
    res = tb.run("random", seed=4)
    assert_stream(res, [f.display for f in frames], port=OUT)
    assert_stream(res, [f.points for f in frames], port=PTS)
    assert_stream(res, [f.contour for f in frames], port=CNT)
    assert res.final["status_err"] == 0b1, f"status_err {res.final['status_err']:#06x}"
    fr = regs.decode("FRAMES", res.final[regs.axil_name("FRAMES")])
    assert (fr["frames_in"], fr["frames_out"]) == (2, 2)


@pytest.mark.slow  # its own build of a modified top (about 2 minutes)
def test_hold_fails_without_the_settings_queue(tmp_path):
    """test_settings_travel_with_their_frame can fail: a copy of the top whose fusion and
    Harris read the live registers instead of their queues gets frames with the wrong mode."""
    from tarmac.paths import RTL_DIR
    from tarmac.sim.runner import core_spec
    from tarmac.sim.sart_rtl import IR, IRC, VIS, VISC
    from tarmac.sim.video_tb import In, Out, VideoTB

    top = (RTL_DIR / "sart" / "tarmac_sart_top.sv").read_text()
    broken = top.replace(".cfg_mode          (qf_out[QF_W-1 -: 2])", ".cfg_mode          (hwif_out.FUSION.mode.value)")
    broken = broken.replace(".cfg_threshold (qh_out[31:0])", ".cfg_threshold (hwif_out.HARRIS.threshold.value)")
    assert broken.count("hwif_out.FUSION.mode.value") == 2 and broken != top
    path = tmp_path / "tarmac_sart_top.sv"
    path.write_text(broken)
    _, sources, _ = core_spec("sart", "small")
    sources = [path if p.name == "tarmac_sart_top.sv" else p for p in sources]
    tb = VideoTB("sart", "small", inputs=[In(IR, bits=16, cfg_lead=64), In(VIS, lanes=3), In(IRC), In(VISC)],
                 outputs=[Out(OUT, lanes=3, dtype=np.uint8), Out(PTS), Out(CNT, dtype=np.uint8)], axil="s_axil",
                 sources=sources)
    res, frames = _queue_run(tb)
    wrong = [k for k, f in enumerate(frames) if not np.array_equal(res.frames[OUT][k], f.display)]
    assert wrong, "the live-register copy passed: the script does not exercise the queues"


# ---------------------------------------------------------------- malformed camera frames
#: Malformed frames on the camera ports, each between two good frames: (frame index, camera,
#: kind). short: row 5 ends 5 pixels early (tlast); long: row 5 runs 5 pixels past W with its
#: tlast on the last; no_tlast: row 5 has no tlast; cut: the frame stops in row 9 (no tlast on
#: its last beat) and the next frame's start of frame follows at once (an early SOF).
MALFORMED = [(1, "ir", "short"), (3, "vis", "short"), (5, "ir", "long"), (7, "vis", "long"),
             (9, "ir", "no_tlast"), (11, "vis", "no_tlast"), (13, "ir", "cut"), (15, "vis", "cut")]


def _malformed_beats(words: np.ndarray, kind: str) -> np.ndarray:
    """A frame's words (H x W) as raw (data, tuser, tlast) beats, broken as ``kind`` says."""
    h, w = words.shape
    rows = []
    for y in range(h):
        d = words[y].astype(np.int64)
        last = np.zeros(w, np.int64)
        last[-1] = 1
        if y == 5 and kind == "short":
            d, last = d[:-5], last[5:]
        elif y == 5 and kind == "long":
            d, last = np.r_[d, d[:5]], np.r_[np.zeros(w, np.int64), last[-5:]]
        elif y == 5 and kind == "no_tlast":
            last[-1] = 0
        elif y == 9 and kind == "cut":
            d, last = d[:7], np.zeros(7, np.int64)
        rows.append(np.stack([d, np.zeros_like(d), last], axis=1))
        if y == 9 and kind == "cut":
            break
    b = np.concatenate(rows)
    b[0, 1] = 1
    return b


def _malformed_run(n, bad, h=16, timeout=400_000):
    """Queue ``n`` frame pairs, ``bad = {k: (camera, kind)}`` malformed; run with random stalls.
    Returns the run and the model's frames (None where malformed)."""
    import copy

    from tarmac.sim.sart_rtl import IR, IRC, VIS, VISC
    from tarmac.sim.video_tb import pack_lanes

    irs, viss, t = _small_frames(n, seed=12, h=h)
    tb = sart_tb("small")
    model = SartModel(t, t, {k: int(v) for k, v in tb.parameters.items()})
    s = SartSettings(mode="max")
    want = []
    for k in range(n):
        cam, kind = bad.get(k, (None, None))
        after_cut = bad.get(k - 1) == ("ir", "cut")
        snap = copy.deepcopy(model._clahe) if cam == "ir" or after_cut else None
        f = model.frame(irs[k], viss[k], s)
        if snap is not None:
            model._clahe = snap  # no LUT commit (malformed, or dirty after an early SOF)
        want.append(None if cam else f)
        regs_k = s.registers(64, h)
        if cam == "ir":
            tb.beats(_malformed_beats(pack_lanes(irs[k], 1, 16), kind), regs_k, port=IR)
        else:
            tb.frame(irs[k], regs_k, port=IR)
        if cam == "vis":
            tb.beats(_malformed_beats(pack_lanes(viss[k], 3, 8), kind), port=VIS)
        else:
            tb.frame(viss[k], port=VIS)
        tb.frame(t, port=IRC)
        tb.frame(t, port=VISC)
        tb.expect(h, 64, port=OUT)
        tb.expect_beats(len(f.points), port=PTS)
        tb.expect(h, 64, port=CNT)
    return tb.run("random", seed=6, timeout_cycles=timeout), want


def test_malformed_camera_frames_recover():
    """Short line, long line, missing tlast, a frame cut short by an early SOF, on each camera
    (small build, 64x16 frames, random stalls): no hang, every frame still gives one display
    frame and one points packet, the STATUS register (read through AXI4-Lite) flags the camera
    whose frame was malformed (CLAHE bit 0 for the IR; the visible remap's line-length bit,
    and vis_cut for the visible frame the top completed), and every well-formed frame pair
    after a malformed one equals the model. Before the visible port's completer
    (tarmac_sart_complete) the visible cut frame hung the top.

    Model of the malformed frames' effect: a malformed IR frame never commits its CLAHE LUTs,
    nor does the frame that its early SOF starts (its histograms are dirty), so the model's
    CLAHE state is restored across those frames; nothing else carries over (fusion max mode,
    Harris per frame, the remaps' buffers refill)."""
    n = 17
    res, want = _malformed_run(n, {k: (cam, kind) for k, cam, kind in MALFORMED})
    assert_stream(res, [None if w is None else w.display for w in want], port=OUT)
    assert_stream(res, [None if w is None else w.points for w in want], port=PTS)
    assert_stream(res, [None if w is None else w.contour for w in want], port=CNT)
    st = regs.decode("STATUS", res.final[regs.axil_name("STATUS")])
    assert st["err"] | st["vis_cut"] << 16 | st["sobel_err"] << 17 | st["search_err"] << 18 == res.final["status_err"]
    assert st["sobel_err"] == 0, "the top hands Sobel whole display frames"
    assert st["err"] & 0b1, f"IR camera flag (CLAHE malformed) missing: {st['err']:#06x}"
    assert st["err"] & (0b1 << 7), f"visible camera flag (remap line length) missing: {st['err']:#06x}"
    assert st["vis_cut"] == 1, "the completed visible frame is flagged"
    fr = regs.decode("FRAMES", res.final[regs.axil_name("FRAMES")])
    assert (fr["frames_in"], fr["frames_out"]) == (n, n)
    print(f"malformed frames: status_err {st['err']:#06x}, {res.n_cycles} cycles")


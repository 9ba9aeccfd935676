"""The compiled fast path (tarmac.sart.host) gives the model pipeline's outputs bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.models import active_search as am
from tarmac.models.remap import encode_maps
from tarmac.models.sart import SartModel, SartSettings
from tarmac.sart.host import SartHost


def _frames(n, seed=3, h=48, w=64, n_lines=16):
    rng = np.random.default_rng(seed)
    mx, my = np.meshgrid(np.arange(w, dtype=np.float32) * 0.98 + 0.3, np.arange(h, dtype=np.float32) * 0.97 + 0.5)
    t, _ = encode_maps(mx, my, n_lines=n_lines)
    irs = [(rng.integers(0, 4000, (h, w)) + 3000 * k).astype(np.uint16) for k in range(n)]
    viss = [rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for _ in range(n)]
    return irs, viss, t


def _requests(rng, vis_regs, params, n=5, side=6):
    """One search set per frame: ``n`` windows in every mode, each signature cut from the grey
    level of the remapped visible frame inside its own window (the search core's view)."""
    from tarmac.models.sart import PARAMS
    from tarmac.sart.detect import grey

    p = {**PARAMS, **params}
    pw, ph, cap, pos = p["AS_PW"], p["AS_PH"], 1 << p["AS_CAP_AW"], 1 << p["AS_POS_AW"]
    sets = []
    for v in vis_regs:
        g = grey(v)
        h, w = g.shape
        reqs = []
        for k in range(n):
            nx, ny = int(rng.integers(1, side + 1)), int(rng.integers(1, side + 1))
            while nx * ny > pos or (nx + pw - 1) * (ny + ph - 1) > cap:
                nx, ny = max(1, nx - 1), max(1, ny - 1)
            x0 = int(rng.integers(0, w - (nx + pw - 1) + 1))
            y0 = int(rng.integers(0, h - (ny + ph - 1) + 1))
            sx, sy = x0 + int(rng.integers(0, nx)), y0 + int(rng.integers(0, ny))
            reqs.append(am.Request(k % 3, x0, y0, nx, ny, g[sy:sy + ph, sx:sx + pw].copy()))
        sets.append(reqs)
    return sets


@pytest.mark.slow  # its own Verilator build (about 80 s; qxga about 3 min)
@pytest.mark.parametrize("config,stall", [("small", 0), ("small", 300), ("qxga", 300)])
def test_fast_path_matches_model(config, stall):
    # qxga: 256x192 with 64-line remaps, two sub-RAMs per line-buffer bank, so the fast
    # path's one-RAM banks (TARMAC_FAST_FLAT_BANKS) stand in for a multiplexed bank here
    # under stalls (the small build's banks are one sub-RAM each)
    size = {"small": (48, 64, 16), "qxga": (192, 256, 64)}[config]
    irs, viss, t = _frames(4, h=size[0], w=size[1], n_lines=size[2])
    sets = [SartSettings(mode="max"), SartSettings(mode="hsv", fill_ir=9, threshold=1000),
            SartSettings(mode="ycbcr", weight=200, smooth=2), SartSettings(mode="inlay", k4=2)]
    host = SartHost(config)
    params = {k: int(v) for k, v in host.parameters.items()}
    m = SartModel(t, t, params)
    views = [m.frame(a, b, s).vis_reg for a, b, s in zip(irs, viss, sets)]
    reqs = _requests(np.random.default_rng(5), views, params)
    m = SartModel(t, t, params)  # again from reset, with the request sets
    want = [m.frame(a, b, s, q) for a, b, s, q in zip(irs, viss, sets, reqs)]
    r = host.run(irs, viss, t, t, sets, stall_permille=stall, seed=2, taps=True, requests=reqs)
    assert r.status_err == 0 and r.status == [0] * 4
    for k, f in enumerate(want):
        assert np.array_equal(r.displays[k], f.display), f"display {k}"
        assert np.array_equal(r.points[k], f.points), f"points {k}"
        assert np.array_equal(r.contours[k], f.contour), f"contour {k}"
        # active search on the top's s_req_axis / m_res_axis, every mode
        assert len(f.results) == 8 * 5 and np.array_equal(r.results[k], f.results), f"results {k}"
        # the taps: the top's internal streams (tarmac --backend rtl reads its views there)
        assert np.array_equal(r.ir8[k], f.ir8), f"ir8 {k}"
        assert np.array_equal(r.ir_reg[k], f.ir_reg), f"ir_reg {k}"
        assert np.array_equal(r.vis_reg[k], f.vis_reg), f"vis_reg {k}"
    assert len(r.points) == 4


@pytest.mark.slow  # its own Verilator build of the small top without the search core (about 80 s)
def test_fast_path_without_requests_takes_the_build_without_search():
    # no request sets: SartHost.run takes the TARMAC_FAST_NO_SEARCH build (the search core
    # held in reset), which must still give the model's outputs and the taps bit for bit,
    # under stalls, with no search status raised; its executable is not the full build's
    irs, viss, t = _frames(3, seed=4)
    sets = [SartSettings(mode="hsv", fill_ir=9, threshold=1000), SartSettings(mode="max"),
            SartSettings(mode="ycbcr", weight=200, smooth=2)]
    host = SartHost("small")
    m = SartModel(t, t, {k: int(v) for k, v in host.parameters.items()})
    want = [m.frame(a, b, s) for a, b, s in zip(irs, viss, sets)]
    r = host.run(irs, viss, t, t, sets, stall_permille=300, seed=3, taps=True)
    assert host._hash(False) != host._hash(True) and True not in host._exes  # the full build: not made
    assert r.results is None and r.status_err == 0 and r.status == [0] * 3
    for k, f in enumerate(want):
        assert np.array_equal(r.displays[k], f.display), f"display {k}"
        assert np.array_equal(r.points[k], f.points), f"points {k}"
        assert np.array_equal(r.contours[k], f.contour), f"contour {k}"
        assert np.array_equal(r.ir8[k], f.ir8), f"ir8 {k}"
        assert np.array_equal(r.ir_reg[k], f.ir_reg), f"ir_reg {k}"
        assert np.array_equal(r.vis_reg[k], f.vis_reg), f"vis_reg {k}"
    assert "NO_SEARCH" not in " ".join(host._flags(True)) and "NO_SEARCH" in " ".join(host._flags(False))


@pytest.mark.slow  # the build of the test above (cached by its hash), one frame
def test_an_output_the_harness_cannot_write_fails_the_run(monkeypatch):
    # display.bin taken by a folder: the harness says which file and exits 4, rather than
    # leaving SartHost a short or missing file to read
    import tempfile

    from tarmac.sart import host as H

    class Taken(tempfile.TemporaryDirectory):
        def __enter__(self):
            name = super().__enter__()
            (Path(name) / "display.bin").mkdir()
            return name

    irs, viss, t = _frames(1, seed=4)
    monkeypatch.setattr(H.tempfile, "TemporaryDirectory", Taken)
    with pytest.raises(TarmacError, match=r"failed \(4\).*cannot write .*display\.bin"):
        SartHost("small").run(irs, viss, t, t)


def test_bad_inputs_are_refused_before_building():
    irs, viss, t = _frames(1)
    host = SartHost("small")
    with pytest.raises(TarmacError, match="uint16"):
        host.run([irs[0].astype(np.uint8)], viss, t, t)
    with pytest.raises(TarmacError, match="tables"):
        host.run(irs, viss, t[:10], t)
    with pytest.raises(TarmacError, match="as many"):
        host.run(irs, viss + viss, t, t)
    with pytest.raises(TarmacError, match="request set per frame"):
        host.run(irs, viss, t, t, requests=[[]])
    with pytest.raises(TarmacError, match="IPM.enable = 0 only"):
        host.run(irs, viss, t, t, SartSettings(ipm=True))


def test_wrapper_passes_every_top_parameter(tmp_path, monkeypatch):
    # The harness's wrapper repeats the top's parameter list; SartHost gives every one with -G
    # (the top's default where the configuration has none), and refuses a wrapper whose list
    # is not the top's, before Verilator runs.
    from tarmac.sart import host as H

    top = next(Path(f) for f in SartHost("small").sources if Path(f).name == "tarmac_sart_top.sv")
    params = H.header_parameters(top, "tarmac_sart_top")
    assert H.header_parameters(H.WRAPPER, H.FAST_TOP) == params and "MORPH_DILATE" in params
    bad = tmp_path / "sart_fast_tb.sv"
    bad.write_text(H.WRAPPER.read_text().replace("parameter int MORPH_DILATE = 5", "parameter int MORPH_X = 5"))
    monkeypatch.setattr(H, "WRAPPER", bad)
    ran = []
    monkeypatch.setattr(H.subprocess, "run", lambda *a, **k: ran.append(a))
    with pytest.raises(TarmacError, match="MORPH_DILATE"):
        SartHost("small").verilate(tmp_path / "obj", tmp_path / "exe", H.HARNESS)
    assert not ran


def test_harness_progress_lines_move_the_bar_and_errors_come_back(tmp_path, monkeypatch):
    # SartHost reads the harness's stderr as it runs: "frame K" lines move the progress bar,
    # every other line is kept for the error message; stdout (one line) is read at the end.
    import sys

    import tqdm

    from tarmac.sart import host as H

    fake = tmp_path / "harness.py"
    fake.write_text("import sys\nfor k in range(1, 4):\n    print(f'frame {k}', file=sys.stderr, flush=True)\n"
                    "print('sart_fast: no display beat', file=sys.stderr)\nprint('cycles 7 seconds 0.1')\n"
                    "sys.exit(3)\n")
    seen = []

    class Bar:
        def __init__(self, total, disable, **kw):
            seen.append(("total", total, disable))

        def update(self, k):
            seen.append(("update", k))

        def __enter__(self):
            return self

        def __exit__(self, *a):
            return False

    monkeypatch.setattr(tqdm, "tqdm", Bar)
    rc, out, err = H._run_harness([sys.executable, str(fake)], 3, True)
    assert rc == 3 and out.strip() == "cycles 7 seconds 0.1"
    assert err.strip() == "sart_fast: no display beat"
    assert seen == [("total", 3, False), ("update", 1), ("update", 1), ("update", 1)]

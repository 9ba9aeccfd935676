"""The compiled fast path (tarmac.sart.host) gives the model pipeline's outputs bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.errors import TarmacError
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
    m = SartModel(t, t, {k: int(v) for k, v in host.parameters.items()})
    want = [m.frame(a, b, s) for a, b, s in zip(irs, viss, sets)]
    r = host.run(irs, viss, t, t, sets, stall_permille=stall, seed=2, taps=True)
    assert r.status_err == 0 and r.status == [0] * 4
    for k, f in enumerate(want):
        assert np.array_equal(r.displays[k], f.display), f"display {k}"
        assert np.array_equal(r.points[k], f.points), f"points {k}"
        assert np.array_equal(r.contours[k], f.contour), f"contour {k}"
        # the taps: the top's internal streams (tarmac --backend rtl reads its views there)
        assert np.array_equal(r.ir8[k], f.ir8), f"ir8 {k}"
        assert np.array_equal(r.ir_reg[k], f.ir_reg), f"ir_reg {k}"
        assert np.array_equal(r.vis_reg[k], f.vis_reg), f"vis_reg {k}"
    assert len(r.points) == 4


def test_bad_inputs_are_refused_before_building():
    irs, viss, t = _frames(1)
    host = SartHost("small")
    with pytest.raises(TarmacError, match="uint16"):
        host.run([irs[0].astype(np.uint8)], viss, t, t)
    with pytest.raises(TarmacError, match="tables"):
        host.run(irs, viss, t[:10], t)
    with pytest.raises(TarmacError, match="as many"):
        host.run(irs, viss + viss, t, t)

"""The SART model pipeline: the core models composed as the top wires them, packets decoded."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.models import brief as bm
from tarmac.models import harris as hm
from tarmac.models.clahe import ClaheModel
from tarmac.models.fusion import FusionSettings, fuse_sequence
from tarmac.models.remap import encode_maps, remap_model
from tarmac.models.sart import SartModel, SartSettings, decode_points

P = {"MAX_W": 64, "MAX_H": 48, "CLAHE_TILE": 16, "N_LINES": 16, "HARRIS_TILE": 4, "BRIEF": 256}


def _data(n=3, seed=0):
    h, w = 48, 64
    rng = np.random.default_rng(seed)
    mx, my = np.meshgrid(np.arange(w, dtype=np.float32) * 0.95 + 1.0, np.arange(h, dtype=np.float32) * 0.9 + 2.0)
    t, _ = encode_maps(mx, my, n_lines=16)
    irs = [rng.integers(0, 65536, (h, w), dtype=np.uint16) for _ in range(n)]
    viss = [rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for _ in range(n)]
    return irs, viss, t


def test_pipeline_is_the_composition_of_the_core_models():
    irs, viss, t = _data()
    sets = [SartSettings(mode="inlay", k4=3), SartSettings(mode="inlay", k4=3), SartSettings(mode="hsv")]
    m = SartModel(t, t, P)
    got = [m.frame(a, b, s) for a, b, s in zip(irs, viss, sets)]
    cl = ClaheModel(16, 16, 64, 48)
    ir8 = [cl.frame(f, clip=s.clip, smooth=s.smooth, flat_bins=s.flat_bins) for f, s in zip(irs, sets)]
    ir_reg = [remap_model(f, t, n_lines=16) for f in ir8]
    vis_reg = [remap_model(f, t, n_lines=16) for f in viss]
    disp = fuse_sequence(ir_reg, vis_reg, [FusionSettings(s.mode, s.weight, s.k4) for s in sets])
    for k, g in enumerate(got):
        assert np.array_equal(g.ir8, ir8[k]) and np.array_equal(g.ir_reg, ir_reg[k])
        assert np.array_equal(g.display, disp[k]), f"display {k}"
        tp = hm.tile_best(hm.response(ir_reg[k]), 4, 64)
        got_pts = decode_points(g.points, 256)
        assert [{k: v for k, v in q.items() if k != "descriptor"} for q in got_pts] == tp.points()
        # each tile's point is followed by its BRIEF-256 descriptor on the remapped IR frame
        for q in got_pts:
            d, ok = bm.describe(ir_reg[k], [q["x"]], [q["y"]], 256)
            assert q["descriptor"] == (int.from_bytes(bytes(d[0]), "little") if ok[0] else 0)
        assert any(q["descriptor"] for q in got_pts), "some points have a descriptor"
        assert len(g.points) == 1 + 5 * len(tp.in_frame())
        assert g.points[0, 0] >> 32 == k + 1, "header carries the published-frame count"
        assert g.points[0, 1] == 1 and g.points[-1, 2] == 1 and g.points[:, 1].sum() == 1


def test_points_without_descriptors():
    irs, viss, t = _data(1)
    g = SartModel(t, t, {**P, "BRIEF": 0}).frame(irs[0], viss[0])
    tp = hm.tile_best(hm.response(g.ir_reg), 4, 64)
    assert len(g.points) == 1 + len(tp.in_frame())
    assert [{k: v for k, v in q.items() if k != "descriptor"} for q in decode_points(g.points, 0)] == tp.points()
    with pytest.raises(TarmacError, match="not whole"):
        decode_points(g.points[:4], 256)


def test_search_results_on_the_remapped_visible_grey():
    from tarmac.models import active_search as am
    from tarmac.sart.detect import grey

    irs, viss, t = _data(1)
    m = SartModel(t, t, {**P, "AS_CAP_AW": 9, "AS_POS_AW": 6})
    g = grey(remap_model(viss[0], t, n_lines=16))
    reqs = [am.Request(k, 3 + 7 * k, 5 + 4 * k, 6, 5, g[9:20, 8:19].copy()) for k in range(3)]
    f = m.frame(irs[0], viss[0], SartSettings(), reqs)
    assert f.results[:, 0].tolist() == [w for r in am.search_frame(g, reqs) for w in am.result_words(r)]
    assert f.results[:, 2].tolist() == [0] * 7 + [1] + [0] * 7 + [1] + [0] * 7 + [1]
    assert am.parse_result(f.results[:8, 0]).score == 0, "the signature's own window: SAD 0"
    assert len(m.frame(irs[0], viss[0]).results) == 0
    with pytest.raises(ValueError, match="capture"):
        m.frame(irs[0], viss[0], SartSettings(), [am.Request(0, 0, 0, 20, 20, g[:11, :11].copy())])


def test_bad_frames_are_refused():
    irs, viss, t = _data(1)
    m = SartModel(t, t, P)
    with pytest.raises(TarmacError, match="uint16"):
        m.frame(irs[0].astype(np.uint8), viss[0])
    with pytest.raises(TarmacError, match="RGB"):
        m.frame(irs[0], viss[0][..., 0])
    with pytest.raises(TarmacError, match="tables"):
        m.frame(irs[0][:40], viss[0][:40])

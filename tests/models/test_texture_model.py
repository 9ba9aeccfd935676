"""Golden model of the ground / obstacle classifier (``tarmac.models.texture``).

Colour against OpenCV's float CIE L*a*b*, the window features against a direct loop over
each window from their definitions, the class against the stumps evaluated one by one, the
model file and the RTL package (generated, checked up to date), and ``tarmac train-ground``
end to end on a tiny rendered sequence (needs scikit-learn: the ``test`` and ``train`` extras).
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from tarmac.models import texture as tm
from tarmac.paths import RTL_DIR


def test_lab_against_opencv_float():
    c = np.stack(np.meshgrid(np.arange(256), np.arange(256), np.arange(0, 256, 3), indexing="ij"), -1)
    rgb = c.reshape(-1, 1, 3).astype(np.uint8)
    got = tm.lab8(rgb).astype(np.float64)
    f = cv2.cvtColor(rgb.astype(np.float32) / 255, cv2.COLOR_RGB2Lab).astype(np.float64)
    ref = np.stack([f[..., 0] * 2.55, f[..., 1] + 128, f[..., 2] + 128], -1)
    inside = (ref >= 0) & (ref <= 255)          # a*, b* beyond the 8-bit range saturate
    err = np.where(inside, np.abs(got - ref), 0).reshape(-1, 3)
    assert err.max() <= 2.0, err.max(0)
    assert err.mean(0).max() <= 0.4, err.mean(0)
    # and the 8-bit OpenCV conversion (its own fixed point): within 3 levels
    assert np.abs(got - cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab)).max() <= 3


def _features_loop(rgb, y, x):
    lab = tm.lab8(rgb).astype(np.int64)
    q = lab[..., 0] >> 3
    s = [q[r, c] + q[r, c - 1] for r in range(y - 7, y + 1) for c in range(x - 7, x + 1)]
    d = [q[r, c] - q[r, c - 1] for r in range(y - 7, y + 1) for c in range(x - 7, x + 1)]
    col = lab[y - 7:y + 1, x - 7:x + 1].reshape(-1, 3).sum(0)
    S1, S2 = sum(s), sum(v * v for v in s)
    D2 = sum(v * v for v in d)
    HS = sum(int(round(255 / (1 + v * v))) for v in d)
    C2 = 64 * S2 - S1 * S1
    return [*col, S1, D2, HS, C2 + 64 * D2, C2 - 64 * D2]


def test_features_against_definition():
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (20, 23, 3), dtype=np.uint8)
    rgb[5:15, 3:12] = (90, 120, 30)
    f, full = tm.stream_features(rgb)
    assert full.sum() == (20 - 7) * (23 - 8)
    for y in range(7, 20):
        for x in range(8, 23):
            assert f[y, x].tolist() == _features_loop(rgb, y, x), (y, x)
    # Unser's identities: variance >= |correlation|, both from the sum/difference moments
    assert (f[full][:, 6] >= np.abs(f[full][:, 7])).all()


def _model(seed=2):
    rng = np.random.default_rng(seed)
    k = rng.integers(0, tm.N_FEATURES, 12)
    img = rng.integers(0, 256, (40, 40, 3), dtype=np.uint8)
    f, full = tm.stream_features(img)
    thr = [int(np.median(f[full][:, kk])) for kk in k]
    return tm.Model(k, thr, rng.integers(-500, 500, 12), rng.integers(-500, 500, 12), {"x": 1}), img


def test_classify_stumps_and_border():
    m, img = _model()
    f, full = tm.stream_features(img)
    st = tm.stream_mask(img, m)
    for y, x in [(7, 8), (20, 30), (39, 39)]:
        sc = sum(int(a) if f[y, x, k] <= t else int(b) for k, t, a, b in zip(m.feature, m.threshold, m.le, m.gt))
        assert st[y, x] == int(sc > 0)
    assert not st[~full].any()
    c = tm.classify(img, m)
    assert np.array_equal(c[:-4, :-4], st[4:, 4:]) and not c[-4:].any() and not c[:, -4:].any()
    assert not c[:3].any() and not c[:, :4].any()
    assert st.any() and not st[full].all()


def test_model_file_and_param(tmp_path):
    m, img = _model(3)
    m.save(tmp_path / "m.json")
    m2 = tm.load_model(tmp_path / "m.json")
    assert np.array_equal(tm.classify(img, m), tm.classify(img, m2))
    p = m.param()
    for i in range(len(m.feature)):
        w = (p >> (64 * i)) & ((1 << 64) - 1)
        assert w >> 60 == m.feature[i]
        t = (w >> 32) & ((1 << 28) - 1)
        assert t - (1 << 28) * (t >> 27) == m.threshold[i]
        assert ((w >> 16) & 0xFFFF) - 0x10000 * ((w >> 31) & 1) == m.le[i]
    d = json.loads((tmp_path / "m.json").read_text())
    d["window"] = 16
    (tmp_path / "bad.json").write_text(json.dumps(d))
    with pytest.raises(ValueError, match="not a tarmac-texture"):
        tm.load_model(tmp_path / "bad.json")
    with pytest.raises(ValueError):
        tm.Model([10], [0], [1], [1], {})  # 8, 9: the cluster variant


def test_rtl_package_up_to_date():
    path = RTL_DIR / "texture" / "tarmac_texture_pkg.sv"
    assert path.read_text() == tm.sv_package(), "regenerate: python -m tarmac.models.texture --sv"


def test_train_ground_cli(tmp_path):
    pytest.importorskip("sklearn")
    from tarmac.cli import main

    seq = tmp_path / "seq"
    assert main(["scene", "--preset", "clear", "--frames", "1", "--seed", "11", "--start", "5", "--scale", "0.25",
                 "--no-progress", str(seq)]) == 0
    out = tmp_path / "m.json"
    assert main(["train-ground", str(seq), "-o", str(out), "--stumps", "8", "--per-frame", "4000"]) == 0
    m = tm.load_model(out)
    assert 1 <= len(m.feature) <= 8
    assert m.meta["train_accuracy"] > 0.7


def test_cluster_features_exact():
    """Cluster shade / prominence (features 8, 9 of the cluster variant): the integer expansions equal the central
    moments of the window's pair sums, computed directly in exact rationals."""
    from fractions import Fraction

    from tarmac.eval.texture import cluster_features

    rng = np.random.default_rng(8)
    rgb = rng.integers(0, 256, (14, 17, 3), dtype=np.uint8)
    rgb[2:9, 3:12] = (200, 40, 40)
    cf = cluster_features(rgb)
    _, full = tm.centred_features(rgb)
    q = tm.lab8(rgb)[..., 0].astype(np.int64) >> 3
    for yc, xc in [(3, 4), (6, 8), (9, 12), (5, 6)]:
        assert full[yc, xc]
        s = [int(q[y, x] + q[y, x - 1]) for y in range(yc - 3, yc + 5) for x in range(xc - 3, xc + 5)]
        mu = Fraction(sum(s), 64)
        m3 = sum((Fraction(v) - mu) ** 3 for v in s) / 64
        m4 = sum((Fraction(v) - mu) ** 4 for v in s) / 64
        assert cf[yc, xc, 0] == (m3 * 64 ** 3) // 128 and cf[yc, xc, 1] == (m4 * 64 ** 4) // 2 ** 18


def test_cluster_variant_model(tmp_path):
    """The cluster variant: features 0 ... 7 unchanged, 8 and 9 = cluster_features (stream
    aligned); a model reading them is flagged, packs the feature in the 4-bit field, and
    survives its JSON file; feature 10 is refused."""
    from tarmac.eval.texture import cluster_features

    rng = np.random.default_rng(12)
    rgb = rng.integers(0, 256, (13, 15, 3), dtype=np.uint8)
    f8, full = tm.stream_features(rgb)
    f10, full10 = tm.stream_features(rgb, cluster=True)
    assert f10.shape[-1] == tm.N_CLUSTER and (f10[..., :8] == f8).all() and (full10 == full).all()
    assert (tm.centred_features(rgb, cluster=True)[0][..., 8:] == cluster_features(rgb)).all()
    m = tm.Model([3, 9, 8], [100, 5000, -20], [5, -7, 9], [-5, 7, -9], {})
    assert m.cluster and not tm.Model([3], [1], [1], [-1], {}).cluster
    assert (m.param() >> (64 + 60)) & 0xF == 9
    m.save(tmp_path / "c.json")
    m2 = tm.load_model(tmp_path / "c.json")
    assert m2.cluster and m2.to_json()["stumps"][1]["name"] == "prom"
    assert (tm.stream_mask(rgb, m2) == ((tm.score(f10, m) > 0) & full)).all()
    with pytest.raises(ValueError):
        tm.Model([10], [0], [1], [1], {})


def test_normalise_colour_gain_per_frame():
    """normalise_colour: one saturation gain per frame from the 95th percentile of its chroma
    (the core's own Lab), about each pixel's grey, in integers; a colourful frame unchanged."""
    rng = np.random.default_rng(3)
    grey = rng.integers(60, 200, (24, 32, 1))
    colour = np.concatenate([grey + 40, grey - 10, grey - 40], -1)          # saturated orange-ish
    vivid = np.clip(np.where(rng.random((24, 32, 1)) < 0.3, colour, grey.repeat(3, -1)), 0, 255).astype(np.uint8)
    assert np.array_equal(tm.normalise_colour(vivid), vivid)               # p95 chroma >= CHROMA_REF: gain 1
    # washed out like fog: the same frame pulled towards each pixel's grey by 1/6
    v = vivid.astype(np.int64)
    m = v.sum(-1, keepdims=True) // 3
    faded = (m + (v - m) // 6).astype(np.uint8)
    lab = tm.lab8(faded).astype(int)
    p = np.percentile(np.abs(lab[..., 1] - 128) + np.abs(lab[..., 2] - 128), 95)
    k16 = int(np.clip(round(16 * tm.CHROMA_REF / p), 16, 16 * tm.CHROMA_GAIN_MAX))
    assert 16 < k16 <= 16 * tm.CHROMA_GAIN_MAX
    fm = faded.astype(np.int64)
    mm = fm.sum(-1, keepdims=True) // 3
    want = np.clip(mm + ((k16 * (fm - mm) + 8) >> 4), 0, 255).astype(np.uint8)
    out = tm.normalise_colour(faded)
    assert np.array_equal(out, want)
    chroma = lambda im: np.percentile(np.abs(tm.lab8(im)[..., 1:].astype(int) - 128).sum(-1), 95)  # noqa: E731
    assert chroma(out) > 3 * chroma(faded)                                  # colour restored towards vivid's
    with pytest.raises(ValueError):
        tm.normalise_colour(faded[..., 0])

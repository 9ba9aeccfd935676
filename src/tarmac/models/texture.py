"""Bit-exact golden model of ``tarmac_texture``: per-pixel ground / obstacle classifier.

The texture/colour classifier of the thesis's camera belt (§2.9.1, §4.5.2, §5.5.2; the
reference it cites, Ibarra Manzano): colour in CIE L*a*b* and Unser's sum/difference
histogram attributes over a window, classified by boosted decision stumps (AdaBoost).
Contract: ``docs/cores/texture.md``. Everything below is integer arithmetic.

Colour (per pixel, sRGB888 in):

* ``lin = GAMMA[v]``: sRGB decoding, u12 (``round(4095 * srgb_to_linear(v / 255))``);
* ``T = clip((MAT @ lin + 2048) >> 12, 0, 4095)`` for T = X/Xn, Y/Yn, Z/Zn (D65), the
  matrix rows of sRGB->XYZ divided by the white point, scaled by 2**12 (``MAT``);
* ``F = FLUT[T]``: the CIE function f(t) (cube root, linear below (6/29)**3), u13 (x 4096);
* ``L8 = clip((4733 FY - 2673869 + 32768) >> 16, 0, 255)`` (= round(2.55 L*)),
  ``a8 = clip(((500 (FX - FY) + 2048) >> 12) + 128, 0, 255)``,
  ``b8 = clip(((200 (FY - FZ) + 2048) >> 12) + 128, 0, 255)`` (shifts are floors): the
  8-bit layout of OpenCV's ``COLOR_RGB2Lab`` on uint8.

Texture: grey level ``q = L8 >> 3`` (32 levels); each pixel pairs with its left
neighbour (displacement (1, 0)): ``s = q + q_left`` (0 ... 62), ``d = q - q_left``.

Window: 8 x 8 with bottom-right corner (x, y): colour over pixels x-7 ... x, y-7 ... y;
pairs over the pairs ending at x-7 ... x (pixels x-8 ... x), rows y-7 ... y; n = 64 pairs.
With the window sums S1 = sum s, S2 = sum s^2, D2 = sum d^2, HS = sum HLUT[|d|]
(``HLUT[k] = round(255 / (1 + k^2))``) the features are (Unser's attributes scaled to
integers, ``C2 = 64 S2 - S1^2 = n^2 var(s)``):

===  =====  =============================================  ==========================
 k   name   value                                          Unser attribute
===  =====  =============================================  ==========================
 0   L      sum L8                                         mean L* (x 64 x 2.55)
 1   a      sum a8                                         mean a* + 128 (x 64)
 2   b      sum b8                                         mean b* + 128 (x 64)
 3   mean   S1                                             mean (x 2n = 128)
 4   con    D2                                             contrast (x n)
 5   hom    HS                                             homogeneity (x 255 n)
 6   var    C2 + 64 D2                                     variance (x 2 n^2)
 7   cor    C2 - 64 D2                                     correlation, unnormalised (x 2 n^2)
===  =====  =============================================  ==========================

Cluster variant (the RTL's ``CLUSTER = 1`` build; a model whose stumps read k = 8 or 9):
two more of Unser's attributes, central moments of s, exact from S3 = sum s^3, S4 = sum s^4:

* 8 ``shade``: ``(n^2 S3 - 3 n S1 S2 + 2 S1^3) >> 7`` (= n^3 x cluster shade / 128, s27);
* 9 ``prom``: ``(n^3 S4 - 4 n^2 S1 S3 + 6 n S1^2 S2 - 3 S1^4) >> 18`` (= n^4 x cluster
  prominence / 2^18, u26).

A window is *full* when x >= 8 and y >= 7. Classifier: ``score = sum_m (f[k_m] <= t_m ?
le_m : gt_m)`` over the stumps (16-bit signed weights), obstacle = ``score > 0``.

The mask is centred: ``mask[yc, xc]`` is the class of the window whose bottom-right corner
is (xc + 4, yc + 4), 0 where that window is not full (the border: 4 columns left and right,
3 rows above and 4 below). In the stream the core emits at position (x, y) the class of the
window ending there (``tarmac.models.window.delay_to_stream(mask, 4)``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

WIN = 8            # window side
RADIUS = 4         # stream delay of the centred mask
LEVELS = 32        # grey levels of the texture attributes
N_FEATURES = 8
FEATURES = ("L", "a", "b", "mean", "con", "hom", "var", "cor")
N_CLUSTER = 10     # features of the cluster variant (the RTL's CLUSTER = 1)
CLUSTER_FEATURES = FEATURES + ("shade", "prom")
MAX_STUMPS = 32    # stumps the RTL evaluates (unused ones weigh 0)
FEAT_W = 27        # signed width of a feature in the RTL
THR_W = 28         # signed width of a threshold
WEIGHT_W = 16      # signed width of a weight

_XN, _ZN = 0.950456, 1.088754
_M = np.array([[0.4124564, 0.3575761, 0.1804375],
               [0.2126729, 0.7151522, 0.0721750],
               [0.0193339, 0.1191920, 0.9503041]])


def _srgb_to_linear(v):
    v = np.asarray(v, np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _f(t):
    t = np.asarray(t, np.float64)
    d = 6 / 29
    return np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4 / 29)


GAMMA = np.round(4095 * _srgb_to_linear(np.arange(256) / 255)).astype(np.int64)
MAT = np.round(_M / np.array([[_XN], [1.0], [_ZN]]) * 4096).astype(np.int64)
FLUT = np.round(4096 * _f(np.arange(4096) / 4095)).astype(np.int64)
HLUT = np.round(255 / (1 + np.arange(32) ** 2)).astype(np.int64)
# RTL-only tables (no multiplier in the core): the matrix products GAMMA[v] * MAT[i, j] per
# input channel j (entry v: rows i = 0, 1, 2 in 24-bit fields) and the squares of 0 ... 63.
PROD = GAMMA[:, None, None] * MAT.T[None, :, :]                    # v, j, i
SQ = np.arange(64, dtype=np.int64) ** 2
CUBE = np.arange(64, dtype=np.int64) ** 3   # the cluster variant's pair terms s^3, s^4
QUAD = np.arange(64, dtype=np.int64) ** 4
L_K1, L_K0 = 4733, 2673869


def lab8(rgb: np.ndarray) -> np.ndarray:
    """Fixed-point CIE L*a*b* of an H x W x 3 uint8 sRGB image: H x W x 3 uint8 (L8, a8, b8)."""
    rgb = _check_rgb(rgb)
    lin = GAMMA[rgb]                                               # H x W x 3
    t = np.clip((lin @ MAT.T + 2048) >> 12, 0, 4095)
    f = FLUT[t]
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    L = np.clip((L_K1 * fy - L_K0 + 32768) >> 16, 0, 255)
    a = np.clip(((500 * (fx - fy) + 2048) >> 12) + 128, 0, 255)
    b = np.clip(((200 * (fy - fz) + 2048) >> 12) + 128, 0, 255)
    return np.stack([L, a, b], -1).astype(np.uint8)


# Colour normalisation in front of the classifier (host side; the core itself is unchanged).
CHROMA_REF = 36        # 95th percentile of |a8 - 128| + |b8 - 128| over a clear-daylight belt frame
CHROMA_GAIN_MAX = 8    # largest saturation gain (fog frames: 95th percentile 4 -> gain 8)


def normalise_colour(rgb: np.ndarray) -> np.ndarray:
    """The image with its colour saturation scaled so that the 95th percentile of the frame's
    chroma ``|a8 - 128| + |b8 - 128|`` (its own fixed-point Lab, :func:`lab8`) becomes
    ``CHROMA_REF``: gain ``g = clip(round(16 CHROMA_REF / p95) / 16, 1, CHROMA_GAIN_MAX)``,
    applied about each pixel's grey ``m = (R + G + B) // 3``: ``clip(m + (16 g (v - m) + 8) >> 4)``.
    Fog (and diffuse light) washes the whole frame's colour out by about the same factor
    (belt frames: p95 36 clear, 33 night, 15 rain, 4 fog), and the stumps decide mostly on
    colour (docs/belt.md); a frame already as colourful as clear daylight is left as it is
    (``g = 1``). One gain per frame; integer arithmetic, so any implementation gives the same
    bytes."""
    rgb = _check_rgb(rgb)
    lab = lab8(rgb).astype(np.int32)
    ch = np.abs(lab[..., 1] - 128) + np.abs(lab[..., 2] - 128)
    p = max(float(np.percentile(ch, 95)), 1.0)
    k16 = int(np.clip(round(16 * CHROMA_REF / p), 16, 16 * CHROMA_GAIN_MAX))
    if k16 == 16:
        return rgb.copy()
    v = rgb.astype(np.int32)
    m = v.sum(-1, keepdims=True) // 3
    return np.clip(m + ((k16 * (v - m) + 8) >> 4), 0, 255).astype(np.uint8)


def _check_rgb(rgb):
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an H x W x 3 uint8 image, got {rgb.dtype} {rgb.shape}")
    return rgb


def _box_rows_cols(v: np.ndarray, n: int) -> np.ndarray:
    """out[y, x] = sum of v[y-n+1 : y+1, x-n+1 : x+1] (zero outside), int64."""
    h, w = v.shape
    c = np.zeros((h + 1, w + 1), np.int64)
    c[1:, 1:] = np.cumsum(np.cumsum(v.astype(np.int64), 0), 1)
    ys = np.clip(np.arange(h) - n + 1, 0, None)
    xs = np.clip(np.arange(w) - n + 1, 0, None)
    y1, x1 = np.arange(h) + 1, np.arange(w) + 1
    return c[y1][:, x1] - c[ys][:, x1] - c[y1][:, xs] + c[ys][:, xs]


def stream_features(rgb: np.ndarray, cluster: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Features of the window ending at every pixel: (H x W x 8 int64, H x W bool full);
    ``cluster``: H x W x 10, with shade and prominence (k = 8, 9)."""
    lab = lab8(rgb).astype(np.int64)
    h, w = lab.shape[:2]
    q = lab[..., 0] >> 3
    ql = np.zeros_like(q)
    ql[:, 1:] = q[:, :-1]
    s, d = q + ql, q - ql
    s[:, 0] = 0
    d[:, 0] = 0
    box = lambda v: _box_rows_cols(v, WIN)  # noqa: E731
    S1, S2, D2, HS = box(s), box(s * s), box(d * d), box(HLUT[np.abs(d)])
    C2 = 64 * S2 - S1 * S1
    cols = [box(lab[..., 0]), box(lab[..., 1]), box(lab[..., 2]), S1, D2, HS,
            C2 + 64 * D2, C2 - 64 * D2]
    if cluster:
        S3, S4 = box(s ** 3), box(s ** 4)
        cols += [(4096 * S3 - 192 * S1 * S2 + 2 * S1 ** 3) >> 7,
                 (262144 * S4 - 16384 * S1 * S3 + 384 * S1 * S1 * S2 - 3 * S1 ** 4) >> 18]
    f = np.stack(cols, -1)
    full = np.zeros((h, w), bool)
    full[WIN - 1:, WIN:] = True
    return f, full


@dataclass
class Model:
    """Boosted stumps: ``feature``, ``threshold``, ``le``, ``gt`` (int arrays, one per stump)."""

    feature: np.ndarray
    threshold: np.ndarray
    le: np.ndarray
    gt: np.ndarray
    meta: dict

    def __post_init__(self):
        self.feature = np.asarray(self.feature, np.int64)
        self.threshold = np.asarray(self.threshold, np.int64)
        self.le = np.asarray(self.le, np.int64)
        self.gt = np.asarray(self.gt, np.int64)
        n = len(self.feature)
        if not (len(self.threshold) == len(self.le) == len(self.gt) == n) or n > MAX_STUMPS:
            raise ValueError(f"a model has 0 ... {MAX_STUMPS} stumps of equal-length fields")
        if n and (self.feature.min() < 0 or self.feature.max() >= N_CLUSTER):
            raise ValueError(f"stump features must be 0 ... {N_CLUSTER - 1} (8, 9: the cluster variant)")
        tl = 1 << (THR_W - 1)
        wl = 1 << (WEIGHT_W - 1)
        if n and (np.abs(self.threshold).max() >= tl or max(np.abs(self.le).max(), np.abs(self.gt).max()) >= wl):
            raise ValueError("threshold or weight out of range")

    @property
    def cluster(self) -> bool:
        """True if a stump reads shade or prominence (the RTL needs ``CLUSTER = 1``)."""
        return bool(len(self.feature)) and int(self.feature.max()) >= N_FEATURES

    def to_json(self) -> dict:
        return {"format": "tarmac-texture", "version": 1, "window": WIN, "levels": LEVELS,
                "features": list(CLUSTER_FEATURES if self.cluster else FEATURES),
                "stumps": [{"feature": int(k), "name": CLUSTER_FEATURES[k], "threshold": int(t), "le": int(a), "gt": int(b)}
                           for k, t, a, b in zip(self.feature, self.threshold, self.le, self.gt)],
                "meta": self.meta}

    def save(self, path) -> None:
        Path(path).write_text(json.dumps(self.to_json(), indent=1) + "\n")

    def param(self) -> int:
        """The RTL parameter ``STUMPS``: stump m in bits 64m+63 : 64m as
        {feature u4, threshold s28, le s16, gt s16}; unused stumps all zero."""
        v = 0
        for m, (k, t, a, b) in enumerate(zip(self.feature, self.threshold, self.le, self.gt)):
            word = (int(k) << 60) | ((int(t) & ((1 << THR_W) - 1)) << 32) \
                | ((int(a) & 0xFFFF) << 16) | (int(b) & 0xFFFF)
            v |= word << (64 * m)
        return v


def load_model(path) -> Model:
    """Read a ``tarmac train-ground`` model file (JSON)."""
    d = json.loads(Path(path).read_text())
    if d.get("format") != "tarmac-texture" or d.get("window") != WIN or d.get("levels") != LEVELS:
        raise ValueError(f"{path}: not a tarmac-texture model of window {WIN}, {LEVELS} levels")
    st = d["stumps"]
    return Model([s["feature"] for s in st], [s["threshold"] for s in st],
                 [s["le"] for s in st], [s["gt"] for s in st], d.get("meta", {}))


def score(features: np.ndarray, model: Model) -> np.ndarray:
    """Summed stump weights of every feature vector (... x 8 or 10 -> ... int64)."""
    out = np.zeros(features.shape[:-1], np.int64)
    for k, t, a, b in zip(model.feature, model.threshold, model.le, model.gt):
        out += np.where(features[..., k] <= t, a, b)
    return out


def stream_mask(rgb: np.ndarray, model: Model) -> np.ndarray:
    """What the core emits, position by position: class of the window ending there (uint8)."""
    f, full = stream_features(rgb, model.cluster)
    return ((score(f, model) > 0) & full).astype(np.uint8)


def classify(rgb: np.ndarray, model: Model | None = None) -> np.ndarray:
    """Centred obstacle mask of an H x W x 3 uint8 image (uint8: 1 = obstacle, 0 = ground/border);
    ``model`` None: the built-in stumps (``default_model()``, the RTL's default)."""
    st = stream_mask(rgb, default_model() if model is None else model)
    out = np.zeros_like(st)
    h, w = st.shape
    if h > RADIUS and w > RADIUS:
        out[:h - RADIUS, :w - RADIUS] = st[RADIUS:, RADIUS:]
    return out


def centred_features(rgb: np.ndarray, cluster: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Features and full flag aligned with the pixels (as ``classify``'s mask)."""
    f, full = stream_features(rgb, cluster)
    fo = np.zeros_like(f)
    vo = np.zeros_like(full)
    h, w = full.shape
    if h > RADIUS and w > RADIUS:
        fo[:h - RADIUS, :w - RADIUS] = f[RADIUS:, RADIUS:]
        vo[:h - RADIUS, :w - RADIUS] = full[RADIUS:, RADIUS:]
    return fo, vo


def _hex(values, width: int) -> str:
    v = 0
    for i, x in enumerate(values):
        v |= (int(x) & ((1 << width) - 1)) << (width * i)
    return f"{width * len(values)}'h{v:x}"


def default_model() -> Model:
    """The model built into the RTL's default ``STUMPS`` (``src/tarmac/models/texture_default.json``)."""
    return load_model(Path(__file__).with_name("texture_default.json"))


def belt_model() -> Model:
    """The camera belt's stumps (``src/tarmac/models/texture_belt.json``: ``tarmac train-ground
    --weight cells`` on belt sequences, docs/belt.md); an RTL build takes them as ``STUMPS``."""
    return load_model(Path(__file__).with_name("texture_belt.json"))


def cluster_model() -> Model:
    """The default stumps of the RTL's ``CLUSTER = 1`` build (``CLUSTER_STUMPS``;
    ``src/tarmac/models/texture_cluster.json``: ``tarmac train-ground --cluster`` on belt
    sequences, see its ``meta``); they read shade and prominence."""
    return load_model(Path(__file__).with_name("texture_cluster.json"))


def sv_package(model: Model | None = None) -> str:
    """``rtl/texture/tarmac_texture_pkg.sv``: the tables and the default stumps (``model``,
    default ``default_model()``; the ``CLUSTER = 1`` build's: ``cluster_model()``)."""
    model = default_model() if model is None else model
    if model.cluster:
        raise ValueError("the default stumps read features 0 ... 7 (the CLUSTER = 0 build)")
    cmodel = cluster_model()
    lines = [
        "// SPDX-License-Identifier: Apache-2.0",
        "// Texture classifier tables: GENERATED by `python -m tarmac.models.texture --sv` from",
        "// tarmac.models.texture; do not edit (tests/models/test_texture_model.py checks it).",
        "// Entry i of a table is the field [W*i +: W] of its vector.",
        "/* verilator lint_off UNUSEDPARAM */",
        "package tarmac_texture_pkg;",
        f"  localparam int N_STUMPS = {MAX_STUMPS};",
        "  // XYZ/white matrix x 4096, entry 3 i + j: row X/Xn, Y, Z/Zn; column R, G, B",
        f"  localparam logic [13*9-1:0] MAT = {_hex(MAT.ravel(), 13)};",
        f"  localparam int L_K1 = {L_K1};",
        f"  localparam int L_K0 = {L_K0};",
        f"  localparam logic [12*256-1:0] GAMMA = {_hex(GAMMA, 12)};",
        f"  localparam logic [13*4096-1:0] FLUT = {_hex(FLUT, 13)};",
        f"  localparam logic [8*32-1:0] HLUT = {_hex(HLUT, 8)};",
        "  // GAMMA[v] * MAT[i, j] of input channel j (R, G, B): entry v = {row 2, row 1, row 0}, 24 bits each",
        *[f"  localparam logic [72*256-1:0] PROD{j} = {_hex([(int(PROD[v, j, 2]) << 48) | (int(PROD[v, j, 1]) << 24) | int(PROD[v, j, 0]) for v in range(256)], 72)};"
          for j in range(3)],
        "  // squares of 0 ... 63 (the pair terms s^2, d^2 and the halves of S1^2)",
        f"  localparam logic [12*64-1:0] SQ = {_hex(SQ, 12)};",
        "  // cubes and fourth powers of 0 ... 63 (the cluster variant's s^3, s^4)",
        f"  localparam logic [18*64-1:0] CUBE = {_hex(CUBE, 18)};",
        f"  localparam logic [24*64-1:0] QUAD = {_hex(QUAD, 24)};",
        f"  // default model: {model.meta.get('summary', 'see texture_default.json')}",
        f"  localparam logic [64*N_STUMPS-1:0] DEFAULT_STUMPS = 2048'h{model.param():0512x};",
        f"  // CLUSTER = 1 build's default: {cmodel.meta.get('summary', 'see texture_cluster.json')}",
        f"  localparam logic [64*N_STUMPS-1:0] CLUSTER_STUMPS = 2048'h{cmodel.param():0512x};",
        "endpackage",
        "/* verilator lint_on UNUSEDPARAM */",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    import sys

    if sys.argv[1:] == ["--sv"]:
        out = Path(__file__).resolve().parents[3] / "rtl" / "texture" / "tarmac_texture_pkg.sv"
        out.write_text(sv_package())
        print(f"wrote {out}")

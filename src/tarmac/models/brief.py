"""BRIEF descriptors (thesis §2.10.2, §4.7.4) and a Hamming matcher, bit-exact integers.

One seeded generator (:func:`pattern`) is the single source of the comparison pairs: the
model reads it directly and ``python -m tarmac.models.brief --sv OUT.sv`` writes the same
table as a SystemVerilog package for the RTL (``rtl/harris/tarmac_brief_pattern_pkg.sv``;
a test checks the committed file is up to date).

Descriptor of a point (x, y), ``n_bits`` = 256 or 128 (the 128-bit one is the first 128
pairs of the 256-bit pattern, so the two are consistent):

* smoothing: the 5x5 binomial ``[1 4 6 4 1]^T [1 4 6 4 1] / 256`` rounded
  (``(s + 128) >> 8``), as BRIEF smooths before comparing (Calonder et al. 2010);
* bit i = 1 when ``S(x + dx1_i, y + dy1_i) < S(x + dx2_i, y + dy2_i)``;
* pairs: isotropic Gaussian offsets of sigma = PATCH / 5 (BRIEF's G II), rounded, clipped
  to the patch radius (PATCH = 25: radius 12), a pair of equal points redrawn;
* only points whose patch and smoothing stay inside the frame get a descriptor
  (``RADIUS + 2`` pixels from every edge).

The descriptor as an integer has bit i = test i; as hex (``to_hex``) it is written most
significant digit first; as bytes (matching) bit i is bit i % 8 of byte i // 8.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numba import njit

SEED = 20120901  # fixed: changing it changes every descriptor and the RTL package
PATCH = 25
RADIUS = PATCH // 2
SMOOTH_RADIUS = 2
MARGIN = RADIUS + SMOOTH_RADIUS
N_BITS = (128, 256)


_PATTERNS: dict = {}


def pattern(n_bits: int = 256, seed: int = SEED) -> np.ndarray:
    """The comparison pairs, ``n_bits x 4`` int64: ``dx1, dy1, dx2, dy2``."""
    if n_bits not in N_BITS:
        raise ValueError(f"n_bits must be 128 or 256 (got {n_bits})")
    key = (n_bits, seed)
    if key not in _PATTERNS:  # drawn once per process (a copy each call: callers may write)
        _PATTERNS[key] = _draw_pattern(n_bits, seed)
    return _PATTERNS[key].copy()


def _draw_pattern(n_bits: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < 256:
        d = np.clip(np.rint(rng.normal(0.0, PATCH / 5.0, 4)), -RADIUS, RADIUS).astype(np.int64)
        if d[0] == d[2] and d[1] == d[3]:
            continue
        pairs.append(d)
    return np.array(pairs[:n_bits])


def smooth(img: np.ndarray) -> np.ndarray:
    """5x5 binomial smoothing, rounded, uint8 (the 2-px border keeps the input)."""
    img = np.asarray(img)
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError(f"expected an H x W uint8 image, got {img.dtype} {img.shape}")
    out = img.copy()
    h, w = img.shape
    if h < 5 or w < 5:
        return out
    _smooth(np.ascontiguousarray(img), out)
    return out


@njit(cache=True, nogil=True)
def _smooth(img, out):
    # the row pass of rows y-2 .. y+2 kept in a ring of five (sums < 2^16 * 16: int32), then the
    # column pass; the same integers as the separable formula, so the same rounding
    h, w = img.shape
    ring = np.zeros((5, w), np.int32)
    for y in range(h):
        r = ring[y % 5]
        row = img[y]
        for x in range(2, w - 2):
            r[x] = (np.int32(row[x - 2]) + row[x + 2]) + 4 * (np.int32(row[x - 1]) + row[x + 1]) + 6 * np.int32(row[x])
        if y >= 4:
            r0, r1, r2, r3, r4 = ring[(y - 4) % 5], ring[(y - 3) % 5], ring[(y - 2) % 5], ring[(y - 1) % 5], r
            o = out[y - 2]
            for x in range(2, w - 2):
                o[x] = ((r0[x] + r4[x]) + 4 * (r1[x] + r3[x]) + 6 * r2[x] + 128) >> 8


def describable(shape, xs, ys) -> np.ndarray:
    """Points of an H x W frame far enough from its border to have a descriptor."""
    h, w = shape[:2]
    xs = np.asarray(xs, np.int64)
    ys = np.asarray(ys, np.int64)
    return (xs >= MARGIN) & (ys >= MARGIN) & (xs < w - MARGIN) & (ys < h - MARGIN)


def describe(img: np.ndarray, xs, ys, n_bits: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Descriptors of points (xs, ys) of an 8-bit grey image.

    Returns ``(desc, ok)``: ``desc`` is N x n_bits/8 uint8 (bit i in byte i//8, bit i%8),
    ``ok`` marks the points far enough from the border to have one (others are all zero).
    """
    pat = pattern(n_bits)
    s = smooth(img)  # uint8: the tests compare it as it is (no widening copy of the frame)
    h, w = s.shape
    xs = np.asarray(xs, np.int64)
    ys = np.asarray(ys, np.int64)
    ok = describable((h, w), xs, ys)
    desc = np.zeros((len(xs), len(pat) // 8), np.uint8)
    # (only the describable points: a frame smaller than the patch has no index to stand in)
    _describe(s, xs, ys, ok, np.ascontiguousarray(pat), desc)
    return desc, ok


@njit(cache=True, nogil=True, boundscheck=False)
def _describe(s, xs, ys, ok, pat, desc):
    # bit i of point k = S(x + dx1, y + dy1) < S(x + dx2, y + dy2), packed as bit i % 8 of
    # byte i // 8 (np.packbits' little bit order): the tests of the pattern, one loop
    for k in range(xs.shape[0]):
        if not ok[k]:
            continue
        x, y = xs[k], ys[k]
        for i in range(pat.shape[0]):
            if s[y + pat[i, 1], x + pat[i, 0]] < s[y + pat[i, 3], x + pat[i, 2]]:
                desc[k, i >> 3] |= np.uint8(1 << (i & 7))


def to_hex(desc_row: np.ndarray) -> str:
    """A descriptor (bytes) as hex, most significant digit first (bit 0 = last digit's LSB)."""
    return bytes(desc_row[::-1]).hex()


def hamming(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """All pairwise Hamming distances (N1 x N2 int64) between two sets of descriptors."""
    a = np.ascontiguousarray(d1).view(np.uint64) if d1.shape[1] % 8 == 0 else d1
    b = np.ascontiguousarray(d2).view(np.uint64) if d2.shape[1] % 8 == 0 else d2
    return np.bitwise_count(a[:, None, :] ^ b[None, :, :]).sum(axis=2).astype(np.int64)


def match(d1: np.ndarray, d2: np.ndarray, max_distance: int | None = None,
          cross_check: bool = True) -> np.ndarray:
    """Nearest-neighbour matches by Hamming distance: M x 3 int64 (i1, i2, distance).

    With ``cross_check`` a pair is kept only when each is the other's nearest (as OpenCV's
    ``BFMatcher(NORM_HAMMING, crossCheck=True)``); ``max_distance`` drops weaker matches.
    Ties go to the lowest index.
    """
    if len(d1) == 0 or len(d2) == 0:
        return np.zeros((0, 3), np.int64)
    dist = hamming(d1, d2)
    j = dist.argmin(axis=1)
    i = np.arange(len(d1))
    keep = np.ones(len(d1), bool)
    if cross_check:
        keep &= dist.argmin(axis=0)[j] == i
    d = dist[i, j]
    if max_distance is not None:
        keep &= d <= max_distance
    return np.stack([i[keep], j[keep], d[keep]], axis=1)


def sv_package(seed: int = SEED) -> str:
    """The pattern as the SystemVerilog package the RTL includes (generated text).

    Each offset is a 5-bit two's-complement field (|d| <= 12) of a flat vector, pair i in bits
    [5i +: 5]: flat packed constants read the same in Verilator and in Yosys (which rejects
    unpacked array parameters).
    """
    pat = pattern(256, seed)
    lines = [
        "// SPDX-License-Identifier: Apache-2.0",
        "// BRIEF comparison pairs: GENERATED by `python -m tarmac.models.brief --sv` from",
        f"// tarmac.models.brief.pattern(seed={seed}); do not edit (tests/models/test_brief.py checks it).",
        "// Pair i compares S(x + DX1[i], y + DY1[i]) < S(x + DX2[i], y + DY2[i]), each offset the",
        "// signed 5-bit field [5i +: 5] of its vector; the 128-bit descriptor uses pairs 0 ... 127.",
        "// A table: each user reads the entries it needs, so unused ones are not a defect.",
        "/* verilator lint_off UNUSEDPARAM */",
        "package tarmac_brief_pattern_pkg;",
        f"  localparam int PATCH   = {PATCH};",
        f"  localparam int RADIUS  = {RADIUS};",
        "  localparam int N_PAIRS = 256;",
    ]
    for k, name in enumerate(("DX1", "DY1", "DX2", "DY2")):
        word = 0
        for i, v in enumerate(pat[:, k]):
            word |= (int(v) & 0x1F) << (5 * i)
        lines.append(f"  localparam logic [5*N_PAIRS-1:0] {name} = 1280'h{word:0320x};")
    lines.append("endpackage")
    lines.append("/* verilator lint_on UNUSEDPARAM */")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="write the BRIEF pattern as a SystemVerilog package")
    ap.add_argument("--sv", type=Path, required=True, help="output .sv file")
    args = ap.parse_args(argv)
    args.sv.write_text(sv_package())
    return 0


if __name__ == "__main__":
    sys.exit(main())

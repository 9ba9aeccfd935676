"""tarmac.png: the fast PNG reader gives OpenCV's arrays, and refuses damaged files."""

from __future__ import annotations

import struct
import zlib

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.png import decode_png_bytes


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
    return np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))


def _encode(img: np.ndarray, colour: int, extra: bytes = b"") -> bytes:
    """A PNG of ``img`` (samples in file order: RGB, big-endian 16-bit) whose rows use the
    five filter types in turn (an encoder picks them by a heuristic: this covers each)."""
    h, w = img.shape[:2]
    depth = 16 if img.dtype == np.uint16 else 8
    rows = (img.astype(">u2") if depth == 16 else img).reshape(h, -1).view(np.uint8).astype(np.int32)
    ch = 1 if img.ndim == 2 else img.shape[2]
    bpp = ch * depth // 8
    out = bytearray()
    for y in range(h):
        f = y % 5
        cur = rows[y]
        prev = rows[y - 1] if y else np.zeros_like(cur)
        left = np.r_[np.zeros(bpp, np.int32), cur[:-bpp]]
        upleft = np.r_[np.zeros(bpp, np.int32), prev[:-bpp]]
        pred = [np.zeros_like(cur), left, prev, (left + prev) >> 1, _paeth(left, prev, upleft)][f]
        out += bytes([f]) + ((cur - pred) & 255).astype(np.uint8).tobytes()
    ihdr = struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr) + extra + _chunk(b"IDAT", zlib.compress(bytes(out), 6))
            + _chunk(b"IEND", b""))


def _cv(data: bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)


@pytest.mark.parametrize("dtype,ch", [(np.uint8, 1), (np.uint8, 3), (np.uint8, 4), (np.uint16, 1), (np.uint16, 3)])
def test_every_filter_equals_opencv(dtype, ch):
    rng = np.random.default_rng(ch)
    top = 65536 if dtype == np.uint16 else 256
    shape = (23, 17) if ch == 1 else (23, 17, ch)
    # a smooth ramp plus noise: the predictors see both small and wrapping differences
    base = (np.arange(23)[:, None] * 37 + np.arange(17)[None, :] * 11) % top
    img = ((base.reshape(23, 17, *([1] * (ch > 1))) + rng.integers(0, top // 4, shape)) % top).astype(dtype)
    data = _encode(img, {1: 0, 3: 2, 4: 6}[ch], extra=_chunk(b"tEXt", b"Comment\x00tarmac"))
    got, ref = decode_png_bytes(data), _cv(data)
    assert got is not None
    assert got.dtype == ref.dtype and got.shape == ref.shape
    assert np.array_equal(got, ref)
    # and the file order is what was stored (OpenCV's BGR order from RGB)
    want = img if ch == 1 else img[..., [2, 1, 0] + ([3] if ch == 4 else [])]
    assert np.array_equal(got, want)



@pytest.mark.parametrize("dtype,ch", [(np.uint8, 1), (np.uint8, 3), (np.uint8, 4), (np.uint16, 1), (np.uint16, 3)])
def test_rgb_order_and_into_a_window(dtype, ch):
    """``rgb=True`` gives the file's samples; ``out`` (a window of a larger frame) is filled
    with them and returned, the frame beyond it untouched; an ``out`` of another shape or
    dtype is ignored (a new array is returned)."""
    rng = np.random.default_rng(10 + ch)
    top = 65536 if dtype == np.uint16 else 256
    shape = (19, 13) if ch == 1 else (19, 13, ch)
    img = rng.integers(0, top, shape).astype(dtype)
    data = _encode(img, {1: 0, 3: 2, 4: 6}[ch])
    got = decode_png_bytes(data, rgb=True)
    assert got.dtype == img.dtype and np.array_equal(got, img)
    big = np.full((24, 20) + shape[2:], 7, dtype)
    win = big[:19, :13]
    assert decode_png_bytes(data, rgb=True, out=win) is win
    assert np.array_equal(win, img)
    rest = big.copy()
    rest[:19, :13] = 7
    assert np.all(rest == 7)  # nothing written beyond the window
    # BGR into a window: OpenCV's array, written there
    win2 = np.zeros((24, 20) + shape[2:], dtype)[:19, :13]
    assert np.array_equal(decode_png_bytes(data, out=win2), _cv(data))
    assert np.array_equal(win2, _cv(data))
    other = np.zeros((19, 14) + shape[2:], dtype)
    got = decode_png_bytes(data, rgb=True, out=other)
    assert got is not other and np.array_equal(got, img) and not other.any()
    frozen = np.zeros(shape, dtype)
    frozen.flags.writeable = False
    got = decode_png_bytes(data, rgb=True, out=frozen)
    assert got is not frozen and np.array_equal(got, img) and not frozen.any()
    # every other column: an 8-bit grey window takes the rows through its strides; in the others a
    # pixel's bytes are not contiguous, so the window is refused (a new array)
    strided = np.zeros((19, 26) + shape[2:], dtype)[:, ::2]
    got = decode_png_bytes(data, rgb=True, out=strided)
    assert np.array_equal(got, img)
    takes = ch == 1 and dtype == np.uint8
    assert (got is strided) == takes
    assert np.array_equal(strided, img) == takes


def test_one_idat_and_many_give_the_same(tmp_path):
    """The single-IDAT path (its view inflated) and the joined chunks of a split stream."""
    img = np.random.default_rng(3).integers(0, 256, (16, 21, 3)).astype(np.uint8)
    one = _encode(img, 2)
    # split the IDAT body into three chunks
    pos = one.index(b"IDAT") - 4
    n = struct.unpack_from(">I", one, pos)[0]
    body = one[pos + 8:pos + 8 + n]
    parts = [body[:5], body[5:40], body[40:]]
    split = one[:pos] + b"".join(_chunk(b"IDAT", b) for b in parts) + one[pos + 12 + n:]
    assert np.array_equal(decode_png_bytes(one), decode_png_bytes(split))
    assert np.array_equal(decode_png_bytes(split), _cv(split))

def test_opencv_written_files(tmp_path):
    rng = np.random.default_rng(0)
    for img in (rng.integers(0, 65536, (30, 41), dtype=np.uint16), rng.integers(0, 256, (30, 41, 3), dtype=np.uint8),
                np.tile(np.arange(41, dtype=np.uint8), (30, 1))):
        p = tmp_path / "a.png"
        assert cv2.imwrite(str(p), img)
        assert np.array_equal(decode_png_bytes(p.read_bytes()), img)


def test_damaged_files_are_refused():
    img = np.arange(20 * 30, dtype=np.uint16).reshape(20, 30)
    data = _encode(img, 0)
    with pytest.raises(TarmacError, match="chunk IDAT runs past the end"):
        decode_png_bytes(data[: len(data) // 2])
    with pytest.raises(TarmacError, match="no IEND"):
        decode_png_bytes(data[:-12])  # cut before the IEND chunk
    bad = bytearray(data)
    bad[60] ^= 0xFF  # inside IDAT: its CRC no longer matches
    with pytest.raises(TarmacError, match="CRC of chunk IDAT"):
        decode_png_bytes(bytes(bad))
    # compressed data damaged with a CRC that matches it: the zlib stream is refused
    raw = zlib.compress(bytes(20 * 61))
    short = raw[: len(raw) - 8]
    png = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", 30, 20, 16, 0, 0, 0, 0))
           + _chunk(b"IDAT", short) + _chunk(b"IEND", b""))
    with pytest.raises(TarmacError, match="does not inflate"):
        decode_png_bytes(png)
    # the wrong number of rows inflated
    png = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", 30, 21, 16, 0, 0, 0, 0))
           + _chunk(b"IDAT", raw) + _chunk(b"IEND", b""))
    with pytest.raises(TarmacError, match="does not inflate"):
        decode_png_bytes(png)
    # an unknown filter type
    rows = bytearray(20 * 61)
    rows[61 * 3] = 7
    png = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", 30, 20, 16, 0, 0, 0, 0))
           + _chunk(b"IDAT", zlib.compress(bytes(rows))) + _chunk(b"IEND", b""))
    with pytest.raises(TarmacError, match="row 3 has an unknown filter"):
        decode_png_bytes(png)


def test_other_pngs_are_left_to_opencv():
    img = np.zeros((4, 5), np.uint8)
    assert decode_png_bytes(b"not a png") is None
    assert decode_png_bytes(b"") is None
    # transparency, interlacing, grey + alpha: OpenCV's rules apply
    assert decode_png_bytes(_encode(img, 0, extra=_chunk(b"tRNS", b"\x00\x00"))) is None
    p = bytearray(_encode(img, 0))
    p[8 + 8 + 12] = 1  # interlace method 1 (the CRC is checked first: recompute it)
    p[8 + 8 + 13:8 + 8 + 17] = struct.pack(">I", zlib.crc32(bytes(p[8 + 4:8 + 8 + 13])))
    assert decode_png_bytes(bytes(p)) is None
    assert decode_png_bytes(_encode(np.zeros((4, 5, 2), np.uint8), 4)) is None


def test_sequence_frames_read_through_it(tmp_path):
    """A sequence's reader (tarmac.scene.sequence.files.decode_png) gives OpenCV's arrays."""
    from tarmac.scene.sequence.files import decode_png

    rng = np.random.default_rng(1)
    for name, img in (("ir.png", rng.integers(0, 65536, (48, 64), dtype=np.uint16)),
                      ("vis.png", rng.integers(0, 256, (36, 48, 3), dtype=np.uint8))):
        p = tmp_path / name
        assert cv2.imwrite(str(p), img)
        got = decode_png(p, tmp_path)
        assert got.dtype == img.dtype and np.array_equal(got, cv2.imread(str(p), cv2.IMREAD_UNCHANGED))
    with pytest.raises(TarmacError, match="corrupt PNG"):
        (tmp_path / "cut.png").write_bytes((tmp_path / "ir.png").read_bytes()[:200])
        decode_png(tmp_path / "cut.png", tmp_path)

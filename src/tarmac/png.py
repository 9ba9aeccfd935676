"""A fast reader of the plain PNG files a sequence stores, with OpenCV's result.

A full-size frame pair of a sequence (IR 1024x768 16-bit grey + visible 960x720 RGB) took
24 ms of CPU to decode with ``cv2.imdecode`` (libpng + zlib), a third of the ``tarmac run``
frame's stages. Most of it is zlib's inflate; libdeflate (the ``deflate`` package) inflates
the same data in about two thirds of the time, and the PNG row filters (PNG spec. §9) are
undone here in a Numba kernel that releases the GIL (so does libdeflate).

:func:`decode_png_bytes` takes the files a sequence writes — not interlaced, 8- or 16-bit
grey, RGB or RGBA, and only the chunks IHDR, IDAT, IEND and ancillary chunks that do not
change the samples (pHYs, text, time) — and returns exactly what
``cv2.imdecode(data, cv2.IMREAD_UNCHANGED)`` returns for them (BGR / BGRA channel order,
native-endian 16-bit samples: tested). Every chunk's CRC, the zlib stream's Adler-32 and the
exact size of the inflated data are checked, so a damaged file is refused, not filled in. Any
other PNG (palette, low bit depths, transparency or colour chunks, interlacing) returns None:
the caller then decodes it with OpenCV.
"""

from __future__ import annotations

import struct
import sys

import cv2
import numpy as np
from numba import njit

from tarmac.errors import TarmacError

SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Ancillary chunks that do not change the decoded samples (what OpenCV gives ignores them).
_HARMLESS = {b"pHYs", b"tEXt", b"zTXt", b"iTXt", b"tIME"}
#: Colour type -> channels (0 grey, 2 RGB, 6 RGBA).
_CHANNELS = {0: 1, 2: 3, 6: 4}


@njit(cache=True, nogil=True, boundscheck=False)
def _unfilter(raw, h, stride, bpp, out):
    # raw: h rows of (filter byte, stride bytes); out: h x stride reconstructed bytes (PNG §9.2-9.4,
    # the Paeth predictor of §9.4). Returns the first row with an unknown filter type, or -1.
    # Byte arithmetic is modulo 256: uint8 wraps.
    for y in range(h):
        o = y * (stride + 1) + 1
        f = raw[o - 1]
        cur = out[y]
        if f == 0:
            for x in range(stride):
                cur[x] = raw[o + x]
        elif f == 1 and bpp == 3:
            # the three running sums in registers (the loop carries them: no store-to-load
            # wait; 3x the speed of the general form on an RGB frame)
            src = raw[o:o + stride]
            a0, a1, a2 = np.uint32(0), np.uint32(0), np.uint32(0)
            for p in range(stride // 3):
                x = 3 * p
                a0 = (a0 + src[x]) & np.uint32(255)
                a1 = (a1 + src[x + 1]) & np.uint32(255)
                a2 = (a2 + src[x + 2]) & np.uint32(255)
                cur[x] = a0
                cur[x + 1] = a1
                cur[x + 2] = a2
        elif f == 1:
            for x in range(bpp):
                cur[x] = raw[o + x]
            for x in range(bpp, stride):
                cur[x] = raw[o + x] + cur[x - bpp]
        elif f == 2:
            if y == 0:
                for x in range(stride):
                    cur[x] = raw[o + x]
            else:
                prev = out[y - 1]
                src = raw[o:o + stride]
                for x in range(stride):
                    cur[x] = src[x] + prev[x]
        elif f == 3:
            for x in range(stride):
                a = np.int32(cur[x - bpp]) if x >= bpp else np.int32(0)
                b = np.int32(out[y - 1, x]) if y > 0 else np.int32(0)
                cur[x] = np.uint8((np.int32(raw[o + x]) + ((a + b) >> 1)) & 255)
        elif f == 4:
            for x in range(stride):
                a = np.int32(cur[x - bpp]) if x >= bpp else np.int32(0)
                b = np.int32(out[y - 1, x]) if y > 0 else np.int32(0)
                c = np.int32(out[y - 1, x - bpp]) if (y > 0 and x >= bpp) else np.int32(0)
                p = a + b - c
                pa = abs(p - a)
                pb = abs(p - b)
                pc = abs(p - c)
                pr = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
                cur[x] = np.uint8((np.int32(raw[o + x]) + pr) & 255)
        else:
            return y
    return -1


def decode_png_bytes(data, *, rgb: bool = False, out: np.ndarray | None = None) -> np.ndarray | None:
    """The image of a plain PNG file's bytes as ``cv2.imdecode(..., IMREAD_UNCHANGED)`` gives
    it, or None when the file is a PNG this reader leaves to OpenCV (see the module).

    ``rgb``: colour samples in the file's order (RGB / RGBA) instead of OpenCV's BGR / BGRA, so
    a caller that works in RGB converts nothing. ``out``: an array the rows are written into
    when it has the image's shape and dtype (it may be a window of a larger frame, e.g. the
    top-left of a padded frame; it is then returned); otherwise ignored (the caller tells by
    ``result is out``). The 16-bit samples are put in native order in place (no second array).

    Raises
    ------
    TarmacError
        A PNG it reads that is damaged: a bad CRC, a truncated chunk or zlib stream, inflated
        data of the wrong size, an unknown row filter, no IEND (the message says which; the
        caller names the file).
    """
    import deflate

    buf = memoryview(data).cast("B")  # the chunks as views: no copy of the image data
    if bytes(buf[:8]) != SIGNATURE:
        return None
    pos, n = 8, len(buf)
    ihdr, idat, ended = None, [], False
    while pos + 12 <= n:
        length, kind = struct.unpack_from(">I4s", buf, pos)
        end = pos + 12 + length
        if end > n:
            raise TarmacError(f"chunk {kind.decode(errors='replace')} runs past the end of the file")
        body = buf[pos + 8:pos + 8 + length]
        crc = struct.unpack_from(">I", buf, pos + 8 + length)[0]
        if deflate.crc32(buf[pos + 4:pos + 8 + length]) != crc:
            raise TarmacError(f"the CRC of chunk {kind.decode(errors='replace')} does not match")
        pos = end
        if kind == b"IHDR":
            if length != 13:
                raise TarmacError(f"an IHDR of {length} bytes")
            ihdr = struct.unpack(">IIBBBBB", bytes(body))
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            ended = True
            break
        elif kind not in _HARMLESS:
            return None  # PLTE, tRNS, sBIT, gAMA, iCCP, ...: OpenCV's rules
    if not ended:
        raise TarmacError("no IEND chunk (truncated)")
    if ihdr is None or not idat:
        raise TarmacError("no IHDR or no IDAT chunk")
    w, h, depth, colour, comp, filt, interlace = ihdr
    if colour not in _CHANNELS or depth not in (8, 16) or comp or filt or interlace or not w or not h:
        return None
    ch = _CHANNELS[colour]
    bpp = ch * depth // 8
    stride = w * bpp
    try:
        size = h * (stride + 1)
        # one IDAT (what the sequence writer makes): its view inflated, no copy of the stream
        raw = deflate.zlib_decompress(idat[0] if len(idat) == 1 else b"".join(idat), size)
        if len(raw) != size:  # fewer bytes: the wrapper returns what the stream held
            raise deflate.DeflateError("short")
    except deflate.DeflateError:
        raise TarmacError(f"the image data does not inflate to {h} rows of {w} pixels "
                          "(truncated or damaged)") from None
    shape = (h, w) if ch == 1 else (h, w, ch)
    dtype = np.dtype(np.uint16 if depth == 16 else np.uint8)
    convert = ch > 1 and not rgb  # to OpenCV's BGR / BGRA after the rows
    fits = out is not None and out.shape == shape and out.dtype == dtype and out.flags.writeable
    img = out if (fits and not convert) else None
    rows = None
    if img is not None:
        # the window's rows as bytes (a view; a window whose rows are not contiguous is refused)
        try:
            rows = img.view(np.uint8).reshape(h, stride)
        except ValueError:
            rows = None
        if rows is None or not np.may_share_memory(rows, img):
            img, rows = None, None
    if img is None:
        img = np.empty(shape, dtype)
        rows = img.view(np.uint8).reshape(h, stride)
    bad = _unfilter(np.frombuffer(raw, np.uint8), h, stride, bpp, rows)
    if bad >= 0:
        raise TarmacError(f"row {bad} has an unknown filter type")
    if depth == 16 and sys.byteorder == "little":
        img.byteswap(inplace=True)  # the file's big-endian samples, in place
    if not convert:
        return img
    # OpenCV's order: BGR / BGRA
    code = cv2.COLOR_RGB2BGR if ch == 3 else cv2.COLOR_RGBA2BGRA
    if fits:
        return cv2.cvtColor(img, code, dst=out) if out.flags.c_contiguous else _assign(out, cv2.cvtColor(img, code))
    return cv2.cvtColor(img, code)


def _assign(out, img):
    out[...] = img
    return out

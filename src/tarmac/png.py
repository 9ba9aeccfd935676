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


def decode_png_bytes(data) -> np.ndarray | None:
    """The image of a plain PNG file's bytes as ``cv2.imdecode(..., IMREAD_UNCHANGED)`` gives
    it, or None when the file is a PNG this reader leaves to OpenCV (see the module).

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
        raw = deflate.zlib_decompress(b"".join(idat), size)
        if len(raw) != size:  # fewer bytes: the wrapper returns what the stream held
            raise deflate.DeflateError("short")
    except deflate.DeflateError:
        raise TarmacError(f"the image data does not inflate to {h} rows of {w} pixels "
                          "(truncated or damaged)") from None
    out = np.empty((h, stride), np.uint8)
    bad = _unfilter(np.frombuffer(raw, np.uint8), h, stride, bpp, out)
    if bad >= 0:
        raise TarmacError(f"row {bad} has an unknown filter type")
    img = out.view(">u2").astype(np.uint16) if depth == 16 else out
    img = img.reshape(h, w, ch)
    if ch == 1:
        return img.reshape(h, w)
    # OpenCV's order: BGR / BGRA
    return cv2.cvtColor(img, cv2.COLOR_RGB2BGR if ch == 3 else cv2.COLOR_RGBA2BGRA)

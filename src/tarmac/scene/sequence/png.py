"""Lossless PNG encoding of the sequence writer's frames and truth maps: rows filtered with
NumPy, deflated with ISA-L (``isal``, Intel's deflate: 3-4x faster than zlib on these noisy
frames, a standard zlib stream) or, where ``isal`` is missing, Python's zlib.

The file is plain PNG (ISO/IEC 15948): signature, ``IHDR``, one ``IDAT``, ``IEND``, no
ancillary chunks (no time stamp), one filter type for every row. Any PNG decoder reads back
exactly the array given (``tests/scene/test_sequence_format.py`` decodes with OpenCV and
Pillow); deterministic for a given deflate library.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from tarmac.errors import TarmacError
from tarmac.png import SIGNATURE  # the decoder's: one copy of the format's constants

try:  # ISA-L: standard deflate streams, much faster than zlib at its low levels
    from isal import isal_zlib as _isal
except ImportError:  # pragma: no cover - isal is a dependency; keep writing without it
    _isal = None

#: PNG filter types (ISO/IEC 15948, 9.2).
FILTER_NONE, FILTER_SUB, FILTER_UP = 0, 1, 2


def deflate_backend() -> str:
    """Which deflate the writer uses: ``"isal"`` or ``"zlib"``."""
    return "isal" if _isal is not None else "zlib"


def zlib_stream(data, level: int) -> bytes:
    """A zlib stream (RFC 1950) of ``data``: ISA-L at ``level`` (0-3), else zlib at ``level + 1``
    (both release the GIL while compressing)."""
    if _isal is not None:
        return _isal.compress(data, level)
    return zlib.compress(data, level + 1)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(data, zlib.crc32(kind)))


def filtered_rows(img: np.ndarray, filter_type: int, *, bgr: bool = False) -> np.ndarray:
    """The PNG scanlines of ``img`` (uint8/uint16, (H, W) grey or (H, W, 3) colour; ``bgr``:
    OpenCV's channel order, stored as PNG's RGB), each led by its filter byte: (H, 1 + row bytes)."""
    a = np.asarray(img)
    if a.dtype not in (np.uint8, np.uint16) or a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] != 3):
        raise TarmacError(f"PNG: need uint8/uint16 (H, W) or (H, W, 3) (got {a.dtype} {a.shape})")
    if a.ndim == 3 and bgr:
        a = a[:, :, ::-1]
    H = a.shape[0]
    if a.dtype == np.uint16:
        a = a.astype(">u2")  # PNG samples are big-endian
    raw = np.ascontiguousarray(a).view(np.uint8).reshape(H, -1)
    bpp = (3 if a.ndim == 3 else 1) * a.dtype.itemsize  # bytes per complete pixel
    out = np.empty((H, raw.shape[1] + 1), np.uint8)
    out[:, 0] = filter_type
    body = out[:, 1:]
    if filter_type == FILTER_NONE:
        body[...] = raw
    elif filter_type == FILTER_SUB:
        body[:, :bpp] = raw[:, :bpp]
        np.subtract(raw[:, bpp:], raw[:, :-bpp], out=body[:, bpp:])
    elif filter_type == FILTER_UP:
        body[0] = raw[0]
        np.subtract(raw[1:], raw[:-1], out=body[1:])
    else:
        raise TarmacError(f"PNG: unsupported filter type {filter_type}")
    return out


def png_bytes(img: np.ndarray, filter_type: int, level: int, *, bgr: bool = False) -> bytes:
    """PNG file bytes of ``img`` (see :func:`filtered_rows`), deflate ``level`` 0-3 (:func:`zlib_stream`)."""
    a = np.asarray(img)
    rows = filtered_rows(a, filter_type, bgr=bgr)
    H, W = a.shape[:2]
    ihdr = struct.pack(">IIBBBBB", W, H, 8 * a.dtype.itemsize, 2 if a.ndim == 3 else 0, 0, 0, 0)
    return SIGNATURE + _chunk(b"IHDR", ihdr) + _chunk(b"IDAT", zlib_stream(rows, level)) + _chunk(b"IEND", b"")

"""The one checked image reader and writer of every command.

``cv2.imread`` accepts damaged files silently in one case that matters: a truncated or
corrupt JPEG decodes to a full-size image whose missing part is filler (libjpeg only prints
"Premature end of JPEG file" on the process's stderr). A user would then get exit 0 and an
output built on invented pixels. Here every file is decoded from bytes with the decoder's
own diagnostics captured; a JPEG without its end-of-image marker, or one the decoder
calls corrupt, is refused, and so is anything OpenCV cannot decode at all (PNG and TIFF
decoders already fail on truncation). Nothing is written when reading fails.

Readers by sample format:

* :func:`read_image` — 8-bit mono or RGB (the remap, warp, fusion inputs);
* :func:`read_mono16` — 16-bit single-channel PNG or TIFF (raw thermal frames);
* :func:`decode_image` — any depth and layout, as OpenCV gives it (BGR order).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError

#: Phrases libjpeg prints for data it could not decode (it then fills in and returns).
_JPEG_DAMAGE = ("Premature end of JPEG file", "Corrupt JPEG data", "Bogus marker",
                "Invalid JPEG file structure", "Unsupported marker")

# fd 2 is process-wide: two threads capturing it at once would steal each other's text.
_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Collect what C code writes on file descriptor 2 while the block runs."""
    out: list[str] = []
    with _STDERR_LOCK, tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            saved = os.dup(2)
        except OSError:  # no stderr at all (a daemon): nothing to capture
            yield out
            return
        try:
            os.dup2(tmp.fileno(), 2)
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", errors="replace"))


def _is_jpeg(data: np.ndarray) -> bool:
    return data.size >= 3 and data[0] == 0xFF and data[1] == 0xD8 and data[2] == 0xFF


def _jpeg_has_end(buf: bytes) -> bool:
    """An end-of-image marker after the last start-of-scan (entropy data cannot hold FFD9)."""
    sos = buf.rfind(b"\xff\xda")
    return sos >= 0 and buf.find(b"\xff\xd9", sos + 2) >= 0


def decode_image(path: str | Path, flags: int = cv2.IMREAD_UNCHANGED) -> np.ndarray:
    """Decode an image file as OpenCV does (BGR order), refusing missing or damaged files.

    Raises
    ------
    TarmacError
        The file does not exist, cannot be read, is not an image, or is truncated/corrupt.
    """
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"image {path} does not exist")
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise TarmacError(f"image {path} could not be read: {exc.strerror or exc}") from None
    if data.size == 0:
        raise TarmacError(f"image {path} is empty (0 bytes)")
    jpeg = _is_jpeg(data)
    if jpeg and not _jpeg_has_end(data.tobytes()):
        raise TarmacError(f"image {path} is a truncated JPEG ({data.size} bytes, no end-of-image "
                          "marker after its last scan)")
    with _captured_stderr() as said:
        try:
            img = cv2.imdecode(data, flags)
        except cv2.error as exc:
            img = None
            said.append(exc.msg)
    text = "".join(said)
    if jpeg:
        damage = next((p for p in _JPEG_DAMAGE if p in text), None)
        if damage:
            raise TarmacError(f"image {path} is a corrupt JPEG (decoder: {damage!r})")
    if img is None or img.size == 0:
        raise TarmacError(f"image {path} could not be read (not an image, truncated or corrupt)")
    return img


def read_image(path: str | Path) -> np.ndarray:
    """Read an 8-bit image: H×W (grayscale) or H×W×3 **RGB** (colour; alpha dropped).

    Raises
    ------
    TarmacError
        Missing, unreadable or damaged file, or a sample depth other than 8 bits.
    """
    path = Path(path)
    img = decode_image(path, cv2.IMREAD_UNCHANGED)
    if img.dtype != np.uint8:
        raise TarmacError(f"image {path} has {img.dtype} samples; expected 8-bit mono or RGB")
    if img.ndim == 3:
        if img.shape[2] == 1:
            img = img[:, :, 0]
        elif img.shape[2] == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        elif img.shape[2] == 4:
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
        else:
            raise TarmacError(f"image {path} has {img.shape[2]} channels; expected 1, 3 or 4")
    return np.ascontiguousarray(img)


def read_mono16(path: str | Path) -> np.ndarray:
    """Read a 16-bit single-channel image (PNG or TIFF): H×W uint16.

    Raises
    ------
    TarmacError
        Missing or damaged file, 8-bit samples, or more than one channel.
    """
    path = Path(path)
    img = decode_image(path, cv2.IMREAD_UNCHANGED)
    if img.ndim == 3 and img.shape[2] > 1:
        raise TarmacError(f"image {path} has {img.shape[2]} channels; expected one 16-bit channel")
    if img.dtype != np.uint16:
        raise TarmacError(f"image {path} has {img.dtype} samples; expected 16-bit (uint16)")
    return np.ascontiguousarray(img.reshape(img.shape[:2]))


def write_image(path: str | Path, img: np.ndarray) -> None:
    """Write a grayscale or RGB image (format from the file extension; 16-bit mono kept)."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    data = cv2.cvtColor(img, cv2.COLOR_RGB2BGR) if img.ndim == 3 else img
    try:
        ok = cv2.imwrite(str(path), data)
    except cv2.error as exc:
        raise TarmacError(f"cannot write {path}: {exc.msg.strip()}") from None
    if not ok:
        raise TarmacError(f"cannot write {path} (unknown image extension, or the folder is not writable)")

"""Reading and writing the 8-bit images the remap commands work on."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError


def decode_image(path: str | Path, flags: int = cv2.IMREAD_UNCHANGED) -> np.ndarray:
    """``cv2.imread`` that raises TarmacError for a missing, unreadable or corrupt file."""
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"image {path} does not exist")
    img = cv2.imread(str(path), flags)
    if img is None or img.size == 0:
        raise TarmacError(f"image {path} could not be read (not an image, or corrupt)")
    return img


def read_image(path: str | Path) -> np.ndarray:
    """Read an 8-bit image: H×W (grayscale) or H×W×3 **RGB** (colour; alpha dropped).

    Raises
    ------
    TarmacError
        Missing, unreadable or corrupt file, or a sample depth other than 8 bits.
    """
    path = Path(path)
    img = decode_image(path, cv2.IMREAD_UNCHANGED)
    if img.dtype != np.uint8:
        raise TarmacError(f"image {path} has {img.dtype} samples; the remap core takes 8-bit mono or RGB")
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


def write_image(path: str | Path, img: np.ndarray) -> None:
    """Write a grayscale or RGB image (format from the file extension)."""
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


def side_by_side(images, labels) -> np.ndarray:
    """RGB picture of ``images`` next to each other with a label on each."""
    panels = []
    for img, text in zip(images, labels):
        p = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB) if img.ndim == 2 else img.copy()
        cv2.putText(p, text, (10, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 0), 4, cv2.LINE_AA)
        cv2.putText(p, text, (10, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
        panels.append(p)
        panels.append(np.full((p.shape[0], 6, 3), 255, np.uint8))
    return np.hstack(panels[:-1])


def check_size(img: np.ndarray, cal, image_name, cal_name) -> None:
    """The image must have the calibration's size (the table is made for that size)."""
    h, w = img.shape[:2]
    if (w, h) != tuple(cal.image_size):
        raise TarmacError(
            f"image {image_name} is {w}x{h} but calibration {cal_name} is for {cal.width}x{cal.height} images"
        )

"""Pictures and size checks for the remap commands (decoding: :mod:`tarmac.images`)."""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.errors import TarmacError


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

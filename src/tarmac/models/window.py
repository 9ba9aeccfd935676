"""k x k neighbourhoods of every pixel, with a stated border rule (vectorised NumPy).

The windowed cores (3 x 3 box, Sobel, Harris, census) compute on the k x k window centred on
each pixel. Near the frame's edge some of its taps fall outside; the rule that fills them is
part of each core's bit-exact arithmetic, so it is named here once:

* ``"replicate"``: the nearest edge pixel (OpenCV ``BORDER_REPLICATE``, ``aaa|abcd|ddd``);
* ``"reflect101"``: mirrored without repeating the edge (OpenCV's default,
  ``dcb|abcd|cba``);
* ``"zero"``: 0; ``"constant"`` with ``value``: that value.

A streaming core sees rows above the current one through ``tarmac_line_buffer``
(:mod:`tarmac.models.line_buffer`) and must itself produce the taps its rule asks for
where ``rows_valid`` says a row is not part of the frame.
"""

from __future__ import annotations

import numpy as np

BORDERS = ("replicate", "reflect101", "zero", "constant")

_PAD_MODE = {"replicate": "edge", "reflect101": "reflect", "zero": "constant",
             "constant": "constant"}


def pad(img: np.ndarray, r: int, border: str = "replicate", value: int = 0) -> np.ndarray:
    """Pad the first two axes of ``img`` by ``r`` on every side with a border rule."""
    if border not in BORDERS:
        raise ValueError(f"border must be one of {BORDERS}, got {border!r}")
    a = np.asarray(img)
    widths = [(r, r), (r, r)] + [(0, 0)] * (a.ndim - 2)
    if border in ("zero", "constant"):
        fill = 0 if border == "zero" else value
        return np.pad(a, widths, mode="constant", constant_values=fill)
    if border == "reflect101" and min(a.shape[:2]) <= r:
        raise ValueError(f"reflect101 needs frames larger than the radius {r}, got {a.shape[:2]}")
    return np.pad(a, widths, mode=_PAD_MODE[border])


def windows(img: np.ndarray, k: int, border: str = "replicate", value: int = 0) -> np.ndarray:
    """Every k x k window of an H x W (x C) image: an H x W x k x k (x C) read-only view.

    ``out[y, x, j, i]`` is the tap at row ``y + j - k//2``, column ``x + i - k//2`` (so
    ``[..., k//2, k//2]`` is the pixel itself), taken from the image padded by ``border``.
    ``k`` is odd. The result is a view of the padded copy: reduce it (``.sum((2, 3))``) or
    copy it before writing.

    Examples
    --------
    >>> import numpy as np
    >>> windows(np.arange(6).reshape(2, 3), 3)[0, 0]
    array([[0, 0, 1],
           [0, 0, 1],
           [3, 3, 4]])
    """
    if k < 1 or k % 2 == 0:
        raise ValueError(f"window size must be odd and >= 1, got {k}")
    a = np.asarray(img)
    if a.ndim not in (2, 3):
        raise ValueError(f"windows needs an H x W or H x W x C image, got shape {a.shape}")
    p = pad(a, k // 2, border, value)
    v = np.lib.stride_tricks.sliding_window_view(p, (k, k), axis=(0, 1))
    # sliding_window_view puts the window axes last: H x W (x C) x k x k
    return v if a.ndim == 2 else np.moveaxis(v, 2, -1)

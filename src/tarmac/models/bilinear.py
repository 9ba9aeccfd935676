"""Bilinear interpolation as ``rtl/common/tarmac_bilinear{,_weights}.sv`` compute it.

The one definition shared by the remap model (its Numba kernel calls :func:`bilinear_px`)
and any later core that interpolates: thesis §2.3, eq. 2.3–2.7, with ``FRAC_W`` fraction
bits per axis (``ONE = 2**FRAC_W``; the remap word has 6).

Neighbours: A = (x0, y0), B = (x0, y0+1), C = (x0+1, y0), D = (x0+1, y0+1).
Weights: S = (ONE−fx)(ONE−fy), T = (ONE−fx)·fy, U = fx·(ONE−fy), V = fx·fy, S+T+U+V = ONE².
Result: ``P = (A·S + B·T + C·U + D·V + ONE²/2) >> 2·FRAC_W`` (round half up; never above
the largest neighbour, so no saturation).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tarmac.models.fixed import round_shift

FRAC_W = 6  # the remap coefficient word's fraction bits


def bilinear_weights(fx, fy, frac_w: int = FRAC_W):
    """Return ``(S, T, U, V)`` as the RTL forms them from the one product V = fx·fy.

    ``U = ONE·fx − V``, ``T = ONE·fy − V``, ``S = ONE² − ONE·fx − ONE·fy + V``: equal to the
    products of eq. 2.4–2.7 (checked exhaustively in tests/models/test_bilinear_model.py).
    """
    fx = np.asarray(fx, dtype=np.int64)
    fy = np.asarray(fy, dtype=np.int64)
    one = 1 << frac_w
    v = fx * fy
    return one * one - one * fx - one * fy + v, one * fy - v, one * fx - v, v


def bilinear(a, b, c, d, fx, fy, frac_w: int = FRAC_W):
    """``P`` of every element (NumPy broadcasting), the sum of ``tarmac_bilinear``."""
    s, t, u, v = bilinear_weights(fx, fy, frac_w)
    a, b, c, d = (np.asarray(z, dtype=np.int64) for z in (a, b, c, d))
    return round_shift(a * s + b * t + c * u + d * v, 2 * frac_w)


@njit(cache=True, inline="always")
def bilinear_px(a, b, c, d, fx, fy):
    """One pixel, FRAC_W = 6, for Numba kernels (int32 arithmetic: 8-bit neighbours).

    Regrouped as ``((A·(64−fx) + C·fx)·(64−fy) + (B·(64−fx) + D·fx)·fy + 2048) >> 12``,
    which distributes to exactly ``A·S + B·T + C·U + D·V + 2048`` (integers: no rounding
    in between), so it equals :func:`bilinear`; the form vectorises well.
    """
    gx = np.int32(64) - fx
    top = a * gx + c * fx
    bot = b * gx + d * fx
    return round_shift(top * (np.int32(64) - fy) + bot * fy, 12)

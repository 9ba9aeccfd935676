"""Rounding helpers of ``rtl/common/tarmac_round_pkg.sv``, bit for bit.

All functions take integers or integer NumPy arrays (int64 is enough for every width the
cores use) and are also callable from Numba kernels.

>>> round_shift(np.array([5, 6, 7, -6]), 2).tolist()   # (x + 2) >> 2: half up
[1, 2, 2, -1]
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def round_bias(sh):
    """``2**(sh-1)`` (0 for ``sh = 0``): added before a right shift by ``sh`` it rounds half up."""
    return (1 << (sh - 1)) if sh > 0 else 0


@njit(cache=True, inline="always")
def round_shift(x, sh):
    """``floor((x + 2**(sh-1)) / 2**sh)``: round half up (towards +inf; -2.5 -> -2)."""
    return (x + round_bias(sh)) >> sh


def saturate_u(x, bits: int):
    """Clamp to ``0 .. 2**bits - 1`` (the RTL's ``saturate_u`` takes unsigned x, so ≥ 0)."""
    return np.clip(x, 0, (1 << bits) - 1)


def saturate_s(x, bits: int):
    """Clamp to ``-2**(bits-1) .. 2**(bits-1) - 1``."""
    return np.clip(x, -(1 << (bits - 1)), (1 << (bits - 1)) - 1)

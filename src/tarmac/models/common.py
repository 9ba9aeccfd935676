"""Models of small common RTL blocks without a model module of their own.

``tarmac_delay`` (rtl/common/tarmac_delay.sv): a word moves one stage per clock with
``en`` high; the output is the word that entered DEPTH enabled clocks earlier.
"""

from __future__ import annotations

import numpy as np


def delay_line(d, en, depth: int, init: int = 0) -> np.ndarray:
    """Output ``q`` of ``tarmac_delay`` per clock for inputs ``d`` and enables ``en``.

    ``q[t]`` is the value after the rising edges 0..t−1 (registers start at ``init``: 0
    after reset with RESET = 1). With ``depth = 0`` the line is a wire: ``q = d``.
    """
    d = np.asarray(d, dtype=np.int64)
    en = np.asarray(en, dtype=bool)
    if d.shape != en.shape or d.ndim != 1:
        raise ValueError(f"d and en must be 1-D of one length, got {d.shape} and {en.shape}")
    if depth < 0:
        raise ValueError(f"depth must be >= 0, got {depth}")
    if depth == 0:
        return d.copy()
    stages = [int(init)] * depth
    q = np.empty_like(d)
    for t in range(d.size):
        q[t] = stages[-1]
        if en[t]:
            stages = [int(d[t])] + stages[:-1]
    return q

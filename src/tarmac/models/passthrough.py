"""Models of the common blocks that change no data: the register slice and the FIFO.

``tarmac_skid_buffer`` and ``tarmac_sync_fifo`` deliver exactly the words they accept, in
order (their latency and occupancy are timing, not data). The models are the identity, kept
as named functions so that a core model composed of blocks says which block it stands for
and a test of those blocks compares against a model, not against its own input.
"""

from __future__ import annotations

import numpy as np


def skid_buffer_model(words: np.ndarray) -> np.ndarray:
    """``tarmac_skid_buffer``: the output stream is the input stream (int64 copy)."""
    return np.array(words, dtype=np.int64, copy=True)


def sync_fifo_model(words: np.ndarray) -> np.ndarray:
    """``tarmac_sync_fifo``: every accepted word comes out once, in order (int64 copy)."""
    return np.array(words, dtype=np.int64, copy=True)

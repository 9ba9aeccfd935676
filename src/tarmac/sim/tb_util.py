"""Small helpers shared by the cocotb testbenches (imported only inside a simulation)."""

from __future__ import annotations

from typing import Any

import numpy as np


class PortAlias:
    """Present a DUT under other port names: ``PortAlias(dut, {"s_axis_tdata": "s_data"})``.

    The AXI-Stream agents look ports up as ``{prefix}_tdata`` etc.; blocks whose ports are
    named differently (``s_data``, ``s_valid``) are wrapped with this. Names not in the map
    fall through to the DUT; a name mapped to ``None`` is reported missing.
    """

    def __init__(self, dut: Any, names: dict[str, str | None]) -> None:
        self._dut = dut
        self._names = names

    def __getattr__(self, name: str) -> Any:
        if name in ("_dut", "_names"):  # not yet set (during copy/unpickle)
            raise AttributeError(name)
        if name in self._names:
            real = self._names[name]
            if real is None:
                raise AttributeError(name)
            return getattr(self._dut, real)
        return getattr(self._dut, name)

    def __dir__(self) -> list[str]:  # cocotb_bus looks signals up through dir()
        hidden = {k for k, v in self._names.items() if v is None}
        return sorted((set(dir(self._dut)) | set(self._names)) - hidden)


async def run_frames(src: Any, snk: Any, frames: np.ndarray) -> np.ndarray:
    """Send N frames (N x H x W) through ``src`` and receive as many from ``snk``.

    Sending and receiving overlap (the source is fed up front). Returns N x H x W int64.
    """
    frames = np.asarray(frames)
    if frames.ndim == 2:
        frames = frames[None]
    n, h, w = frames.shape
    for f in frames:
        src.send_frame(f)
    out = np.zeros((n, h, w), dtype=np.int64)
    for i in range(n):
        out[i] = await snk.recv_frame(w, h)
    await src.wait_idle()
    return out

"""Run the ``tarmac_remap`` RTL (Verilator + cocotb) on frames and coefficient tables.

:func:`run_remap_rtl` is the ``--backend rtl`` of the remap commands: one image, one table,
one output frame. :class:`RemapScript` describes longer runs (several frames back to back,
size changes, malformed beat sequences) for the RTL tests; :func:`run_script` simulates one.
The testbench is :mod:`tarmac.sim.tb_remap`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.remap import check_frame_and_table
from tarmac.sim.axis import STALL_KINDS, pack_rgb, unpack_rgb
from tarmac.sim.runner import SimulationFailed, core_sources, run_sim

TOPLEVEL = "tarmac_remap"
TB_MODULE = "tarmac.sim.tb_remap"
def sources() -> list:
    """RTL files of the core, dependencies first (from rtl/remap/tarmac_remap.core)."""
    return core_sources("remap")


def fill_word(fill, channels: int) -> int:
    """``cfg_fill`` for an int (every channel) or per-channel values, as the model takes it."""
    vals = np.broadcast_to(np.asarray(fill, dtype=np.int64), (channels,)) if np.ndim(fill) == 0 \
        else np.asarray(fill, dtype=np.int64)
    if vals.shape != (channels,) or vals.min() < 0 or vals.max() > 255:
        raise TarmacError(f"fill must be an int 0..255 or {channels} such values, got {fill!r}")
    return int(sum(int(v) << (8 * c) for c, v in enumerate(vals)))


def to_words(frame: np.ndarray) -> np.ndarray:
    """mono8 H×W or RGB888 H×W×3 uint8 -> H×W int64 stream words."""
    f = np.asarray(frame)
    return pack_rgb(f) if f.ndim == 3 else f.astype(np.int64)


class RemapScript:
    """Input segments, coefficient frames and expected output frames of one simulation.

    ``channels`` is 1 (mono8) or 3 (RGB888); frames and fills are given as images/values
    and packed into stream words here.
    """

    def __init__(self, channels: int = 1) -> None:
        if channels not in (1, 3):
            raise ValueError(f"channels must be 1 or 3, got {channels}")
        self.channels = channels
        self._in: list[tuple[int, int, int, int, int, int]] = []  # kind, off, len, w, h, fill
        self._data: list[np.ndarray] = []
        self._user: list[np.ndarray] = []
        self._last: list[np.ndarray] = []
        self._n = 0
        self._coef: list[tuple[int, int, int]] = []  # off, h, w
        self._coef_data: list[np.ndarray] = []
        self._nc = 0
        self._out: list[tuple[int, int]] = []

    def _add(self, kind: int, data, user, last, w: int, h: int, fill) -> None:
        data = np.asarray(data, dtype=np.int64).ravel()
        self._in.append((kind, self._n, data.size, int(w), int(h), fill_word(fill, self.channels)))
        self._data.append(data)
        self._user.append(np.asarray(user, dtype=np.int64).ravel())
        self._last.append(np.asarray(last, dtype=np.int64).ravel())
        self._n += data.size

    def frame(self, image: np.ndarray, fill=0) -> RemapScript:
        """A well-formed input frame (cfg set to its size and ``fill``)."""
        words = to_words(image)
        h, w = words.shape
        z = np.zeros(words.size, dtype=np.int64)
        self._add(0, words, z, z, w, h, fill)
        return self

    def beats(self, beats: Iterable[tuple[int, int, int]], width: int, height: int,
              fill=0) -> RemapScript:
        """Raw input beats ``(word, tuser, tlast)`` sent with cfg = ``width`` x ``height``."""
        b = np.asarray(list(beats), dtype=np.int64).reshape(-1, 3)
        self._add(1, b[:, 0], b[:, 1], b[:, 2], width, height, fill)
        return self

    def coef(self, table: np.ndarray) -> RemapScript:
        """A coefficient frame (tuser on its first word)."""
        t = np.asarray(table)
        if t.ndim != 2:
            raise ValueError(f"coefficient table must be 2-D, got shape {t.shape}")
        self._coef.append((self._nc, t.shape[0], t.shape[1]))
        self._coef_data.append(t.astype(np.int64).ravel())
        self._nc += t.size
        return self

    def expect(self, height: int, width: int) -> RemapScript:
        """One output frame of this size is to be received."""
        self._out.append((int(height), int(width)))
        return self

    @property
    def outputs(self) -> list[tuple[int, int]]:
        return list(self._out)

    def inputs(self, stalls: Sequence[str], seed: int, timeout_cycles: int) -> dict[str, Any]:
        if not self._in or not self._out:
            raise ValueError("a script needs at least one input segment and one output frame")
        for k in stalls:
            if k not in STALL_KINDS:
                raise ValueError(f"stall kind {k!r} not in {STALL_KINDS}")
        seg = np.asarray(self._in, dtype=np.int64)
        cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64))
        return {
            "in_kind": seg[:, 0], "in_off": seg[:, 1], "in_len": seg[:, 2],
            "in_w": seg[:, 3], "in_h": seg[:, 4], "in_fill": seg[:, 5],
            "in_data": cat(self._data), "in_user": cat(self._user), "in_last": cat(self._last),
            "coef_off": np.asarray([c[0] for c in self._coef], dtype=np.int64),
            "coef_h": np.asarray([c[1] for c in self._coef], dtype=np.int64),
            "coef_w": np.asarray([c[2] for c in self._coef], dtype=np.int64),
            "coef_data": cat(self._coef_data),
            "out_h": np.asarray([o[0] for o in self._out], dtype=np.int64),
            "out_w": np.asarray([o[1] for o in self._out], dtype=np.int64),
            "stall_in": stalls[0], "stall_coef": stalls[1], "stall_out": stalls[2],
            "seed": int(seed), "timeout_cycles": int(timeout_cycles),
        }


def parameters(channels: int, max_w: int, max_h: int, n_lines: int) -> dict[str, int]:
    """The core's parameters for a configuration (MAX_W rounded up to even, at least 4)."""
    mw = max(4, int(max_w) + (int(max_w) & 1))
    return {"DATA_W": 8 * channels, "MAX_W": mw, "MAX_H": max(1, int(max_h)), "N_LINES": int(n_lines)}


def run_script(script: RemapScript, params: dict[str, int], *,
               stalls: Sequence[str] = ("none", "none", "none"), seed: int = 0,
               timeout_cycles: int | None = None) -> dict[str, Any]:
    """Simulate a script; return the testbench outputs plus ``frames`` (images, in order).

    ``timeout_cycles`` bounds the wait for each output frame (default: 40 clocks per pixel
    of the largest frame plus the line-buffer fill, ample for 30 % stalls on all streams).
    """
    if timeout_cycles is None:
        biggest = max(h * w for h, w in script.outputs)
        timeout_cycles = 40 * biggest + 64 * params["N_LINES"] * params["MAX_W"] + 10_000
    res = run_sim(TOPLEVEL, sources(), params, TB_MODULE,
                  script.inputs(stalls, seed, timeout_cycles))
    frames, pos = [], 0
    data = np.asarray(res["out_data"], dtype=np.int64)
    for h, w in script.outputs:
        words = data[pos:pos + h * w].reshape(h, w)
        pos += h * w
        frames.append(unpack_rgb(words) if script.channels == 3 else words.astype(np.uint8))
    res["frames"] = frames
    res["errors"] = str(res["errors"])
    return res


def run_remap_rtl(frame, table, *, n_lines: int = 256, max_w: int | None = None,
                  max_h: int | None = None, fill=0,
                  stalls: Sequence[str] = ("none", "none", "none"), seed: int = 0):
    """Remap one frame on the RTL; the ``--backend rtl`` of the remap commands.

    Parameters
    ----------
    frame : np.ndarray
        uint8 H×W (mono8, ``DATA_W = 8``) or H×W×3 (RGB888, ``DATA_W = 24``).
    table : np.ndarray
        uint32 H×W coefficient words (``tarmac.models.remap.encode_maps``).
    n_lines, max_w, max_h
        Core parameters; ``MAX_W``/``MAX_H`` default to the image size (``MAX_W`` rounded
        up to even). Each parameter set is built once and cached.
    fill
        ``cfg_fill``: an int for every channel, or three values for RGB.
    stalls
        Stall kinds on (pixel input, coefficient input, output).

    Returns
    -------
    out : np.ndarray
        Same shape and dtype as ``frame``.
    info : dict
        ``status_err`` (after the frame), ``reach_error`` (its bit 3, as the model's flag),
        ``cycles`` (first, last output beat), ``n_cycles``,
        ``wall_s``, ``parameters``.

    Raises
    ------
    TarmacError
        Bad image or table (shape, dtype, size beyond the parameters), or a protocol
        violation seen by the stream monitors.
    """
    try:
        f, t, channels = check_frame_and_table(frame, table)
    except ValueError as exc:
        raise TarmacError(f"RTL backend: {exc}") from None
    h, w = f.shape[:2]
    if w > 2047:
        raise TarmacError(f"image width {w} exceeds the core's 2047-column reach")
    params = parameters(channels, max_w if max_w is not None else w,
                        max_h if max_h is not None else h, n_lines)
    if w > params["MAX_W"] or h > params["MAX_H"]:
        raise TarmacError(f"image {w}x{h} is larger than MAX_W x MAX_H = "
                          f"{params['MAX_W']}x{params['MAX_H']}")
    if n_lines < 8 or n_lines > 512 or n_lines & (n_lines - 1):
        raise TarmacError(f"n_lines must be a power of two within 8..512, got {n_lines}")
    script = RemapScript(channels).frame(f, fill).coef(t).expect(h, w)
    res = run_script(script, params, stalls=stalls, seed=seed)
    if res["errors"]:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res['errors']}")
    status = int(res["status"][0])
    info = {
        "status_err": status,
        "reach_error": bool(status & 8),  # as the model's flag of the same name
        "cycles": tuple(int(c) for c in res["cycles"][0]),
        "n_cycles": int(res["n_cycles"]),
        "wall_s": float(res["wall_s"]),
        "parameters": params,
    }
    return res["frames"][0], info

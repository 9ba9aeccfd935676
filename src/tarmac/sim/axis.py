"""Fast AXI4-Stream video drivers, sink and protocol monitor for cocotb testbenches.

Whole frames (up to 1024x768 and more) go through these classes under random stalls, many
times per test run, so they are written for speed rather than generality:

* every agent on one clock is stepped by a single coroutine (:class:`_ClockLoop`) that awaits
  ``RisingEdge`` once per cycle and calls plain methods, first ``sample()`` on every agent
  (all reads see the values from before the edge) then ``drive()`` (writes for the next
  cycle), so N agents cost one trigger per cycle, not N;
* signals are read and written as plain ints through the simulator handle, and only written
  when the value changes;
* stall patterns are precomputed with NumPy in chunks.

Conventions (``/work/shared/DESIGN.md``): ``{prefix}_tdata``, ``_tvalid``, ``_tready``,
``_tuser`` (bit 0 = start of frame, on the first pixel) and ``_tlast`` (end of line);
``tuser``/``tlast`` are used only when the DUT has them. Payloads are at most 63 bits wide
(frames are ``int64`` arrays); RGB888 is packed with :func:`pack_rgb`.

Create the agents after reset has been applied (see :func:`start_clock_and_reset`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, Event, First, RisingEdge

STALL_KINDS = ("none", "periodic", "random")
#: Kinds outside the every-combination lists: "hold" blocks a port for HOLD_CYCLES, then
#: opens it for as long, and so on (a consumer that stops for a long time: no deadlock).
EXTRA_KINDS = ("hold",)
HOLD_CYCLES = 50_000

_CHUNK = 1 << 16


# --------------------------------------------------------------------------- stall patterns


class Stall:
    """A per-cycle idle/backpressure pattern.

    ``stall()`` returns True when the source should idle this cycle (tvalid low) or the sink
    should hold tready low.

    Parameters
    ----------
    kind
        ``"none"`` (never stall), ``"periodic"`` (stall ``duty`` cycles out of every
        ``period``, at the start of each period) or ``"random"`` (stall each cycle
        independently with probability ``prob``, from ``numpy.random.default_rng(seed)``).
    period, duty
        For ``"periodic"``: ``0 <= duty < period``.
    seed, prob
        For ``"random"``: ``0 <= prob < 1``.
    """

    def __init__(
        self,
        kind: str = "none",
        *,
        period: int = 4,
        duty: int = 1,
        seed: int = 0,
        prob: float = 0.3,
    ) -> None:
        if kind not in STALL_KINDS:
            raise ValueError(f"stall kind {kind!r} not in {STALL_KINDS}")
        self.kind = kind
        self.period, self.duty, self.seed, self.prob = int(period), int(duty), int(seed), prob
        if kind == "periodic" and not (period >= 1 and 0 <= duty < period):
            raise ValueError(f"periodic stall needs 0 <= duty < period (got {duty}, {period})")
        if kind == "random" and not (0.0 <= prob < 1.0):
            raise ValueError(f"random stall needs 0 <= prob < 1 (got {prob})")
        self._rng = np.random.default_rng(seed)
        self._buf: list[bool] = []
        self._pos = 0
        if kind == "periodic":
            # A whole number of periods per chunk keeps the pattern seamless across refills.
            reps = max(1, _CHUNK // self.period)
            one = np.arange(self.period) < self.duty
            self._periodic = np.tile(one, reps).tolist()

    def _refill(self) -> None:
        if self.kind == "none":
            self._buf = [False] * _CHUNK
        elif self.kind == "periodic":
            self._buf = self._periodic
        else:
            self._buf = (self._rng.random(_CHUNK) < self.prob).tolist()
        self._pos = 0

    def stall(self) -> bool:
        """Return True if this cycle is a stall (idle source / tready low)."""
        pos = self._pos
        if pos >= len(self._buf):
            self._refill()
            pos = 0
        self._pos = pos + 1
        return self._buf[pos]

    @property
    def mean_rate(self) -> float:
        """Fraction of cycles that are *not* stalls (the analytic throughput limit)."""
        if self.kind == "none":
            return 1.0
        if self.kind == "periodic":
            return 1.0 - self.duty / self.period
        return 1.0 - self.prob

    def __repr__(self) -> str:
        if self.kind == "periodic":
            return f"Stall('periodic', period={self.period}, duty={self.duty})"
        if self.kind == "random":
            return f"Stall('random', seed={self.seed}, prob={self.prob})"
        return "Stall('none')"


def make_stall(kind: str, seed: int = 0) -> Stall:
    """Return the project's default pattern of a kind.

    ``"periodic"`` stalls 2 cycles in every 5 (seed varies the period from 3 to 7 so that
    a source and a sink given different seeds do not beat in lock-step); ``"random"``
    stalls with probability 0.3.
    """
    if kind == "none":
        return Stall("none")
    if kind == "hold":
        return Stall("periodic", period=2 * HOLD_CYCLES, duty=HOLD_CYCLES)
    if kind == "periodic":
        period = 3 + (seed % 5)
        return Stall("periodic", period=period, duty=max(1, period // 2 - 1 + (seed % 2)))
    if kind == "random":
        return Stall("random", seed=seed, prob=0.3)
    raise ValueError(f"stall kind {kind!r} not in {STALL_KINDS}")


# --------------------------------------------------------------------------- raw signal access


def _reader(handle: Any) -> Callable[[], int]:
    """Return a fast ``() -> int`` for a signal; raises ValueError on X/Z bits."""
    raw = getattr(handle, "_handle", None)
    if raw is not None and hasattr(raw, "get_signal_val_binstr"):
        get = raw.get_signal_val_binstr

        def read() -> int:
            return int(get(), 2)

        return read

    def read_slow() -> int:  # pragma: no cover - only on a cocotb without the raw handle
        return int(handle.value)

    return read_slow


def _writer(handle: Any) -> Callable[[int], None]:
    """Return a fast ``(int) -> None`` that writes a signal (inertial deposit)."""
    raw = getattr(handle, "_handle", None)
    n_bits = len(handle)
    if raw is not None and hasattr(raw, "set_signal_val_int") and n_bits <= 32:
        put = raw.set_signal_val_int

        def write(v: int) -> None:
            put(0, v)  # 0 = deposit

        return write

    def write_slow(v: int) -> None:
        handle.value = v

    return write_slow


def _has(dut: Any, name: str) -> bool:
    try:
        getattr(dut, name)
    except AttributeError:
        return False
    return True


# --------------------------------------------------------------------------- clock loop


class _ClockLoop:
    """One coroutine per clock that steps every agent once per rising edge."""

    def __init__(self, clk: Any) -> None:
        self.clk = clk
        self.cycle = 0
        self.agents: list[Any] = []
        self.task = cocotb.start_soon(self._run())

    async def _run(self) -> None:
        edge = RisingEdge(self.clk)
        while True:
            await edge
            self.cycle += 1
            agents = self.agents
            for a in agents:
                a.sample()
            for a in agents:
                a.drive()


_loops: dict[int, _ClockLoop] = {}


def _loop_for(clk: Any) -> _ClockLoop:
    loop = _loops.get(id(clk))
    if loop is None or loop.task.done():
        loop = _ClockLoop(clk)
        _loops[id(clk)] = loop
    return loop


def current_cycle(clk: Any) -> int:
    """Rising edges of ``clk`` counted by the agents' loop (0 before any agent exists)."""
    loop = _loops.get(id(clk))
    return 0 if loop is None else loop.cycle


# --------------------------------------------------------------------------- helpers


def frame_flags(height: int, width: int, n_frames: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The video framing rule: ``(tuser, tlast)`` of every beat of ``n_frames`` HxW frames.

    tuser (bit 0, start of frame) is 1 on the first beat of each frame, tlast (end of line)
    on the last beat of each row; both are int64 arrays of ``n_frames * height * width``
    beats in raster order. The one place the rule is written: the source, the sink's
    framing check, the models that work on beat streams and the tests all call it.
    """
    k = np.arange(int(height) * int(width))
    user = (k == 0).astype(np.int64)
    last = ((k % max(int(width), 1)) == int(width) - 1).astype(np.int64)
    if n_frames != 1:
        user, last = np.tile(user, n_frames), np.tile(last, n_frames)
    return user, last



def pack_rgb(img: np.ndarray) -> np.ndarray:
    """Pack an HxWx3 uint8 image into HxW int64 words, channel c in bits 8c+7:8c."""
    img = np.asarray(img)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"pack_rgb needs an HxWx3 array, got shape {img.shape}")
    a = img.astype(np.int64)
    return a[..., 0] | (a[..., 1] << 8) | (a[..., 2] << 16)


def unpack_rgb(words: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_rgb`: HxW words -> HxWx3 uint8."""
    w = np.asarray(words).astype(np.int64)
    return np.stack([(w >> (8 * c)) & 0xFF for c in range(3)], axis=-1).astype(np.uint8)


async def start_clock_and_reset(
    dut: Any,
    clk_name: str = "clk",
    rst_name: str = "rst",
    cycles: int = 5,
    period_ns: int = 10,
) -> None:
    """Start a clock on ``dut.<clk_name>`` and hold ``dut.<rst_name>`` high ``cycles`` clocks."""
    clk = getattr(dut, clk_name)
    rst = getattr(dut, rst_name)
    Clock(clk, period_ns, unit="ns").start()
    rst.value = 1
    for _ in range(cycles):
        await RisingEdge(clk)
    rst.value = 0
    await RisingEdge(clk)


# --------------------------------------------------------------------------- source


class AxisSource:
    """Drive an AXI4-Stream input of the DUT (the DUT's ``{prefix}_t*`` slave port).

    Parameters
    ----------
    dut, prefix, clk
        The DUT handle, the port prefix (``"s_axis"``) and the clock handle.
    stall
        Idle pattern: on a stall cycle no new beat is offered (a beat already offered stays
        valid until taken, as the protocol requires).
    video
        :meth:`send_frame` sets tuser on the first beat and tlast at the end of each row.
    """

    def __init__(self, dut: Any, prefix: str, clk: Any, stall: Stall | None = None,
                 video: bool = True) -> None:
        self.stall = stall or Stall("none")
        self.video = video
        self._w_data = _writer(getattr(dut, f"{prefix}_tdata"))
        self._w_valid = _writer(getattr(dut, f"{prefix}_tvalid"))
        self._r_ready = _reader(getattr(dut, f"{prefix}_tready"))
        self._w_user = _writer(getattr(dut, f"{prefix}_tuser")) if _has(dut, f"{prefix}_tuser") else None
        self._w_last = _writer(getattr(dut, f"{prefix}_tlast")) if _has(dut, f"{prefix}_tlast") else None
        self._segments: deque[tuple[list[int], list[int], list[int]]] = deque()
        self._data: list[int] = []
        self._user: list[int] = []
        self._last: list[int] = []
        self._idx = 0
        self._gap = 0  # idle clocks still owed to an on_next_segment hook
        self._post: Callable[[], None] | None = None  # runs at the next SOF handshake
        self._valid = 0  # a beat is on offer (not yet taken)
        self._wire = 0  # what tvalid is driven to
        self._cur = (None, None, None)  # last written (data, user, last)
        self._idle = Event()
        self._idle.set()
        self.beats_sent = 0
        self.sof_cycles: list[int] = []  # clock of every accepted beat with tuser set
        self._w_valid(0)
        for w in (self._w_user, self._w_last):
            if w is not None:
                w(0)
        self._cur = (None, 0, 0)
        self._loop = _loop_for(clk)
        self._loop.agents.append(self)

    # -- queueing
    def send_frame(self, frame: np.ndarray) -> None:
        """Queue an HxW integer frame, raster order (tuser/tlast per ``video``)."""
        f = np.asarray(frame)
        if f.ndim != 2:
            raise ValueError(f"send_frame needs a 2-D array, got shape {f.shape}")
        h, w = f.shape
        n = h * w
        data = f.astype(np.int64).ravel().tolist()
        if self.video:
            u, l = frame_flags(h, w)
            user, last = u.tolist(), l.tolist()
        else:
            user = [0] * n
            last = [0] * n
        self._queue(data, user, last)

    def send_beats(self, beats: Iterable[tuple[int, int, int]]) -> None:
        """Queue raw beats ``(data, tuser, tlast)`` (for malformed frames)."""
        beats = list(beats)
        self._queue([int(b[0]) for b in beats], [int(b[1]) for b in beats],
                    [int(b[2]) for b in beats])

    def on_next_segment(self, hook: Callable[[], None], gap: int = 0,
                        after_sof: Callable[[], None] | None = None) -> None:
        """Call ``hook()`` when the *next* queued frame/beat list starts, then idle ``gap`` clocks.

        The hook runs in the clock loop's drive phase of the first cycle in which every
        earlier beat has been accepted, so a write it makes (per-frame settings) is what the
        DUT sees from that clock on; with ``gap = 1`` the settings stand one clock before the
        segment's first beat (its start of frame) is offered. ``after_sof()`` runs in the
        sample phase of the clock edge at which the segment's first beat with tuser set is
        accepted (its start-of-frame handshake), before any later beat is offered. Queue the
        hooks just before their segment.
        """
        self._segments.append((None, hook, (int(gap), after_sof)))
        self._idle.clear()

    def blank(self, clocks: int) -> None:
        """Idle ``clocks`` clocks before whatever is queued next (vertical blanking).

        Counted from the first clock in which every earlier beat has been accepted, as the
        ``gap`` of :meth:`on_next_segment`, but *before* the hooks queued after it run: a
        blank of ``b`` followed by a hook with ``gap = g`` offers the next beat ``b + g``
        clocks after the last earlier handshake's clock, so with a ready DUT exactly
        ``b + g`` clocks pass without a handshake.
        """
        if clocks > 0:
            self._segments.append((None, None, (int(clocks), None)))
            self._idle.clear()

    def _queue(self, data: list[int], user: list[int], last: list[int]) -> None:
        if data:
            self._segments.append((data, user, last))
            self._idle.clear()

    @property
    def idle(self) -> bool:
        return (self._valid == 0 and self._idx >= len(self._data) and not self._segments
                and not self._gap)

    async def wait_idle(self) -> None:
        """Wait until every queued beat has been accepted."""
        if not self.idle:
            self._idle.clear()
            await self._idle.wait()

    # -- per-cycle
    def sample(self) -> None:
        if self._valid and self._r_ready():
            self._valid = 0
            self._idx += 1
            self.beats_sent += 1
            if self._user[self._idx - 1]:
                self.sof_cycles.append(self._loop.cycle)
                if self._post is not None:
                    self._post()
                    self._post = None

    def drive(self) -> None:
        if self._valid:
            return  # beat on offer, not taken yet: hold everything
        if self._idx >= len(self._data):
            if self._gap and self._segments:  # a blank() before what is queued next
                self._gap -= 1
                if self._wire:
                    self._w_valid(0)
                    self._wire = 0
                return
            if not self._segments:
                self._gap = 0  # a gap only ever precedes a beat
                if self._wire:
                    self._w_valid(0)
                    self._wire = 0
                if not self._idle.is_set():
                    self._idle.set()
                return
            data, user, last = self._segments.popleft()
            while data is None:  # hooks queued before this segment (settings writes)
                if user is None:  # blank(): idle first, the rest waits until it is over
                    self._gap = max(self._gap, last[0])
                    self._data, self._user, self._last, self._idx = [], [], [], 0
                    self._gap -= 1
                    if self._wire:
                        self._w_valid(0)
                        self._wire = 0
                    return
                user()
                self._gap = max(self._gap, last[0])
                self._post = last[1]
                if not self._segments:
                    break
                data, user, last = self._segments.popleft()
            if data is None:
                self._data, self._user, self._last = [], [], []
            else:
                self._data, self._user, self._last = data, user, last
            self._idx = 0
            if not self._data:
                if self._gap:
                    self._gap -= 1
                if self._wire:
                    self._w_valid(0)
                    self._wire = 0
                return
        if self._gap:
            self._gap -= 1
            if self._wire:
                self._w_valid(0)
                self._wire = 0
            return
        if self.stall.stall():
            if self._wire:
                self._w_valid(0)
                self._wire = 0
            return
        i = self._idx
        d, u, l = self._data[i], self._user[i], self._last[i]
        cd, cu, cl = self._cur
        if d != cd:
            self._w_data(d)
        if self._w_user is not None and u != cu:
            self._w_user(u)
        if self._w_last is not None and l != cl:
            self._w_last(l)
        self._cur = (d, u, l)
        if not self._wire:
            self._w_valid(1)
            self._wire = 1
        self._valid = 1


# --------------------------------------------------------------------------- sink


class AxisSink:
    """Receive an AXI4-Stream output of the DUT (its ``{prefix}_t*`` master port).

    Every accepted beat is buffered with its cycle number; :meth:`recv_frame` and
    :meth:`recv_beats` consume the buffer in order.

    Attributes
    ----------
    errors : list of str
        Framing errors found by :meth:`recv_frame` (tuser/tlast out of place).
    frame_cycles : list of (int, int)
        Cycle numbers of each received frame's first and last beat.
    """

    def __init__(self, dut: Any, prefix: str, clk: Any, stall: Stall | None = None,
                 sideband: Sequence[str] = ()) -> None:
        self.stall = stall or Stall("none")
        self._r_data = _reader(getattr(dut, f"{prefix}_tdata"))
        #: Extra DUT outputs captured with every beat (full signal names, e.g. "m_rows_valid").
        self.sideband_names = tuple(sideband)
        self._r_side = [_reader(getattr(dut, n)) for n in self.sideband_names]
        self._side: list[list[int]] = [[] for _ in self.sideband_names]
        #: Sideband values of the last recv_frame / recv_beats, by name.
        self.last_sideband: dict[str, np.ndarray] = {}
        #: Cycle numbers of the first and last beat of the last recv_frame / recv_beats.
        self.last_cycles: tuple[int, int] | None = None
        self._r_valid = _reader(getattr(dut, f"{prefix}_tvalid"))
        self._w_ready = _writer(getattr(dut, f"{prefix}_tready"))
        self._r_user = _reader(getattr(dut, f"{prefix}_tuser")) if _has(dut, f"{prefix}_tuser") else None
        self._r_last = _reader(getattr(dut, f"{prefix}_tlast")) if _has(dut, f"{prefix}_tlast") else None
        self.prefix = prefix
        self._data: list[int] = []
        self._user: list[int] = []
        self._last: list[int] = []
        self._cycles: list[int] = []
        self._head = 0  # first unconsumed beat
        self._want = 1 << 62  # recv_* waits until len(_data) >= _want
        self._got = Event()
        self._ready = 0
        self.errors: list[str] = []
        self.frame_cycles: list[tuple[int, int]] = []
        self._w_ready(0)
        self._loop = _loop_for(clk)
        self._loop.agents.append(self)

    @property
    def beats_received(self) -> int:
        return len(self._data)

    # -- per-cycle
    def sample(self) -> None:
        if self._ready and self._r_valid():
            try:
                self._data.append(self._r_data())
            except ValueError:
                self.errors.append(f"cycle {self._loop.cycle}: X/Z on {self.prefix}_tdata")
                self._data.append(-1)
            self._user.append(self._r_user() & 1 if self._r_user is not None else 0)
            self._last.append(self._r_last() if self._r_last is not None else 0)
            self._cycles.append(self._loop.cycle)
            for r, lst in zip(self._r_side, self._side):
                lst.append(r())
            if len(self._data) >= self._want:
                self._got.set()

    def drive(self) -> None:
        r = 0 if self.stall.stall() else 1
        if r != self._ready:
            self._w_ready(r)
            self._ready = r

    # -- receiving
    async def _wait_beats(self, n: int, timeout_cycles: int | None) -> None:
        self._want = self._head + n
        deadline = None if timeout_cycles is None else self._loop.cycle + timeout_cycles
        while len(self._data) < self._want:
            self._got.clear()
            if deadline is None:
                await self._got.wait()
                continue
            left = deadline - self._loop.cycle
            if left <= 0:
                raise TimeoutError(
                    f"{self.prefix}: {len(self._data) - self._head} of {n} beats received "
                    f"after {timeout_cycles} cycles (DUT hung or far too slow)"
                )
            # Wake at least every 4096 cycles to check the deadline.
            await First(self._got.wait(), ClockCycles(self._loop.clk, min(4096, left)))
        self._want = 1 << 62  # nobody waiting: sample() need not signal

    def _consume(self, n: int, shape: tuple[int, ...]) -> tuple[int, int]:
        a, b = self._head, self._head + n
        self._head = b
        self.last_sideband = {
            name: np.array(lst[a:b], dtype=np.int64).reshape(shape)
            for name, lst in zip(self.sideband_names, self._side)
        }
        self.last_cycles = (self._cycles[a], self._cycles[b - 1]) if n else None
        return a, b

    async def recv_beats(self, n: int, timeout_cycles: int | None = None) -> np.ndarray:
        """Return the next ``n`` beats as an ``n x 3`` int64 array of (data, tuser, tlast).

        ``timeout_cycles`` defaults to ``64*n + 100000``; TimeoutError when exceeded. A 64-bit
        tdata with bit 63 set comes back as its two's-complement int64 (the same bits).
        """
        if timeout_cycles is None:
            timeout_cycles = 64 * n + 100_000
        await self._wait_beats(n, timeout_cycles)
        a, b = self._consume(n, (n,))
        data = [v - (1 << 64) if (1 << 63) <= v < (1 << 64) else v for v in self._data[a:b]]
        return np.array([data, self._user[a:b], self._last[a:b]],
                        dtype=np.int64).T.reshape(n, 3)

    async def recv_frame(self, width: int, height: int,
                         timeout_cycles: int | None = None) -> np.ndarray:
        """Return the next ``width*height`` beats as an HxW int64 frame.

        tuser must be set exactly on the first beat and tlast exactly on the last column of
        every row; each violation is recorded in :attr:`errors` (the first 20 per frame
        individually, then a count). ``timeout_cycles`` defaults to
        ``64*width*height + 100000``.
        """
        n = width * height
        if timeout_cycles is None:
            timeout_cycles = 64 * n + 100_000
        await self._wait_beats(n, timeout_cycles)
        a, b = self._consume(n, (height, width))
        frame_no = len(self.frame_cycles)
        data = np.array(self._data[a:b], dtype=np.int64).reshape(height, width)
        user = np.array(self._user[a:b], dtype=np.int64)
        last = np.array(self._last[a:b], dtype=np.int64)
        want_user, want_last = frame_flags(height, width)
        bad = []
        if self._r_user is not None:
            bad += [(i, "tuser", user[i], want_user[i]) for i in np.flatnonzero(user != want_user)]
        if self._r_last is not None:
            bad += [(i, "tlast", last[i], want_last[i]) for i in np.flatnonzero(last != want_last)]
        bad.sort()
        for i, name, got, want in bad[:20]:
            self.errors.append(
                f"frame {frame_no} beat {i} (x={i % width}, y={i // width}, cycle "
                f"{self._cycles[a + i]}): {name}={got}, expected {want}"
            )
        if len(bad) > 20:
            self.errors.append(f"frame {frame_no}: {len(bad) - 20} more framing errors")
        self.frame_cycles.append((self._cycles[a], self._cycles[b - 1]))
        return data


# --------------------------------------------------------------------------- monitor


class AxisMonitor:
    """Check AXI4-Stream handshake rules on one stream, each cycle.

    * While ``tvalid && !tready``: next cycle tvalid must still be high and tdata, tuser and
      tlast unchanged.
    * No X/Z on tdata while tvalid. Verilator is a two-state simulator, so there this check
      can never fire; on a four-state simulator it reads tdata every valid cycle
      (``check_x=None`` picks by simulator name).

    Violations are appended to :attr:`errors` with the cycle number (at most
    ``max_errors`` kept; :attr:`n_errors` counts them all).
    """

    def __init__(self, dut: Any, prefix: str, clk: Any, check_x: bool | None = None,
                 max_errors: int = 50) -> None:
        self.prefix = prefix
        self._r_data = _reader(getattr(dut, f"{prefix}_tdata"))
        self._r_valid = _reader(getattr(dut, f"{prefix}_tvalid"))
        self._r_ready = _reader(getattr(dut, f"{prefix}_tready"))
        self._r_user = _reader(getattr(dut, f"{prefix}_tuser")) if _has(dut, f"{prefix}_tuser") else None
        self._r_last = _reader(getattr(dut, f"{prefix}_tlast")) if _has(dut, f"{prefix}_tlast") else None
        if check_x is None:
            check_x = "verilator" not in str(getattr(cocotb, "SIM_NAME", "")).lower()
        self.check_x = check_x
        self.errors: list[str] = []
        self.n_errors = 0
        self.max_errors = max_errors
        self.beats = 0
        self.stall_cycles = 0
        self._held: tuple[int, int, int] | None = None  # payload of a stalled beat
        self._loop = _loop_for(clk)
        self._loop.agents.append(self)

    def _err(self, msg: str) -> None:
        self.n_errors += 1
        if len(self.errors) < self.max_errors:
            self.errors.append(f"cycle {self._loop.cycle}: {self.prefix}: {msg}")

    def _payload(self) -> tuple[int, int, int]:
        try:
            d = self._r_data()
        except ValueError:
            self._err("X/Z on tdata while tvalid")
            d = -1
        u = self._r_user() if self._r_user is not None else 0
        l = self._r_last() if self._r_last is not None else 0
        return d, u, l

    def sample(self) -> None:
        valid = self._r_valid()
        held = self._held
        if held is not None:
            if not valid:
                self._err("tvalid dropped before the beat was accepted")
                self._held = None
                return
            now = self._payload()
            if now != held:
                self._err(f"payload changed while stalled: (tdata, tuser, tlast) {held} -> {now}")
        elif valid and self.check_x:
            now = self._payload()
        else:
            now = None
        if valid:
            if self._r_ready():
                self.beats += 1
                self._held = None
            else:
                self.stall_cycles += 1
                self._held = now if now is not None else self._payload()
        else:
            self._held = None

    def drive(self) -> None:
        pass


def first_difference(got: np.ndarray, want: np.ndarray) -> tuple[int, tuple[int, ...]] | None:
    """``(number of differing elements, index of the first)`` of two equal-shape arrays,
    or None when they are equal."""
    diff = np.argwhere(np.asarray(got) != np.asarray(want))
    if diff.size == 0:
        return None
    return len(diff), tuple(int(i) for i in diff[0])


def first_mismatch(got: np.ndarray, want: np.ndarray) -> str | None:
    """Describe the first differing element of two equal-shape arrays (None if equal)."""
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape:
        return f"shape {got.shape} != expected {want.shape}"
    found = first_difference(got, want)
    if found is None:
        return None
    n, idx = found
    if got.ndim == 2:
        where = f"(y={idx[0]}, x={idx[1]})"
    elif got.ndim == 3:
        where = f"(frame={idx[0]}, y={idx[1]}, x={idx[2]})"
    else:
        where = str(idx)
    return (f"{n} mismatches; first at {where}: got {int(got[idx])}, "
            f"expected {int(want[idx])}")


def cycles_per_beat(frame_cycles, n_beats: int) -> list[float]:
    """Clocks per beat of each received frame, from the sink's (first, last) beat cycles."""
    return [(last - first + 1) / n_beats for first, last in frame_cycles]


__all__: Sequence[str] = (
    "STALL_KINDS", "Stall", "make_stall", "AxisSource", "AxisSink", "AxisMonitor",
    "pack_rgb", "unpack_rgb", "start_clock_and_reset", "current_cycle", "first_mismatch",
    "cycles_per_beat", "frame_flags", "first_difference",
)

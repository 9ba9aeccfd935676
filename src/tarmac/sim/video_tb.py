"""Declarative video testbench: name the streams, settings and flags; the harness does the rest.

A test describes *what* goes in and what is to come out; one generic cocotb module
(:mod:`tarmac.sim.tb_video`) drives every input with :class:`~tarmac.sim.axis.AxisSource`,
receives every output with :class:`~tarmac.sim.axis.AxisSink`, puts an
:class:`~tarmac.sim.axis.AxisMonitor` on every port, and hands back frames, per-frame cycle
counts, status samples and every protocol error. A new pixel or windowed core needs no
testbench module of its own::

    tb = VideoTB("common/threshold", {"DATA_W": 8},
                 inputs=[In("s_axis")], outputs=[Out("m_axis")],
                 status=["status_err"], clear="err_clear")
    tb.frame(img, cfg={"cfg_thresh": 100, "cfg_lo": 0, "cfg_hi": 255})
    tb.expect(*img.shape)
    res = tb.run(stalls=("random", "none"), seed=3)
    res.frames["m_axis"][0]          # H x W, compare with the model
    res.cycles["m_axis"][0]          # (first, last) output beat cycle of that frame
    res.status["status_err"][0]      # sampled right after that frame was received

Timing beyond settings: ``frame(..., blank=n)`` keeps the input idle ``n`` clocks before a
segment (vertical blanking, e.g. for a core that builds tables between frames),
``frame(..., writes=[(k, {"cfg_x": v})])`` rewrites pins after ``k`` beats of that segment
have been accepted (a settings change in the middle of a frame), ``watch=["status_busy"]``
records every change of a pin with its clock, and ``res.sof_cycles[port]`` holds the clock of
every start-of-frame handshake of each input, on the same clock count as ``res.cycles``.

A core with result memories read by a host beside the streams (tile points, descriptors)
names each read port with :class:`Reader`: the harness reads one address per clock, all
the time, cycling through the given addresses, and returns every read with the tag the core
gave it (``res.reads["rd_data"]``), so a test sees what a host would have seen at any
moment, including while the next frame is written.

Ragged scripts (frames of different sizes, raw malformed beat lists, coefficient tables on
a second input) are kept as Python lists here and serialised once, as segment tables plus
concatenated words, into the run's ``inputs.npz`` (no pickle); the testbench rebuilds the
segments. Per-frame settings (``cfg``) go with the segment they belong to and are written
so that they stand *before that segment's start of frame is offered*: see :class:`In`.

Nothing here imports cocotb (this is the caller's side, as :mod:`tarmac.sim.runner`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tarmac.sim.axis import EXTRA_KINDS, STALL_KINDS
from tarmac.sim.runner import core_spec, run_sim

TB_MODULE = "tarmac.sim.tb_video"

_FRAME, _BEATS = 0, 1


def pack_lanes(frame: np.ndarray, lanes: int, bits: int) -> np.ndarray:
    """H x W x ``lanes`` values -> H x W words, lane c in bits ``bits*c + bits-1 : bits*c``."""
    f = np.asarray(frame).astype(np.int64)
    if lanes == 1:
        if f.ndim != 2:
            raise ValueError(f"a one-lane stream takes H x W frames, got shape {f.shape}")
        return f
    if f.ndim != 3 or f.shape[2] != lanes:
        raise ValueError(f"a {lanes}-lane stream takes H x W x {lanes} frames, got {f.shape}")
    words = np.zeros(f.shape[:2], dtype=np.int64)
    for c in range(lanes):
        words |= (f[..., c] & ((1 << bits) - 1)) << (bits * c)
    return words


def unpack_lanes(words: np.ndarray, lanes: int, bits: int) -> np.ndarray:
    """Inverse of :func:`pack_lanes` (one lane: the words unchanged)."""
    w = np.asarray(words, dtype=np.int64)
    if lanes == 1:
        return w
    return np.stack([(w >> (bits * c)) & ((1 << bits) - 1) for c in range(lanes)], axis=-1)


@dataclass(frozen=True)
class In:
    """An input stream of the DUT (its ``{prefix}_t*`` slave port).

    Parameters
    ----------
    prefix
        Port prefix, ``"s_axis"``, ``"s_coef"``, ...
    lanes, bits
        Data layout: frames given as H x W (``lanes=1``) or H x W x ``lanes`` (packed, lane
        c in bits ``bits*c`` up: RGB888 is ``lanes=3, bits=8``).
    video
        Set tuser/tlast by the framing rule on :meth:`VideoTB.frame` segments (False: a
        plain word stream, both 0; the DUT may not even have them).
    cfg_when, cfg_lead
        When a segment's settings are written. ``"sof"`` (the house rule: settings are
        captured at the input's start-of-frame handshake): as soon as every earlier beat of
        this port has been accepted, then tvalid stays low ``cfg_lead`` clocks, then the
        segment's first beat is offered; if the DUT holds tready low at that point, the
        new settings stand while the input is held back, as the rule demands. ``"idle"``:
        wait until every earlier beat has been accepted, then ``cfg_lead`` clocks more,
        then write and queue (for a core that still reads settings further down its
        pipeline). Settings equal to those already applied are not rewritten (no gap).
    cfg_scramble
        With ``"sof"``: right after each segment's first start-of-frame handshake, drive
        every setting pin to its bitwise complement until the next segment's settings are
        written, proving that the core uses what it captured at the handshake (a core that
        reads the pins later, or never captures them, then fails). Every frame gets its settings written
        (the last ones given, for a segment without ``cfg``), so every frame starts with a
        gap of ``cfg_lead`` clocks. ``"noise"``: stricter still, the setting pins of this
        port carry a segment's values (the last ones given) *only in the clocks in which
        that segment's first beat is on offer* (tvalid high, not yet taken) and fresh
        random values in every other clock, so a capture one clock early or late, or a
        read at any other time, takes garbage; ``cfg_lead`` then applies to the other
        pins only.
    cfg_scramble_pins
        The pins ``cfg_scramble`` acts on (default: every setting of this port); the others
        are written as without it. For a core that carries some pins along with every
        beat through an inner buffer whose stream checker wants them stable while a beat
        waits (remap's input skid buffer carries size and fill): scramble the rest.
    """

    prefix: str
    lanes: int = 1
    bits: int = 8
    video: bool = True
    cfg_when: str = "sof"
    cfg_lead: int = 1
    cfg_scramble: bool | str = False
    cfg_scramble_pins: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.cfg_when not in ("sof", "idle"):
            raise ValueError(f"cfg_when must be 'sof' or 'idle', got {self.cfg_when!r}")
        if self.cfg_scramble not in (False, True, "noise"):
            raise ValueError(f"cfg_scramble must be False, True or 'noise', got {self.cfg_scramble!r}")
        if self.cfg_scramble and self.cfg_when != "sof":
            raise ValueError("cfg_scramble needs cfg_when='sof'")
        if self.cfg_scramble_pins and not self.cfg_scramble:
            raise ValueError("cfg_scramble_pins needs cfg_scramble")
        object.__setattr__(self, "cfg_scramble_pins", tuple(self.cfg_scramble_pins))
        if self.lanes < 1 or self.cfg_lead < 0:
            raise ValueError(f"bad lanes {self.lanes} or cfg_lead {self.cfg_lead}")


@dataclass(frozen=True)
class Out:
    """An output stream of the DUT (its ``{prefix}_t*`` master port).

    ``lanes``/``bits`` unpack received words into H x W x ``lanes`` frames; ``dtype`` is the
    dtype of the returned frames (int64 by default, uint8 for 8-bit images); ``sideband``
    names extra DUT outputs captured with every beat (e.g. ``("m_rows_valid",)``).
    """

    prefix: str
    lanes: int = 1
    bits: int = 8
    dtype: Any = np.int64
    sideband: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reader:
    """A result-memory read port of the DUT, read every clock while the streams run.

    The harness drives ``en`` high and ``addr`` with ``addrs[i % len(addrs)]`` at clock i
    and records, one clock later, ``(tag, addr, data)``: the read latency is one clock
    (``data`` and ``tag`` registered by the read). ``tag`` is a DUT output saying what the
    read saw (e.g. the number of the published frame); "" for none (recorded as 0).
    ``data`` may be wider than 64 bits (it is carried as 32-bit words).
    """

    addrs: tuple[int, ...]
    en: str = "rd_en"
    addr: str = "rd_addr"
    data: str = "rd_data"
    tag: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "addrs", tuple(int(a) for a in self.addrs))
        if not self.addrs:
            raise ValueError("a Reader needs at least one address")


@dataclass
class Result:
    """What a run gave back.

    Attributes
    ----------
    frames : dict port -> list
        One entry per expectation, in order: a frame (H x W, or H x W x lanes) for
        :meth:`VideoTB.expect`, an n x 3 int64 array (data, tuser, tlast) for
        :meth:`VideoTB.expect_beats`.
    cycles : dict port -> (K, 2) int64
        Clock numbers of the first and last beat of each expectation.
    sideband : dict port -> dict name -> list
        Sideband values, shaped like the matching ``frames`` entry (without lanes).
    status, status_cleared : dict pin -> (K,) int64
        Status pins right after each expectation of the first output (only its last one
        with ``status_after="last"``) and, with ``clear``, two clocks after pulsing the
        clear pin.
    final : dict pin -> int
        Status pins after all traffic has settled (no clear since the last sample).
    errors : str
        Every monitor, sink-framing and occupancy message, one per line ("" when clean);
        beats beyond the expectations and input beats never accepted are errors too.
    n_cycles, wall_s, cpu_s
        Clocks simulated, wall and CPU seconds spent streaming (speed figures).
    max_occupancy : dict pin -> int
        Largest value seen on each ``occupancy`` pin.
    beat_counts : dict port -> list of int
        Beats of each expectation (H*W for a frame).
    sof_cycles : dict input port -> (N,) int64
        Clock of every start-of-frame handshake (accepted beat with tuser set) on each
        input, counted as ``cycles`` (so ``cycles[out][k, 0] - sof_cycles[in][k]`` is a
        latency in clocks).
    watch : dict pin -> (N, 2) int64
        ``(clock, value)`` at every change of each ``watch`` pin; the first row is its value
        at the first clock of streaming.
    reads : dict data pin -> list of (tag, addr, data)
        Every read of each :class:`Reader`, in clock order (Python ints: data may be wide).
    """

    frames: dict[str, list]
    cycles: dict[str, np.ndarray]
    sideband: dict[str, dict[str, list]]
    status: dict[str, np.ndarray]
    status_cleared: dict[str, np.ndarray]
    final: dict[str, int]
    errors: str
    n_cycles: int
    wall_s: float
    cpu_s: float
    max_occupancy: dict[str, int] = field(default_factory=dict)
    beat_counts: dict[str, list[int]] = field(default_factory=dict)
    sof_cycles: dict[str, np.ndarray] = field(default_factory=dict)
    watch: dict[str, np.ndarray] = field(default_factory=dict)
    reads: dict[str, list[tuple[int, int, int]]] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class _Seg:
    kind: int
    data: np.ndarray
    user: np.ndarray
    last: np.ndarray
    h: int
    w: int
    cfg: dict[str, int] | None
    blank: int = -1
    writes: tuple[tuple[int, dict[str, int]], ...] = ()


class VideoTB:
    """A script of input segments and expected outputs for one DUT.

    Parameters
    ----------
    core, config
        The core's Tarmac name (``"remap"``, ``"common/line_buffer"``: its ``.core`` gives
        the top module and the sources, dependencies first) and a test configuration: the
        name of a ``test_<name>`` target of that .core, or a dict of parameters.
    inputs, outputs
        :class:`In` / :class:`Out` ports (or bare prefixes). Stalls and seeds are given to
        :meth:`run` in this order: inputs then outputs; port i gets seed ``seed + i``.
    status
        Pins sampled after each frame of the first output and at the end.
    clear
        A pin pulsed for one clock after each status sample (sticky flags' clear).
    status_after
        ``"each"``: sample (and clear) after every expectation of the first output;
        ``"last"``: only after its last one, so a sticky flag raised by input that overlaps
        earlier outputs (a malformed frame between two good ones) is neither cleared early
        nor missed; ``Result.status`` then has one row.
    pins
        Other inputs held at a fixed value from before reset (default 0 for ``clear``).
    occupancy
        ``{pin: (in_prefix, out_prefix)}``: check every clock that the pin equals the beats
        accepted on the input minus those delivered on the output (a FIFO's ``count``).
    sources
        RTL files replacing the .core's list (e.g. a modified copy of one file); the
        top module stays the .core's.
    watch
        Pins whose every change is recorded with its clock (``Result.watch``): a busy
        flag's rise and fall, a state that must change at a given moment.
    readers
        :class:`Reader` ports read every clock from reset to the end of the run (give
        ``settle`` to :meth:`run` long enough for the last frame's results to be read).
    axil
        Prefix of an AXI4-Lite port (``"s_axil"``): settings and status names
        ``"axil@<address>"`` are then 32-bit registers written / read through it (a
        cocotbext-axi master) instead of pins; a segment's register writes start when its
        settings are due and must complete within the port's ``cfg_lead`` clocks
        (``cfg_scramble`` applies to pins only).
    build_args
        Extra Verilator arguments of the build (``-DTARMAC_FAST_WINDOW``: a simulation-only
        variant of the RTL checked on this bench); the build is cached per argument list.
    """

    def __init__(self, core: str, config: str | Mapping[str, Any] | None = None, *,
                 inputs: Sequence[In | str] = ("s_axis",),
                 outputs: Sequence[Out | str] = ("m_axis",),
                 status: Sequence[str] = (), clear: str | None = None,
                 pins: Mapping[str, int] | None = None,
                 occupancy: Mapping[str, tuple[str, str]] | None = None,
                 sources: Sequence[Path] | None = None,
                 watch: Sequence[str] = (),
                 status_after: str = "each",
                 readers: Sequence[Reader] = (), axil: str | None = None,
                 build_args: Sequence[str] = ()) -> None:
        self.core = core
        self.build_args = list(build_args)
        self.axil = axil
        self.toplevel, core_srcs, self.parameters = core_spec(core, config)
        self.inputs = [p if isinstance(p, In) else In(p) for p in inputs]
        self.outputs = [p if isinstance(p, Out) else Out(p) for p in outputs]
        if not self.inputs or not self.outputs:
            raise ValueError("a video testbench needs at least one input and one output")
        self.status = list(status)
        self.clear = clear
        if status_after not in ("each", "last"):
            raise ValueError(f"status_after must be 'each' or 'last', got {status_after!r}")
        self.status_after = status_after
        self.pins = dict(pins or {})
        if clear is not None:
            self.pins.setdefault(clear, 0)
        self.occupancy = dict(occupancy or {})
        self.watch = list(watch)
        self._sources = list(sources) if sources is not None else core_srcs
        self.readers = list(readers)
        self._segs: dict[str, list[_Seg]] = {p.prefix: [] for p in self.inputs}
        self._exp: dict[str, list[tuple[int, int, int]]] = {p.prefix: [] for p in self.outputs}

    # ------------------------------------------------------------------ script
    def _in(self, port: str | None) -> In:
        return _pick(self.inputs, port, "input")

    def _out(self, port: str | None) -> Out:
        return _pick(self.outputs, port, "output")

    def frame(self, image: np.ndarray, cfg: Mapping[str, int] | None = None, *,
              port: str | None = None, blank: int | None = None,
              writes: Sequence[tuple[int, Mapping[str, int]]] = ()) -> VideoTB:
        """Queue a well-formed frame on an input (default the first); ``cfg``: its settings.

        ``blank``: vertical blanking before this frame. Once every earlier beat of the port
        has been accepted, the input stays idle so that, with a ready core and no input
        stall, exactly ``blank`` clocks pass without a handshake before this frame's first
        one (at least ``cfg_lead`` when its settings are written there; with
        ``cfg_when="idle"`` the blank comes on top of the settings wait). ``None``: no
        blanking beyond the settings' lead (back to back when nothing changes).

        ``writes``: ``[(k, {pin: value}), ...]``: after ``k`` beats of this segment have
        been accepted (0 < k < its beats), write the pins (seen by the core from the next
        clock on): a settings change in the middle of a frame, which a core capturing at the
        start-of-frame handshake must apply to the next frame only. Later segments of the
        port see the written values as already applied.
        """
        p = self._in(port)
        words = pack_lanes(image, p.lanes, p.bits)
        if words.ndim != 2 or words.size == 0:
            raise ValueError(f"frame must be a non-empty 2-D image, got shape {words.shape}")
        h, w = words.shape
        z = np.zeros(0, dtype=np.int64)
        self._segs[p.prefix].append(_Seg(_FRAME, words.ravel(), z, z, h, w, _cfg(cfg),
                                         _blank(blank), _writes(writes, h * w)))
        return self

    def beats(self, beats, cfg: Mapping[str, int] | None = None, *,
              port: str | None = None, blank: int | None = None,
              writes: Sequence[tuple[int, Mapping[str, int]]] = ()) -> VideoTB:
        """Queue raw beats ``(data, tuser, tlast)`` (malformed frames) on an input;
        ``blank`` and ``writes`` as for :meth:`frame`."""
        p = self._in(port)
        b = np.asarray(beats, dtype=np.int64).reshape(-1, 3)
        if len(b) == 0:
            raise ValueError("beats needs at least one beat")
        self._segs[p.prefix].append(_Seg(_BEATS, b[:, 0].copy(), b[:, 1].copy(),
                                         b[:, 2].copy(), 0, 0, _cfg(cfg), _blank(blank),
                                         _writes(writes, len(b))))
        return self

    def expect(self, height: int, width: int, *, port: str | None = None) -> VideoTB:
        """One frame of this size is to come out (framing checked by the rule)."""
        self._exp[self._out(port).prefix].append((_FRAME, int(height), int(width)))
        return self

    def expect_beats(self, n: int, *, port: str | None = None) -> VideoTB:
        """``n`` beats are to come out, returned raw (data, tuser, tlast)."""
        self._exp[self._out(port).prefix].append((_BEATS, int(n), 1))
        return self

    # ------------------------------------------------------------------ run
    def _stalls(self, stalls) -> list[str]:
        names = [p.prefix for p in self.inputs] + [p.prefix for p in self.outputs]
        if stalls is None:
            kinds = ["none"] * len(names)
        elif isinstance(stalls, str):
            kinds = [stalls] * len(names)
        elif isinstance(stalls, Mapping):
            kinds = [stalls.get(n, "none") for n in names]
        else:
            kinds = list(stalls)
            if len(kinds) != len(names):
                raise ValueError(f"{len(kinds)} stall kinds for ports {names}")
        for k in kinds:
            if k not in STALL_KINDS + EXTRA_KINDS:
                raise ValueError(f"stall kind {k!r} not in {STALL_KINDS + EXTRA_KINDS}")
        return kinds

    def serialise(self, stalls=None, seed: int = 0,
                  timeout_cycles: int | None = None, settle: int = 64) -> dict[str, Any]:
        """The npz dict the testbench reads (segment tables and concatenated words)."""
        if not any(self._exp.values()):
            raise ValueError("nothing expected: call expect() or expect_beats()")
        cfg_names = sorted({k for segs in self._segs.values() for s in segs if s.cfg
                            for k in s.cfg})
        wr_names = sorted({k for segs in self._segs.values() for s in segs
                           for _, pins in s.writes for k in pins})
        d: dict[str, Any] = {"stalls": np.array(self._stalls(stalls)), "seed": int(seed),
                             "settle": int(settle), "cfg_names": np.array(cfg_names, dtype=str),
                             "status": np.array(self.status, dtype=str),
                             "watch": np.array(self.watch, dtype=str),
                             "wr_names": np.array(wr_names, dtype=str),
                             "clear": self.clear or "",
                             "axil": self.axil or "",
                             "status_last": int(self.status_after == "last"),
                             "pin_names": np.array(list(self.pins), dtype=str),
                             "pin_values": np.array(list(self.pins.values()), dtype=np.int64),
                             "occ_names": np.array(list(self.occupancy), dtype=str),
                             "occ_ports": np.array(list(self.occupancy.values()),
                                                   dtype=str).reshape(-1, 2),
                             "in_ports": np.array([p.prefix for p in self.inputs]),
                             "out_ports": np.array([p.prefix for p in self.outputs])}
        biggest = 1
        for i, p in enumerate(self.inputs):
            segs = self._segs[p.prefix]
            d[f"in{i}_video"] = int(p.video)
            d[f"in{i}_when"] = p.cfg_when
            d[f"in{i}_lead"] = p.cfg_lead
            d[f"in{i}_scramble"] = "noise" if p.cfg_scramble == "noise" else str(int(bool(p.cfg_scramble)))
            d[f"in{i}_scramble_pins"] = np.array(p.cfg_scramble_pins, dtype=str)
            table, off, wr = [], 0, []
            cfg = np.zeros((len(segs), len(cfg_names)), dtype=np.int64)
            cset = np.zeros((len(segs), len(cfg_names)), dtype=bool)
            for k, s in enumerate(segs):
                table.append((s.kind, off, s.data.size, s.h, s.w, s.blank))
                # mid-segment writes: (segment, beats of it accepted, pin, value)
                wr += [(k, n, wr_names.index(name), v) for n, pins in s.writes
                       for name, v in pins.items()]
                off += s.data.size
                for c, name in enumerate(cfg_names):
                    if s.cfg and name in s.cfg:
                        cfg[k, c], cset[k, c] = s.cfg[name], True
            d[f"in{i}_seg"] = np.array(table, dtype=np.int64).reshape(-1, 6)
            d[f"in{i}_writes"] = np.array(wr, dtype=np.int64).reshape(-1, 4)
            # tuser/tlast share the data's offsets: zeros for frames (the source applies the
            # framing rule to those), int8 to keep the file small.
            d[f"in{i}_data"] = _cat([s.data for s in segs])
            for part in ("user", "last"):
                d[f"in{i}_{part}"] = _cat([getattr(s, part) if s.kind == _BEATS
                                           else np.zeros(s.data.size, dtype=np.int64)
                                           for s in segs]).astype(np.int8)
            d[f"in{i}_cfg"], d[f"in{i}_cfgset"] = cfg, cset
        for j, p in enumerate(self.outputs):
            exp = self._exp[p.prefix]
            d[f"out{j}_exp"] = np.array(exp, dtype=np.int64).reshape(-1, 3)
            d[f"out{j}_sideband"] = np.array(p.sideband, dtype=str)
            biggest = max([biggest] + [h * w for _, h, w in exp])
        for r, rd in enumerate(self.readers):
            d[f"rd{r}_addrs"] = np.array(rd.addrs, dtype=np.int64)
            d[f"rd{r}_pins"] = np.array([rd.en, rd.addr, rd.data, rd.tag], dtype=str)
        d["n_readers"] = len(self.readers)
        d["timeout_cycles"] = int(timeout_cycles if timeout_cycles is not None
                                  else 64 * biggest + 100_000)
        return d

    def run(self, stalls=None, seed: int = 0, *, timeout_cycles: int | None = None,
            settle: int = 64, timeout_s: float = 1800.0, keep: bool = False) -> Result:
        """Simulate the script; ``stalls``: one kind, a sequence in port order, or a dict.

        ``timeout_cycles`` bounds the wait for each expectation (default 64 clocks per
        beat of the largest plus 100 000); ``settle`` is how long the harness watches for
        stray beats after the last expectation.
        """
        raw = run_sim(self.toplevel, self._sources, self.parameters, TB_MODULE,
                      self.serialise(stalls, seed, timeout_cycles, settle), timeout_s=timeout_s,
                      keep=keep, build_args=self.build_args)
        return self._decode(raw)

    def _decode(self, raw: dict[str, Any]) -> Result:
        frames: dict[str, list] = {}
        cycles: dict[str, np.ndarray] = {}
        sideband: dict[str, dict[str, list]] = {}
        counts: dict[str, list[int]] = {}
        for j, p in enumerate(self.outputs):
            data = np.atleast_1d(np.asarray(raw[f"out{j}_data"], dtype=np.int64))
            user = np.atleast_1d(np.asarray(raw[f"out{j}_user"], dtype=np.int64))
            last = np.atleast_1d(np.asarray(raw[f"out{j}_last"], dtype=np.int64))
            sbs = {n: np.atleast_1d(np.asarray(raw[f"out{j}_sb{m}"], dtype=np.int64))
                   for m, n in enumerate(p.sideband)}
            got, side = [], {n: [] for n in p.sideband}
            pos = 0
            for kind, a, b in self._exp[p.prefix]:
                n = a * b
                sl = slice(pos, pos + n)
                pos += n
                if kind == _FRAME:
                    got.append(unpack_lanes(data[sl].reshape(a, b), p.lanes, p.bits)
                               .astype(p.dtype))
                    for name, v in sbs.items():
                        side[name].append(v[sl].reshape(a, b))
                else:
                    got.append(np.stack([data[sl], user[sl], last[sl]], axis=1))
                    for name, v in sbs.items():
                        side[name].append(v[sl])
            frames[p.prefix] = got
            counts[p.prefix] = [a * b for _, a, b in self._exp[p.prefix]]
            cycles[p.prefix] = np.asarray(raw[f"out{j}_cycles"], dtype=np.int64).reshape(-1, 2)
            sideband[p.prefix] = side
        st = np.atleast_2d(np.asarray(raw["status"], dtype=np.int64))
        sc = np.atleast_2d(np.asarray(raw["status_cleared"], dtype=np.int64))
        fin = np.atleast_1d(np.asarray(raw["status_final"], dtype=np.int64))
        occ = np.atleast_1d(np.asarray(raw["max_occupancy"], dtype=np.int64))
        sofs = {p.prefix: np.atleast_1d(np.asarray(raw[f"in{i}_sofs"], dtype=np.int64))
                for i, p in enumerate(self.inputs)}
        watch = {n: np.asarray(raw[f"watch{m}"], dtype=np.int64).reshape(-1, 2)
                 for m, n in enumerate(self.watch)}
        reads = {}
        for r, rd in enumerate(self.readers):
            a = np.asarray(raw[f"rd{r}_log"], dtype=np.int64)
            a = a.reshape(-1, a.shape[-1]) if a.size else np.zeros((0, 3), np.int64)
            reads[rd.data] = [(int(t), int(ad), _join_words(w)) for t, ad, *w in a.tolist()]
        return Result(
            frames=frames, cycles=cycles, sideband=sideband,
            status={n: st[:, k] for k, n in enumerate(self.status)},
            status_cleared={n: sc[:, k] for k, n in enumerate(self.status)},
            final={n: int(fin[k]) for k, n in enumerate(self.status)},
            errors=str(raw["errors"]), n_cycles=int(raw["n_cycles"]),
            wall_s=float(raw["wall_s"]), cpu_s=float(raw["cpu_s"]),
            max_occupancy={n: int(occ[k]) for k, n in enumerate(self.occupancy)},
            beat_counts=counts, sof_cycles=sofs, watch=watch, reads=reads, raw=raw)


def _pick(ports: list, name: str | None, kind: str):
    """The port named ``name`` (default the first one)."""
    if name is None:
        return ports[0]
    for p in ports:
        if p.prefix == name:
            return p
    raise KeyError(f"no {kind} port {name!r} (have {[p.prefix for p in ports]})")


def _cfg(cfg: Mapping[str, int] | None) -> dict[str, int] | None:
    return None if cfg is None else {str(k): int(v) for k, v in cfg.items()}


def _join_words(words: Sequence[int]) -> int:
    """32-bit words, least significant first -> one integer (a wide read's data)."""
    return sum((int(v) & 0xFFFF_FFFF) << (32 * k) for k, v in enumerate(words))


def _blank(blank: int | None) -> int:
    if blank is None:
        return -1
    if int(blank) < 0:
        raise ValueError(f"blank must be >= 0 clocks (or None), got {blank}")
    return int(blank)


def _writes(writes, n_beats: int) -> tuple[tuple[int, dict[str, int]], ...]:
    out = []
    for k, pins in writes:
        if not 0 < int(k) < n_beats:
            raise ValueError(f"a mid-segment write needs 0 < beats < {n_beats}, got {k}")
        out.append((int(k), {str(n): int(v) for n, v in pins.items()}))
    return tuple(sorted(out, key=lambda e: e[0]))


def _cat(parts: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, dtype=np.int64)


__all__ = ["In", "Out", "Reader", "Result", "VideoTB", "pack_lanes", "unpack_lanes"]

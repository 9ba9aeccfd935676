"""Python register layer of the SART accelerator, from the table generated out of the RDL.

:data:`tarmac.sart.regmap.REGISTERS` is written by :mod:`tarmac.sart.regs_gen` from
``rtl/sart/tarmac_sart_regs.rdl`` (the same compiled tree as the RTL block, the C header and
the register map), so names, offsets, field positions and resets cannot drift apart.

Two uses:

* encoding per-frame settings into register words (:func:`encode`, :func:`frame_settings`),
  which a script queues with its frames (``VideoTB(..., axil="s_axil")`` writes them through
  the AXI4-Lite port before each frame's start of frame);
* a live register file over any bus with ``async read_dword(addr)`` / ``write_dword(addr, v)``
  (cocotbext-axi's ``AxiLiteMaster``, or the host driver's): :class:`SartRegs`.

Example
-------
>>> encode("FRAME", width=256, height=192)
12583168
>>> decode("FRAME", 12583168)
{'width': 256, 'height': 192}
"""

from __future__ import annotations

from tarmac.errors import TarmacError
from tarmac.sart.regmap import REGISTERS

AXIL = "axil@"  # VideoTB's name of a register behind the AXI4-Lite port (tarmac.sim.tb_video)
MODES = {"ycbcr": 0, "hsv": 1, "inlay": 2, "max": 3}


def _reg(name: str):
    try:
        return REGISTERS[name]
    except KeyError:
        raise TarmacError(f"no register {name!r} (have {', '.join(REGISTERS)})") from None


def offset(name: str) -> int:
    return _reg(name)[0]


def reset_value(name: str) -> int:
    """The register's word after reset (fields without a reset read as 0 here)."""
    return sum(((r or 0) & ((1 << w) - 1)) << lsb for lsb, w, _, r, _ in _reg(name)[1].values())


def encode(name: str, base: int | None = None, **fields: int) -> int:
    """A register word: ``fields`` over ``base`` (default the reset value).

    Raises
    ------
    TarmacError
        An unknown field, a read-only field or a value that does not fit.
    """
    _, fs = _reg(name)
    word = reset_value(name) if base is None else int(base)
    for f, v in fields.items():
        if f not in fs:
            raise TarmacError(f"register {name} has no field {f!r} (have {', '.join(fs)})")
        lsb, w, sw, _, _ = fs[f]
        if "w" not in sw:
            raise TarmacError(f"{name}.{f} is read-only")
        v = int(v)
        if v < 0 and w == 32:
            v &= 0xFFFFFFFF  # a signed 32-bit field (the Harris threshold)
        if not 0 <= v < (1 << w):
            raise TarmacError(f"{name}.{f} = {v} does not fit in {w} bits")
        word = (word & ~(((1 << w) - 1) << lsb)) | (v << lsb)
    return word


def decode(name: str, word: int) -> dict[str, int]:
    """Field values of a register word."""
    return {f: (int(word) >> lsb) & ((1 << w) - 1) for f, (lsb, w, _, _, _) in _reg(name)[1].items()}


def axil_name(name: str) -> str:
    return f"{AXIL}0x{offset(name):02X}"


def frame_settings(width: int, height: int, *, clip: int = 8320, smooth: int = 0, flat_bins: int = 4,
                   fill_ir: int = 0, fill_vis: int = 0, mode: str = "max", weight: int = 128,
                   k4: int = 8, threshold: int = -(1 << 31), sobel: int = 96, ipm: bool = False,
                   ipm_thresh: int = 16, ipm_gain: int = 256, ipm_offset: int = 0, fill_bev: int = 0,
                   fill_ego: int = 0, bev=None, ego=None) -> dict[str, int]:
    """Every per-frame register of one frame, as ``{"axil@0x08": word, ...}`` for VideoTB.

    With ``ipm`` also the normalisation and the two warps' coefficients (``bev``, ``ego``:
    nine ints each, ``tarmac.models.warp.WarpCoefficients.registers()``; None: the reset's
    identity); without, only ``IPM`` (its enable 0)."""
    if mode not in MODES:
        raise TarmacError(f"fusion mode {mode!r} not in {sorted(MODES)}")
    words = {
        "FRAME": encode("FRAME", width=width, height=height),
        "CLAHE": encode("CLAHE", clip=clip, smooth=smooth, flat_bins=flat_bins),
        "FILL_IR": encode("FILL_IR", fill=fill_ir),
        "FILL_VIS": encode("FILL_VIS", fill=fill_vis),
        "FUSION": encode("FUSION", mode=MODES[mode], weight=weight, k4=k4),
        "HARRIS": encode("HARRIS", threshold=threshold),
        "SOBEL": encode("SOBEL", threshold=sobel),
        "IPM": encode("IPM", enable=int(bool(ipm)), thresh=ipm_thresh, fill_bev=fill_bev, fill_ego=fill_ego),
    }
    if ipm:
        words["IPM_NORM"] = encode("IPM_NORM", gain=ipm_gain, offset=int(ipm_offset) & 0x1FF)
        for pre, m in (("BEV", bev), ("EGO", ego)):
            words.update(warp_words(pre, m))
    return {axil_name(k): v for k, v in words.items()}


#: The warps' coefficient names, in WarpCoefficients.registers() order.
WARP_COEFS = ("M00", "M01", "M02", "M10", "M11", "M12", "M20", "M21", "M22")


def warp_words(prefix: str, coefs=None) -> dict[str, int]:
    """The 18 register words (``{"BEV_M00_LO": word, ...}``) of a warp's nine coefficients
    (rows 0, 1: signed 48 bits; row 2: signed 40 bits; None: the identity)."""
    from tarmac.models.sart import WARP_IDENTITY  # noqa: PLC0415

    vals = [int(v) for v in (WARP_IDENTITY if coefs is None else coefs)]
    if len(vals) != 9:
        raise TarmacError(f"{prefix}: nine coefficients, got {len(vals)}")
    out = {}
    for n, v in zip(WARP_COEFS, vals):
        bits = 48 if n[1] in "01" else 40
        if not -(1 << (bits - 1)) <= v < (1 << (bits - 1)):
            raise TarmacError(f"{prefix}_{n} = {v} does not fit signed {bits} bits")
        u = v & ((1 << bits) - 1)
        out[f"{prefix}_{n}_LO"] = encode(f"{prefix}_{n}_LO", value=u & 0xFFFFFFFF)
        out[f"{prefix}_{n}_HI"] = encode(f"{prefix}_{n}_HI", value=u >> 32)
    return out


class SartRegs:
    """The register file over a bus (``async read_dword``, ``async write_dword``)."""

    def __init__(self, bus, base: int = 0) -> None:
        self.bus, self.base = bus, int(base)

    async def read(self, name: str) -> dict[str, int]:
        return decode(name, await self.bus.read_dword(self.base + offset(name)))

    async def read_word(self, name: str) -> int:
        return int(await self.bus.read_dword(self.base + offset(name)))

    async def write(self, name: str, **fields: int) -> None:
        """Write fields; the others keep their current value (read-modify-write)."""
        cur = await self.read_word(name)
        await self.bus.write_dword(self.base + offset(name), encode(name, cur, **fields))

    async def write_word(self, name: str, word: int) -> None:
        await self.bus.write_dword(self.base + offset(name), int(word) & 0xFFFFFFFF)

    async def clear_errors(self) -> None:
        await self.bus.write_dword(self.base + offset("CTRL"), encode("CTRL", 0, err_clear=1))

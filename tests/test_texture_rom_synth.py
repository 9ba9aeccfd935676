"""tarmac_sdp_ram_oreg with contents (HAS_INIT = 1, INIT; the texture core's tables, write
port tied off): its ECP5 branch (DP16KD with its output register, instantiated) holds the
table it is given, in the layout Yosys's own block-RAM mapping uses.

DP16KD is a black box to the open simulators, so the RTL simulations run the portable branch
(inferred array + fabric register) and cannot see a wrong INITVAL. Instead: (1) the
instantiated primitives' INITVALs, decoded with the layout of Yosys's mapping (see the RTL's
header: x18 word w in INITVAL_(w // 16), bits 20 (w % 16) ... + 17; x4 words four to a row,
two to each 9-bit byte), give back every word, through the DOB pins wired to the right
rd_data bits; (2) for one x18 and one x4 tile the INITVALs and the read address pins equal those of the DP16KD Yosys infers itself from the
portable branch, which ties that layout to Yosys's (and so to nextpnr's reading of it).
"""

from __future__ import annotations

import random

import pytest

from tarmac import syn as synth

SOURCES = [s for s in synth.core_sources("texture") if s.name in ("tarmac_sdp_ram.sv", "tarmac_sdp_ram_oreg.sv")]
assert len(SOURCES) == 2

# the table as the texture core instantiates it: contents given, write port tied off
WRAPPER = """
module rom_under_test #(
  parameter int DATA_W = 8,
  parameter int DEPTH  = 256,
  parameter logic [DATA_W*DEPTH-1:0] INIT = '0
) (
  input  logic                     clk,
  input  logic                     rd_en,
  input  logic                     out_en,
  input  logic [$clog2(DEPTH)-1:0] addr,
  output logic [DATA_W-1:0]        rd_data
);
  tarmac_sdp_ram_oreg #(.DATA_W (DATA_W), .DEPTH (DEPTH), .HAS_INIT (1'b1), .INIT (INIT)) u_rom (
    .clk (clk), .wr_en (1'b0), .wr_addr ('0), .wr_data ('0),
    .rd_en (rd_en), .rd_addr (addr), .out_en (out_en), .rd_data (rd_data));
endmodule
"""


def _netlist(params: dict, primitives: bool, out) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    wrapper = out / "rom_under_test.sv"
    wrapper.write_text(WRAPPER)
    return synth.synth_netlist(synth.SynthJob(top="rom_under_test", target="ecp5", params=params,
                                              sources=[*SOURCES, wrapper], build_dir=out,
                                              primitives=primitives))

def _table(data_w: int, depth: int, seed: int) -> tuple[list[int], dict]:
    rng = random.Random(seed)
    words = [rng.getrandbits(data_w) for _ in range(depth)]
    init = sum(w << (data_w * i) for i, w in enumerate(words))
    params = {"DATA_W": data_w, "DEPTH": depth, "INIT": f"{data_w * depth}'h{init:x}"}
    return words, params


def _names(mod: dict) -> dict:
    return {b: (port, i) for port, p in mod["ports"].items() for i, b in enumerate(p["bits"])}


def _initval(cell: dict, k: int) -> int:
    v = cell["parameters"].get(f"INITVAL_{k:02X}", "0")
    return int(v, 2) if set(v) <= {"0", "1"} else int(v, 16)


def _rams(mod: dict) -> list[dict]:
    return [c for c in mod["cells"].values() if c["type"] == "DP16KD"]


# Each case is a Yosys run of 2-3 minutes (its INITVAL functions are evaluated by Yosys): the
# default run keeps one x4 case; the x18 tiles and the others are slow.
_SLOW = pytest.mark.slow


@pytest.mark.synth
@pytest.mark.parametrize("data_w, depth", [pytest.param(40, 200, marks=_SLOW), pytest.param(72, 256, marks=_SLOW),
                                           pytest.param(13, 4096, marks=_SLOW), (6, 3000)])
def test_primitives_hold_the_table(tmp_path, data_w, depth):
    words, params = _table(data_w, depth, seed=data_w)
    mod = _netlist(params, True, tmp_path)
    names = _names(mod)
    rams = _rams(mod)
    tw = 18 if depth <= 1024 else 4
    wpr = 18 // tw
    assert len(rams) == (data_w + tw - 1) // tw
    # no fabric register: the output register is the RAM's own
    assert not [c for c in mod["cells"].values() if c["type"] == "TRELLIS_FF"]
    got = [0] * depth
    seen = set()
    for c in rams:
        p, con = c["parameters"], c["connections"]
        assert p["REGMODE_B"] == "OUTREG"
        assert int(p["DATA_WIDTH_B"], 2) == tw
        assert names[con["CEB"][0]] == ("rd_en", 0)
        assert names[con["OCEB"][0]] == ("out_en", 0)
        assert names[con["CLKB"][0]] == ("clk", 0)
        aw = (depth - 1).bit_length()
        lo = 4 if tw == 18 else 2   # the word address sits in ADB[13:lo]
        for j in range(lo, 14):
            b = con[f"ADB{j}"][0]
            assert (names[b] == ("addr", j - lo)) if j - lo < aw else b == "0"
        for i in range(tw):
            b = con[f"DOB{i}"][0]
            if b not in names:
                continue
            port, bit = names[b]
            assert port == "rd_data"
            seen.add(bit)
            for w in range(depth):
                r, j = divmod(w, wpr)
                pos = i if tw == 18 else 9 * (j // 2) + 4 * (j % 2) + i
                got[w] |= ((_initval(c, r // 16) >> (20 * (r % 16) + pos)) & 1) << bit
    assert seen == set(range(data_w))
    assert got == words


@pytest.mark.synth
@pytest.mark.parametrize("data_w, depth", [pytest.param(18, 256, marks=_SLOW), pytest.param(4, 4096, marks=_SLOW)])
def test_layout_is_yosys_own(tmp_path, data_w, depth):
    _, params = _table(data_w, depth, seed=7)
    ours = _rams(_netlist(params, True, tmp_path / "prim"))
    theirs_mod = _netlist(params, False, tmp_path / "infer")
    theirs = _rams(theirs_mod)
    assert len(ours) == len(theirs) == 1
    for k in range(64):
        assert _initval(ours[0], k) == _initval(theirs[0], k), f"INITVAL_{k:02X}"
    assert int(theirs[0]["parameters"]["DATA_WIDTH_A"], 2) == data_w
    # Yosys reads through port A, the instance through port B: the same address pins
    names = _names(theirs_mod)
    lo, aw = (4, 8) if data_w == 18 else (2, 12)
    for j in range(lo, 14):
        b = theirs[0]["connections"][f"ADA{j}"][0]
        assert (names.get(b) == ("addr", j - lo)) if j - lo < aw else b == "0"

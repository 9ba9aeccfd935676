"""tarmac_mult_reg's ECP5 branch is wired like Yosys's own multiplier mapping.

Yosys ships no simulation model of MULT18X18D (share/ecp5/cells_bb.v and
share/lattice/cells_bb_ecp5.v hold a black box only), so the instantiated primitive cannot
be simulated or proved equal to the portable branch. Instead the MULT18X18D of the ECP5
branch is checked against the netlist Yosys itself makes from the portable branch (operand
flip-flops + `*` + product flip-flop) for the same target: every operand pin must carry the
same port bit (directly, instead of through a flip-flop enabled by en), every product pin
must reach the same p bit (directly, instead of through a flip-flop enabled by en, with
OREG = 1), every other pin must be tied alike but the register clock and enable, and the
settings may differ only in the register modes (and GSR, which no register here needs).
That the registers of the primitive behave as these flip-flops (clock CLK0, enable CE0, no
reset) is the vendor's documented meaning of REG_*_CLK / _CE / _RST, not proved here.
The portable branch is the one the RTL simulations run (tests/rtl/test_texture.py).
"""

from __future__ import annotations

import pytest

from tarmac import syn as synth

SOURCES = synth.core_sources("common/mult_reg")
FF_PINS = ("DI", "Q", "CE")  # TRELLIS_FF: data in, data out, clock enable
REG_PARAMS = ("REG_INPUTA_CLK", "REG_INPUTB_CLK", "REG_OUTPUT_CLK")
FREE_PARAMS = {"GSR"}


def netlist(params: dict, primitives: bool, out) -> dict:
    return synth.synth_netlist(synth.SynthJob(top="tarmac_mult_reg", target="ecp5", params=params,
                                              sources=SOURCES, build_dir=out, primitives=primitives))


def mult_view(mod: dict) -> dict:
    """The one MULT18X18D: {pin[i]: (source, via flip-flop enable or None)}, product pins
    {P[i]: (p bit, enable or None)}, other pins, parameters."""
    names = synth.port_bit_names(mod)
    ff_by_q, ff_by_d = {}, {}
    for c in mod["cells"].values():
        if c["type"] == "TRELLIS_FF":
            d, q, ce = (c["connections"][k][0] for k in FF_PINS)
            ff_by_q[q] = (d, ce)
            ff_by_d.setdefault(d, []).append((q, ce))
    mults = [c for c in mod["cells"].values() if c["type"] == "MULT18X18D"]
    assert len(mults) == 1
    m = mults[0]

    def src(b):
        if isinstance(b, str):
            return ("0" if b == "x" else b), None
        if b in names:
            return names[b], None
        if b in ff_by_q:
            d, ce = ff_by_q[b]
            return (names.get(d, "internal") if not isinstance(d, str) else d), names.get(ce, ce)
        return "internal", None

    operands, products, other = {}, {}, {}
    for pin, bits in m["connections"].items():
        for i, b in enumerate(bits):
            key = pin if len(bits) == 1 else f"{pin}[{i}]"
            if pin[0] in "AB" and pin[1:].isdigit():
                operands[pin] = src(b)
            elif pin.startswith("P") and pin[1:].isdigit():
                if b in names:
                    products[pin] = (names[b], None)
                elif b in ff_by_d:
                    (q, ce), = ff_by_d[b]
                    if q in names:
                        products[pin] = (names[q], names.get(ce, ce))
            elif m["port_directions"][pin] == "input":
                other[key] = src(b)[0]
    params = {k: v for k, v in m["parameters"].items() if k not in FREE_PARAMS}
    return {"operands": operands, "products": products, "other": other, "params": params}


def swap_ab(operands: dict) -> dict:
    return {("B" if k[0] == "A" else "A") + k[1:]: v for k, v in operands.items()}


@pytest.mark.synth
@pytest.mark.parametrize(("a_w", "b_w", "p_w", "oreg"),
                         [(12, 12, 24, 1), (12, 18, 30, 1), (12, 18, 28, 1), (12, 12, 24, 0),
                          (5, 3, 6, 1)])
def test_primitive_matches_yosys_mapping(a_w, b_w, p_w, oreg, tmp_path):
    params = {"A_W": a_w, "B_W": b_w, "P_W": p_w, "OREG": oreg}
    inferred_mod = netlist(params, False, tmp_path / "infer")
    prim_mod = netlist(params, True, tmp_path / "prim")
    inferred, prim = mult_view(inferred_mod), mult_view(prim_mod)

    # The vendor branch leaves no flip-flop or logic cell: the registers are in the DSP.
    assert [c["type"] for c in prim_mod["cells"].values()] == ["MULT18X18D"]

    # Operands: the same port bit on each pin (Yosys may put either operand on A), through
    # an en flip-flop in the portable netlist, straight in the primitive's.
    a_ops = inferred["operands"]
    assert all(ce == "en[0]" for name, ce in a_ops.values() if name[:2] in ("a[", "b["))
    assert all(ce is None for _, ce in prim["operands"].values())
    plain = {k: name for k, (name, _) in a_ops.items()}
    prim_plain = {k: name for k, (name, _) in prim["operands"].items()}
    assert plain in (prim_plain, swap_ab(prim_plain))
    used = {n for n in prim_plain.values() if n[:2] in ("a[", "b[")}
    assert used == {f"a[{i}]" for i in range(a_w)} | {f"b[{i}]" for i in range(b_w)}

    # Products: each p bit from the same P pin, through an en flip-flop with OREG = 1.
    want_ce = "en[0]" if oreg else None
    assert {k: n for k, (n, _) in inferred["products"].items()} == \
        {k: n for k, (n, _) in prim["products"].items()}
    assert {ce for _, ce in inferred["products"].values()} == {want_ce}
    assert {ce for _, ce in prim["products"].values()} == {None}
    assert sorted(n for n, _ in prim["products"].values()) == \
        sorted(f"p[{i}]" for i in range(p_w))

    # Every other input pin tied alike, but the register clock and enable.
    assert prim["other"].pop("CLK0") == "clk[0]" and prim["other"].pop("CE0") == "en[0]"
    assert inferred["other"].pop("CLK0", "0") in ("0", "1")
    assert inferred["other"].pop("CE0", "0") in ("0", "1")
    # A pin Yosys's mapping leaves unconnected (clocks, enables, resets, shift inputs: unused
    # by a multiplier without registers) is compared as "0", the primitive's tie.
    pins = set(prim["other"]) | set(inferred["other"])
    assert {k: prim["other"].get(k, "0") for k in pins} == \
        {k: inferred["other"].get(k, "0") for k in pins}

    # Same settings but the register modes.
    for k in REG_PARAMS:
        assert inferred["params"].pop(k, "NONE") == "NONE"
    assert prim["params"].pop("REG_INPUTA_CLK") == prim["params"].pop("REG_INPUTB_CLK") == "CLK0"
    assert prim["params"].pop("REG_OUTPUT_CLK") == ("CLK0" if oreg else "NONE")
    defaults = {"REG_INPUTC_CLK": "NONE", "REG_PIPELINE_CLK": "NONE", "CLK0_DIV": "ENABLED",
                "RESETMODE": "SYNC", "SOURCEB_MODE": "B_SHIFT", "MULT_BYPASS": "DISABLED"}
    for k, v in list(prim["params"].items()):
        if k.endswith(("_CE", "_RST")) and k.startswith("REG_"):
            assert v == ("CE0" if k.endswith("_CE") else "RST0")
            assert inferred["params"].pop(k, v) == v
            del prim["params"][k]
        elif k in defaults:
            assert v == defaults[k] and inferred["params"].pop(k, v) == v
            del prim["params"][k]
    assert prim["params"] == inferred["params"]

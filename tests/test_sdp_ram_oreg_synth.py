"""tarmac_sdp_ram_oreg's vendor branches are wired like Yosys's own block-RAM mapping.

No simulation model of DP16KD or RAMB18E1 ships with the open tools (both are black boxes),
so the instantiated primitives cannot be simulated. Instead each is checked against the
netlist Yosys itself makes from the portable branch (inferred array + fabric register) for
the same target: every block-RAM pin must be driven from the same port bit or constant, each
data output must reach the same rd_data bit (directly, instead of through a flip-flop enabled
by out_en), and only the output-register settings may differ. The portable branch is the one
the RTL simulations run (tests/rtl/test_common_sdp_ram_oreg.py).
"""

from __future__ import annotations


import pytest

from tarmac import syn as synth

SOURCES = synth.core_sources("common/sdp_ram_oreg")
SOURCE = SOURCES[-1]

RAM_TYPE = {"ecp5": "DP16KD", "xc6v": "RAMB18E1"}
# Flip-flop cell -> (data in, data out, clock enable) pins.
FF_PINS = {"TRELLIS_FF": ("DI", "Q", "CE"), "FDRE": ("D", "Q", "CE")}
# Output-register settings: (pin, parameter, value when the register is used).
OREG = {"ecp5": ("OCEB", "REGMODE_B", "OUTREG"), "xc6v": ("REGCEB", "DOB_REG", 1)}
# Data outputs of the read port.
DOUT = {"ecp5": ("DOB",), "xc6v": ("DOBDO", "DOPBDOP")}
# Parameters that may differ without changing what the RAM does here: reset style of an
# output that is never reset, and the unused port A's read settings.
FREE_PARAMS = {"RESETMODE", "ASYNC_RESET_RELEASE", "CLKAMUX", "CLKBMUX", "SRVAL_A", "SRVAL_B",
               "GSR"}


def netlist(target: str, params: dict, primitives: bool, out) -> dict:
    return synth.synth_netlist(synth.SynthJob(top="tarmac_sdp_ram_oreg", target=target,
                                              params=params, sources=SOURCES, build_dir=out,
                                              primitives=primitives))


def param_value(v):
    """Yosys writes integer parameters as binary strings; compare them as numbers."""
    if isinstance(v, str) and v and set(v) <= {"0", "1"} and len(v) >= 32:
        return int(v, 2)
    return v


def ram_view(mod: dict, target: str) -> list[dict]:
    """Each block RAM as {pin: source names}, its outputs as {pin[i]: rd_data bit}, params."""
    names = synth.port_bit_names(mod)
    ffs = {}
    for c in mod["cells"].values():
        if c["type"] in FF_PINS:
            d, q, ce = FF_PINS[c["type"]]
            ffs[c["connections"][d][0]] = (c["connections"][q][0], c["connections"][ce][0])
    rams = []
    for c in mod["cells"].values():
        if c["type"] != RAM_TYPE[target]:
            continue
        pins, outs, out_ce = {}, {}, set()
        for pin, bits in c["connections"].items():
            if pin.startswith(DOUT[target]):
                for i, b in enumerate(bits):
                    if b in names:
                        outs[f"{pin}[{i}]"] = names[b]
                    elif b in ffs:  # through a fabric register
                        q, ce = ffs[b]
                        if q in names:
                            outs[f"{pin}[{i}]"] = names[q]
                            out_ce.add(names.get(ce, ce))
            elif not pin.startswith(("DOA", "DOPA")):
                # 'x' (undriven, don't care) and '0' are both a tied input.
                pins[pin] = tuple(("0" if b == "x" else b) if isinstance(b, str)
                                  else names.get(b, "internal") for b in bits)
        params = {k: param_value(v) for k, v in c["parameters"].items()
                  if not k.startswith("INIT") and k not in FREE_PARAMS}
        rams.append({"pins": pins, "outs": outs, "out_ce": out_ce, "params": params})
    # Match the tiles of the two netlists by the write-data bits they store.
    return sorted(rams, key=lambda r: sorted(r["outs"].values()))


@pytest.mark.synth
@pytest.mark.parametrize("target", ["ecp5", "xc6v"])
@pytest.mark.parametrize(("data_w", "depth"), [(8, 2048), (24, 2048), (16, 1024)])
def test_primitive_matches_yosys_mapping(target, data_w, depth, tmp_path):
    params = {"DATA_W": data_w, "DEPTH": depth}
    inferred_mod = netlist(target, params, False, tmp_path / "infer")
    prim_mod = netlist(target, params, True, tmp_path / "prim")
    inferred, prim = ram_view(inferred_mod, target), ram_view(prim_mod, target)
    assert len(prim) == len(inferred) >= 1

    # The vendor branch leaves no flip-flop or logic cell: the register is in the RAM.
    assert [c["type"] for c in prim_mod["cells"].values()] == [RAM_TYPE[target]] * len(prim)

    ce_pin, reg_param, reg_on = OREG[target]
    seen = set()
    for a, b in zip(inferred, prim):
        # Same data bits, each from the same RAM output pin.
        assert a["outs"] == b["outs"]
        assert a["out_ce"] == {"out_en[0]"} and b["out_ce"] == set()
        seen |= set(b["outs"].values())
        # Same drivers on every input pin but the output register's enable.
        assert b["pins"].pop(ce_pin) == ("out_en[0]",)
        assert a["pins"].pop(ce_pin) in (("0",), ("1",))  # unused register: tied
        assert a["pins"] == b["pins"]
        # Same settings but the output register.
        assert param_value(a["params"].pop(reg_param)) in (0, "NOREG")
        assert b["params"].pop(reg_param) == reg_on
        assert a["params"] == b["params"]
    assert seen == {f"rd_data[{i}]" for i in range(data_w)}


@pytest.mark.synth
def test_synth_script_sets_the_target_define(tmp_path):
    job = synth.SynthJob(top="tarmac_sdp_ram_oreg", target="ecp5", sources=[SOURCE])
    assert "-DTARMAC_TARGET_ECP5 " in synth.yosys_script(job, [SOURCE], "s.json", "n.json")
    job = synth.SynthJob(top="tarmac_sdp_ram_oreg", target="xc6v", sources=[SOURCE],
                         primitives=False)
    assert "-D" not in synth.yosys_script(job, [SOURCE], "s.json", "n.json")

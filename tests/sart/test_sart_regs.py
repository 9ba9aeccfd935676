"""The SART register block's four faces come from one SystemRDL file, and the layer encodes right."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from tarmac.errors import TarmacError
from tarmac.sart import regs, regs_gen
from tarmac.sart.regmap import REGISTERS


def test_generated_outputs_match_the_rdl():
    """Regenerating the SV block, its package, the C header, the register map and the Python
    table from rtl/sart/tarmac_sart_regs.rdl gives the committed bytes."""
    assert regs_gen.stale() == [], "run: python -m tarmac.sart.regs_gen"


def test_c_header_agrees_with_the_python_table(tmp_path):
    """Compile the header: every register's offsetof() and every field's bit position and
    reset, as the Python layer has them."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    lines = ['#include <stdio.h>', '#include <stddef.h>', '#include "tarmac_sart_regs.h"', "int main(void) {"]
    want = []
    for name, (off, fields) in REGISTERS.items():
        lines.append(f'  printf("%u\\n", (unsigned)offsetof(tarmac_sart_regs_t, {name}));')
        want.append(off)
        for f, (lsb, w, _, reset, _) in fields.items():
            m = f"TARMAC_SART_REGS__{name}__{f.upper()}"
            lines.append(f'  printf("%u\\n", (unsigned){m}_bp); printf("%u\\n", (unsigned){m}_bw);')
            want += [lsb, w]
            if reset is not None:
                lines.append(f'  printf("%lu\\n", (unsigned long){m}_reset);')
                want.append(reset)
    lines += ["  return 0;", "}"]
    (tmp_path / "t.c").write_text("\n".join(lines) + "\n")
    subprocess.run(["cc", "-I", str(regs_gen.OUTPUTS["h"].parent), "-o", str(tmp_path / "t"),
                    str(tmp_path / "t.c")], check=True)
    got = [int(x) for x in subprocess.run([str(tmp_path / "t")], capture_output=True, text=True,
                                          check=True).stdout.split()]
    assert got == want


def test_sv_block_is_packed_and_waived_narrowly():
    sv = regs_gen.OUTPUTS["sv"].read_text()
    pkg = regs_gen.OUTPUTS["pkg"].read_text()
    assert "struct {" not in sv + pkg
    assert sv.count("lint_off") == 1 and pkg.count("lint_off") == 1


def test_encode_decode_round_trip():
    w = regs.encode("FUSION", mode=2, weight=256, k4=15)
    assert regs.decode("FUSION", w) == {"mode": 2, "weight": 256, "k4": 15}
    assert regs.encode("CLAHE") == regs.reset_value("CLAHE") == 8320 | 4 << 20
    assert regs.encode("FRAME", base=regs.encode("FRAME", width=7), height=9) == 7 | 9 << 16


@pytest.mark.parametrize("bad", [dict(weight=512), dict(colour=1), dict(mode=-1)])
def test_bad_fields_are_refused(bad):
    with pytest.raises(TarmacError):
        regs.encode("FUSION", **bad)


def test_read_only_fields_are_refused():
    with pytest.raises(TarmacError, match="read-only"):
        regs.encode("STATUS", err=1)


def test_frame_settings_name_every_per_frame_register():
    s = regs.frame_settings(256, 192, mode="hsv")
    base = ("FRAME", "CLAHE", "FILL_IR", "FILL_VIS", "FUSION", "HARRIS", "SOBEL", "IPM")
    assert set(s) == {regs.axil_name(n) for n in base}
    assert regs.decode("IPM", s[regs.axil_name("IPM")])["enable"] == 0
    # with IPM: the normalisation and both warps' 18 coefficient words too
    si = regs.frame_settings(256, 192, ipm=True)
    coefs = [f"{p}_{m}_{h}" for p in ("BEV", "EGO") for m in regs.WARP_COEFS for h in ("LO", "HI")]
    assert set(si) == {regs.axil_name(n) for n in base + ("IPM_NORM", *coefs)}
    assert regs.decode("IPM", si[regs.axil_name("IPM")])["enable"] == 1
    assert regs.decode("SOBEL", regs.frame_settings(8, 8, sobel=40)[regs.axil_name("SOBEL")]) == {"threshold": 40}
    assert regs.decode("FUSION", s[regs.axil_name("FUSION")])["mode"] == 1


def test_warp_coefficients_split_into_lo_hi_words():
    """Signed 48-bit (rows 0, 1) and 40-bit (row 2) coefficients as two's complement HI:LO, the
    identity as the registers' reset; a value beyond its width is refused."""
    from tarmac.models.sart import WARP_IDENTITY

    vals = [-(1 << 47), (1 << 47) - 1, -5, 123456789012, -1, 0, -(1 << 39), (1 << 39) - 1, -2]
    w = regs.warp_words("EGO", vals)
    for n, v in zip(regs.WARP_COEFS, vals):
        bits = 48 if n[1] in "01" else 40
        lo, hi = w[f"EGO_{n}_LO"], w[f"EGO_{n}_HI"]
        u = lo | hi << 32
        assert u < 1 << bits and (u - (1 << bits) if u >> (bits - 1) else u) == v, n
    ident = regs.warp_words("BEV", None)
    assert all(ident[k] == regs.reset_value(k) for k in ident), "the reset is the identity"
    assert ident == regs.warp_words("BEV", WARP_IDENTITY)
    with pytest.raises(TarmacError):
        regs.warp_words("BEV", [1 << 47] + [0] * 8)
    with pytest.raises(TarmacError):
        regs.warp_words("BEV", [0] * 6 + [1 << 39, 0, 0])

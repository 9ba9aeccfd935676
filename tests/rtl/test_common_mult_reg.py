"""tarmac_mult_reg's portable branch (the one simulation and xc6v build) against a register
model: random operands and enables, clock by clock. The ECP5 branch (a MULT18X18D with its
registers on) has no simulation model in the open tools; tests/test_mult_reg_synth.py checks
its wiring against Yosys's own mapping instead."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.runner import core_sources, run_sim

pytestmark = pytest.mark.rtl


def model(a, b, en, p_w, oreg):
    """p during each cycle (None while a register it reads is still unset)."""
    a_q = b_q = p_q = None
    mask = (1 << p_w) - 1
    out = []
    for k in range(len(en)):
        # during cycle k: the registers as the edges before it left them
        if oreg:
            out.append(p_q)
        else:
            out.append(None if a_q is None else (a_q * b_q) & mask)
        if en[k]:  # the edge at the end of cycle k
            p_q = None if a_q is None else (a_q * b_q) & mask
            a_q, b_q = int(a[k]), int(b[k])
    return out


@pytest.mark.parametrize(("a_w", "b_w", "p_w", "oreg"),
                         [(12, 12, 24, 1), (12, 18, 30, 1), (12, 18, 28, 1), (12, 12, 24, 0)])
def test_against_register_model(a_w, b_w, p_w, oreg):
    rng = np.random.default_rng(a_w * 100 + b_w + p_w + oreg)
    n = 300
    a = rng.integers(0, 1 << a_w, n)
    b = rng.integers(0, 1 << b_w, n)
    a[:4] = (1 << a_w) - 1  # all-ones operands: the top product bits
    b[:4] = (1 << b_w) - 1
    en = (rng.random(n) < 0.6).astype(np.int64)
    en[:3] = 1
    res = run_sim("tarmac_mult_reg", core_sources("common/mult_reg"),
                  {"A_W": a_w, "B_W": b_w, "P_W": p_w, "OREG": oreg}, "tarmac.sim.tb_vectors",
                  {"in_names": "en,a,b", "out_names": "p", "in_en": en, "in_a": a, "in_b": b})
    got = np.asarray(res["out_p"])[1:]  # during cycles 0 .. n-1
    want = model(a, b, en, p_w, oreg)
    live = [k for k in range(n) if want[k] is not None]
    assert len(live) > n // 2
    bad = [k for k in live if got[k] != want[k]]
    assert not bad, f"cycle {bad[0]}: rtl {got[bad[0]]}, model {want[bad[0]]}"
    # the test sees stalls: some cycles hold p although the operands changed
    assert any(not en[k] and a[k] != a[k - 1] for k in range(1, n))

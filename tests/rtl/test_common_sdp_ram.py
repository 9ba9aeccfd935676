"""tarmac_sdp_ram: registered read, hold while rd_en is low, read-during-write gives OLD data."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.paths import RTL_DIR
from tarmac.sim.runner import run_sim

SOURCES = [RTL_DIR / "common" / "tarmac_sdp_ram.sv"]


def sdp_ram_model(wr_en, wr_addr, wr_data, rd_en, rd_addr) -> np.ndarray:
    """rd_data as sampled at each rising edge k (see tb_sdp_ram), -1 where undefined.

    At each edge the read port registers mem[rd_addr] (when rd_en) from the array *before*
    that edge's write lands, then the write (when wr_en) updates the array.
    """
    n = len(wr_en)
    mem: dict[int, int] = {}
    reg = -1
    out = np.full(n + 2, -1, dtype=np.int64)
    # Inputs of cycle c act at edge c + 1; the tb samples at edge k the register set at k - 1.
    regs_after = []
    for c in range(n):
        if rd_en[c]:
            reg = mem.get(int(rd_addr[c]), -1)
        if wr_en[c]:
            mem[int(wr_addr[c])] = int(wr_data[c])
        regs_after.append(reg)
    for k in range(2, n + 2):
        out[k] = regs_after[k - 2]
    return out


@pytest.mark.rtl
@pytest.mark.parametrize(("data_w", "depth", "p_en"), [(8, 1024, 0.7), (18, 40, 0.5), (36, 512, 0.9)])
def test_random_ports(data_w, depth, p_en):
    rng = np.random.default_rng(depth)
    n = 6000
    wr_en = (rng.random(n) < p_en).astype(np.int64)
    rd_en = (rng.random(n) < p_en).astype(np.int64)
    # Small address range so that read-during-write to the same address happens often.
    span = min(depth, 16)
    base = rng.integers(0, depth - span + 1)
    wr_addr = base + rng.integers(0, span, size=n)
    rd_addr = np.where(rng.random(n) < 0.3, wr_addr, base + rng.integers(0, span, size=n))
    rd_addr[:20] = depth - 1  # the last word too
    wr_addr[:10] = depth - 1
    wr_data = rng.integers(0, 1 << min(data_w, 62), size=n)
    got = run_sim("tarmac_sdp_ram", SOURCES, {"DATA_W": data_w, "DEPTH": depth},
                  "tarmac.sim.tb_sdp_ram",
                  {"wr_en": wr_en, "wr_addr": wr_addr, "wr_data": wr_data,
                   "rd_en": rd_en, "rd_addr": rd_addr}, timeout_s=300)["rd_data"]
    want = sdp_ram_model(wr_en, wr_addr, wr_data, rd_en, rd_addr)
    known = want >= 0
    same_addr = int(np.sum(wr_en & rd_en & (wr_addr == rd_addr)))
    assert same_addr > 100, "the sequence must exercise read-during-write"
    bad = np.flatnonzero(known & (got != want))
    assert bad.size == 0, (f"{bad.size} mismatches; first at edge {bad[0]}: got {got[bad[0]]}, "
                           f"expected {want[bad[0]]}")
    assert known.sum() > 0.8 * n

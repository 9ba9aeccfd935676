"""tarmac_sdp_ram (one-clock read) and tarmac_sdp_ram_oreg (read latch + output register):
registered reads that hold while their enables are low; a read during a write to the same
address gives the OLD word, or, where the rule is waived (RW_CHECK=0, the oreg RAM), the
simulation's poison word (the written word inverted)."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.runner import core_sources, run_sim
from tarmac.sim.tb_sdp_ram import TAIL

SOURCES = {"tarmac_sdp_ram": core_sources("common/sdp_ram"),
           "tarmac_sdp_ram_oreg": core_sources("common/sdp_ram_oreg")}


def sdp_ram_model(wr_en, wr_addr, wr_data, rd_en, rd_addr, out_en=None, *, data_w=8,
                  read_first=True) -> np.ndarray:
    """rd_data as sampled at each rising edge k (see tb_sdp_ram), -1 where undefined.

    At each edge the read port takes mem[rd_addr] (when rd_en) from the array *before* that
    edge's write lands, then the write (when wr_en) updates the array. With ``out_en`` the
    read goes into a latch, and the output register takes the latch's previous value at
    edges where out_en is high. Without ``read_first`` (RW_CHECK=0, and the oreg RAM) a read
    colliding with a write is undefined; simulation returns the written word inverted.
    """
    n = len(wr_en)
    mask = (1 << data_w) - 1
    mem: dict[int, int] = {}
    latch = outreg = -1
    out = np.full(n + TAIL, -1, dtype=np.int64)
    # Inputs of cycle c act at edge c + 1; the tb samples at edge k the register set at k - 1.
    regs_after = []
    for c in range(n):
        if out_en is not None and out_en[c]:
            outreg = latch
        if rd_en[c]:
            latch = mem.get(int(rd_addr[c]), -1)
            if not read_first and wr_en[c] and wr_addr[c] == rd_addr[c]:
                latch = ~int(wr_data[c]) & mask
        if wr_en[c]:
            mem[int(wr_addr[c])] = int(wr_data[c])
        regs_after.append(latch if out_en is None else outreg)
    for k in range(2, n + 2):
        out[k] = regs_after[k - 2]
    return out


@pytest.mark.rtl
@pytest.mark.parametrize(("top", "data_w", "depth", "p_en", "rw_check"), [
    ("tarmac_sdp_ram", 8, 1024, 0.7, 1), ("tarmac_sdp_ram", 18, 40, 0.5, 1),
    ("tarmac_sdp_ram", 36, 512, 0.9, 1), ("tarmac_sdp_ram", 10, 1000, 0.7, 0),
    ("tarmac_sdp_ram_oreg", 8, 2048, 0.7, 0), ("tarmac_sdp_ram_oreg", 24, 1000, 0.5, 0),
])
def test_random_ports(top, data_w, depth, p_en, rw_check):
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
    ports = {"wr_en": wr_en, "wr_addr": wr_addr, "wr_data": wr_data,
             "rd_en": rd_en, "rd_addr": rd_addr}
    if top == "tarmac_sdp_ram_oreg":
        ports["out_en"] = (rng.random(n) < p_en).astype(np.int64)
    params = {"DATA_W": data_w, "DEPTH": depth}
    if top == "tarmac_sdp_ram" and not rw_check:
        params["RW_CHECK"] = 0
    got = run_sim(top, SOURCES[top], params, "tarmac.sim.tb_sdp_ram", ports,
                  timeout_s=300)["rd_data"]
    want = sdp_ram_model(**ports, data_w=data_w, read_first=bool(rw_check))
    known = want >= 0
    same_addr = int(np.sum(wr_en & rd_en & (wr_addr == rd_addr)))
    assert same_addr > 100, "the sequence must exercise read-during-write"
    bad = np.flatnonzero(known & (got != want))
    assert bad.size == 0, (f"{bad.size} mismatches; first at edge {bad[0]}: got {got[bad[0]]}, "
                           f"expected {want[bad[0]]}")
    assert known.sum() > 0.8 * n

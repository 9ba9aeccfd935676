"""tarmac_delay against tarmac.models.common.delay_line: random words and enables."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.common import delay_line
from tarmac.sim.runner import core_sources, run_sim

pytestmark = pytest.mark.rtl


@pytest.mark.parametrize("depth,reset", [(3, 1), (5, 0), (0, 0)])
def test_delay_line(depth, reset):
    rng = np.random.default_rng(depth)
    n = 400
    d = rng.integers(0, 1 << 12, n)
    en = (rng.random(n) < 0.7).astype(np.int64)
    en[:20] = 1  # fill the line early
    rst = np.zeros(n, dtype=np.int64)
    rst[:2] = 1
    res = run_sim("tarmac_delay", core_sources("common/delay"),
                  {"DATA_W": 12, "DEPTH": depth, "RESET": reset}, "tarmac.sim.tb_vectors",
                  {"in_names": "rst,en,d", "out_names": "q", "in_rst": rst, "in_en": en,
                   "in_d": d})
    got = np.asarray(res["out_q"])[1:]  # during cycles 0 .. n-1
    # From cycle 2 on (reset released): the model with registers starting at 0 after reset.
    live = slice(2, None)
    want = np.empty(n, dtype=np.int64)
    want[live] = delay_line(d[2:], en[2:].astype(bool), depth)
    if depth == 0:
        want[:2] = d[:2]
        np.testing.assert_array_equal(got, want)
        return
    if not reset:
        # No reset: a stage holds its power-up value until a word reaches it.
        first = np.flatnonzero(np.cumsum(en[2:]) >= depth)[0] + 1 + 2
        live = slice(int(first), None)
    bad = np.flatnonzero(got[live] != want[live])
    assert bad.size == 0, (f"cycle {bad[0] + live.start}: rtl {got[live][bad[0]]}, "
                           f"model {want[live][bad[0]]}")

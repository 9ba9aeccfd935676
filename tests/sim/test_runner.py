"""The simulation runner: build cache, input/output round trip, failures, time limits."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tarmac.sim import runner
from tarmac.sim.runner import SimulationFailed, build, build_hash, core_sources, run_sim

SKID = core_sources("common/skid_buffer")
TB = "tarmac.sim.tb_selftest"


@pytest.mark.rtl
def test_build_is_cached_and_keyed():
    a = build("tarmac_skid_buffer", SKID, {"DATA_W": 10})
    marker = a / runner._MARKER
    stamp = marker.stat().st_mtime_ns
    t0 = time.perf_counter()
    b = build("tarmac_skid_buffer", SKID, {"DATA_W": 10})
    assert b == a
    assert marker.stat().st_mtime_ns == stamp, "an unchanged configuration was rebuilt"
    assert time.perf_counter() - t0 < 5.0
    assert (a / "tarmac_skid_buffer").is_file()
    assert build_hash("tarmac_skid_buffer", SKID, {"DATA_W": 10}) != build_hash(
        "tarmac_skid_buffer", SKID, {"DATA_W": 11})


def test_hash_covers_source_contents(tmp_path):
    src = tmp_path / "m.sv"
    src.write_text("module m; endmodule\n")
    h1 = build_hash("m", [src], {})
    src.write_text("module m; logic a; endmodule\n")
    assert build_hash("m", [src], {}) != h1


@pytest.mark.rtl
def test_inputs_outputs_round_trip():
    arr = np.arange(12, dtype=np.int64).reshape(3, 4)
    out = run_sim("tarmac_skid_buffer", SKID, {"DATA_W": 10}, TB,
                  {"arr": arr, "k": 7, "f": 2.5, "name": "random"}, testcase="echo")
    np.testing.assert_array_equal(out["arr"], arr)
    assert out["arr"].dtype == np.int64
    assert (out["k"], out["f"], out["name"], out["n_inputs"]) == (7, 2.5, "random", 4)


@pytest.mark.rtl
def test_failure_message_reaches_caller():
    with pytest.raises(SimulationFailed, match="selftest-marker: x was not 1"):
        run_sim("tarmac_skid_buffer", SKID, {"DATA_W": 10}, TB, {"x": 2}, testcase="fails")


@pytest.mark.rtl
def test_sink_timeout_fails_the_run():
    with pytest.raises(SimulationFailed, match="0 of 16 beats received after 500 cycles"):
        run_sim("tarmac_skid_buffer", SKID, {"DATA_W": 10}, TB, {}, testcase="sink_timeout")


@pytest.mark.rtl
def test_wall_clock_timeout_kills_a_hung_simulation():
    t0 = time.perf_counter()
    with pytest.raises(SimulationFailed, match="wall-clock timeout of 5 s"):
        run_sim("tarmac_skid_buffer", SKID, {"DATA_W": 10}, TB, {}, testcase="wall_hang",
                timeout_s=5)
    assert time.perf_counter() - t0 < 60


@pytest.mark.rtl
def test_unknown_testcase_is_an_error():
    with pytest.raises(SimulationFailed, match="no cocotb test ran"):
        run_sim("tarmac_skid_buffer", SKID, {"DATA_W": 10}, TB, {}, testcase="no_such_test")

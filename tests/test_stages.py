"""tarmac.stages: one entry point per core, the same backend switch for every command.

The RTL backend itself is exercised by tests/calib/test_calib_cli.py (undistort --backend
rtl equals the model) and tests/rtl/test_remap.py; here its contract is checked with a fake
wrapper, so no Verilator build is needed.
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from tarmac import stages
from tarmac.errors import TarmacError
from tarmac.models.remap import pack_words, remap_model


def _identity(h: int, w: int) -> np.ndarray:
    x0 = np.tile(np.arange(w), (h, 1))
    return pack_words(x0, np.zeros((h, w), int), 0, 0)


def test_remap_is_discovered_with_its_inputs_and_settings():
    assert "remap" in stages.list_stages()
    st = stages.get_stage("remap")
    assert st.inputs == ("frame", "table") and st.settings == {"n_lines": 256, "fill": 0}


def test_model_backend_is_the_golden_model():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (12, 16), dtype=np.uint8)
    x0 = np.tile(np.arange(16)[::-1], (12, 1))  # mirror: not the identity
    table = pack_words(x0, np.zeros((12, 16), int), 32, 16)
    out, info = stages.run("remap", {"frame": img, "table": table}, {"n_lines": 16, "fill": 3})
    want, flags = remap_model(img, table, n_lines=16, fill=3, return_flags=True)
    assert np.array_equal(out, want) and info == flags


def test_bad_names_are_clear_errors():
    img, table = np.zeros((4, 4), np.uint8), _identity(4, 4)
    with pytest.raises(TarmacError, match=r"no stage 'nope' \(stages: .*remap"):
        stages.run("nope", {})
    with pytest.raises(TarmacError, match=r"backend must be one of model, rtl \(got 'fpga'\)"):
        stages.run("remap", {"frame": img, "table": table}, backend="fpga")
    with pytest.raises(TarmacError, match="has no setting lines"):
        stages.run("remap", {"frame": img, "table": table}, {"lines": 8})
    with pytest.raises(TarmacError, match="missing: table"):
        stages.run("remap", {"frame": img})
    with pytest.raises(TarmacError, match="unknown: mask"):
        stages.run("remap", {"frame": img, "table": table, "mask": img})


def test_model_value_error_becomes_a_tarmac_error():
    with pytest.raises(TarmacError, match="shape|size|table"):
        stages.run("remap", {"frame": np.zeros((4, 4), np.uint8), "table": _identity(4, 3)})


def test_rtl_wrapper_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "tarmac.sim.remap_rtl", None)  # import now raises
    with pytest.raises(TarmacError, match="--backend rtl needs .*tarmac.sim.remap_rtl"):
        stages.run("remap", {"frame": np.zeros((4, 4), np.uint8), "table": _identity(4, 4)},
                   backend="rtl")


def test_rtl_backend_contract_and_failure(monkeypatch):
    """run() calls run_remap_rtl(frame, table, n_lines=, fill=); failures become one line."""
    calls = []

    def fake_ok(frame, table, *, n_lines=256, fill=0, **kw):
        assert isinstance(table, np.ndarray) and table.dtype == np.uint32  # the words, never a DecodedTable
        calls.append((frame.shape, table.shape, n_lines, fill))
        return np.zeros_like(frame), {"status_err": 0}

    def fake_fail(frame, table, **kw):
        raise RuntimeError("Verilator build failed\nlong log line 2")

    mod = types.ModuleType("tarmac.sim.remap_rtl")
    monkeypatch.setitem(sys.modules, "tarmac.sim.remap_rtl", mod)
    img, table = np.zeros((12, 16), np.uint8), _identity(12, 16)
    mod.run_remap_rtl = fake_ok
    out, info = stages.run("remap", {"frame": img, "table": table}, {"n_lines": 128, "fill": 3},
                           backend="rtl")
    assert calls == [((12, 16), (12, 16), 128, 3)] and info == {"status_err": 0}
    from tarmac.models.remap import DecodedTable

    stages.run("remap", {"frame": img, "table": DecodedTable(table, 128)}, {"n_lines": 128, "fill": 3}, backend="rtl")
    assert calls[-1] == ((12, 16), (12, 16), 128, 3)
    mod.run_remap_rtl = fake_fail
    with pytest.raises(TarmacError, match=r"^the RTL backend failed: Verilator build failed$"):
        stages.run("remap", {"frame": img, "table": table}, backend="rtl")


def test_a_new_stage_needs_only_its_own_module(tmp_path, monkeypatch):
    """A module dropped into the package is found; nothing central lists it."""
    (tmp_path / "invert.py").write_text(
        "INPUTS = ('frame',)\nSETTINGS = {'max': 255}\n"
        "def model(inputs, settings):\n    return settings['max'] - inputs['frame'], {}\n"
        "def rtl(inputs, settings):\n    raise RuntimeError('no RTL yet')\n")
    monkeypatch.setattr(stages, "__path__", [*stages.__path__, str(tmp_path)])
    monkeypatch.delitem(sys.modules, "tarmac.stages.invert", raising=False)
    try:
        assert "invert" in stages.list_stages()
        out, _ = stages.run("invert", {"frame": np.array([0, 5])}, {"max": 9})
        assert out.tolist() == [9, 4]
        with pytest.raises(TarmacError, match="the RTL backend failed: no RTL yet"):
            stages.run("invert", {"frame": np.array([0])}, backend="rtl")
    finally:
        sys.modules.pop("tarmac.stages.invert", None)

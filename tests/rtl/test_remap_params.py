"""One set of parameter ranges and one word format for model, RTL backend, RTL and datasheet.

``tarmac.models.remap.PARAMS`` / ``WORD_FIELDS`` are the definition; here the RTL is
elaborated (Verilator lint) on both sides of every bound and must accept exactly what the
spec accepts, its coefficient-word slices must match the fields, and the datasheet's
parameter table must state each range as the spec describes it.
"""

from __future__ import annotations

import re
import subprocess

import pytest

from tarmac.models.remap import PARAMS, WORD_FIELDS, check_params, reach
from tarmac.paths import REPO_ROOT, RTL_DIR
from tarmac.sim.remap_rtl import parameters
from tarmac.sim.runner import core_sources
from tarmac.sim.toolchain import setup_verilator

BASE = {"DATA_W": 8, "MAX_W": 48, "MAX_H": 32, "N_LINES": 16}


def _candidates(name):
    s = PARAMS[name]
    step = s.multiple
    vals = {s.lo, s.hi, s.lo - step, s.hi + step}
    if s.pow2:
        vals |= {s.lo + 1, s.hi - 1, 3 * s.lo}
    if s.multiple > 1:
        vals |= {s.lo + 1, s.hi - 1}
    return sorted(v for v in vals if v > 0)


CASES = [(n, v) for n in PARAMS for v in _candidates(n)]


@pytest.mark.rtl
@pytest.mark.parametrize("name,value", CASES, ids=[f"{n}={v}" for n, v in CASES])
def test_rtl_elaboration_agrees_with_spec(name, value):
    setup_verilator()
    params = dict(BASE, **{name: value})
    # -Wno-fatal: Verilator reports $fatal at elaboration as a USERFATAL warning; other
    # warnings of odd (rejected) sizes must not decide the outcome.
    cmd = ["verilator", "--lint-only", "-Wall", "-Wno-fatal", "--top-module", "tarmac_remap"]
    cmd += [f"-G{k}={v}" for k, v in params.items()] + [str(p) for p in core_sources("remap")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    log = proc.stdout + proc.stderr
    rtl_ok = proc.returncode == 0 and "USERFATAL" not in log
    spec_ok = PARAMS[name].ok(value)
    assert rtl_ok == spec_ok, f"{name}={value}: RTL {'accepts' if rtl_ok else 'rejects'}, " \
                              f"spec {'accepts' if spec_ok else 'rejects'}\n{log[-2000:]}"
    if not rtl_ok:
        assert f"tarmac_remap: {name}" in log, log[-2000:]


def test_model_and_backend_use_the_spec():
    with pytest.raises(ValueError, match=r"N_LINES must be a power of two within 8\.\.512"):
        reach(1024)
    assert reach(512) == (255, 254)
    with pytest.raises(ValueError, match="N_LINES"):
        parameters(1, 64, 64, 12)
    with pytest.raises(ValueError, match="MAX_W"):
        parameters(1, 4000, 64, 16)
    with pytest.raises(ValueError, match="unknown"):
        check_params(LINES=16)
    assert parameters(3, 31, 20, 16) == {"DATA_W": 24, "MAX_W": 32, "MAX_H": 20, "N_LINES": 16}


def test_rtl_word_slices_match_the_fields():
    text = (RTL_DIR / "remap" / "tarmac_remap_issue.sv").read_text()
    for name, (lsb, width, _signed) in WORD_FIELDS.items():
        m = re.search(rf"assign\s+c_{name}\s*=\s*coef_word\[(\d+):(\d+)\];", text)
        assert m, f"no slice for {name} in tarmac_remap_issue.sv"
        assert (int(m.group(1)), int(m.group(2))) == (lsb + width - 1, lsb), name
    total = sum(w for _, w, _ in WORD_FIELDS.values())
    assert total == 32


def test_datasheet_parameter_table():
    doc = (REPO_ROOT / "docs" / "cores" / "remap.md").read_text()
    for name, spec in PARAMS.items():
        row = re.search(rf"^\| `{name}` \|.*$", doc, re.MULTILINE)
        assert row, f"datasheet has no row for {name}"
        assert spec.describe() in row.group(0), f"{name}: row says {row.group(0)!r}, " \
                                                f"spec {spec.describe()!r}"

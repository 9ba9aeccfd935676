"""Verilator -Wall lint of every SystemVerilog file under rtl/ (one test per file).

Each file is linted as its own top (house style: the module is named after the file), with
rtl/common and the file's own folder on the library search path for its dependencies.
Waivers belong inline, in the source, with a one-line reason.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from tarmac.paths import RTL_DIR
from tarmac.sim.toolchain import setup_verilator

SV_FILES = sorted(RTL_DIR.rglob("*.sv"))
# Verilator finds modules on the -y path but not packages: they are named first.
PACKAGES = sorted(RTL_DIR.rglob("*_pkg.sv"))
_MODULE_RE = re.compile(r"^\s*module\s+(\w+)", re.MULTILINE)


def _id(p: Path) -> str:
    return str(p.relative_to(RTL_DIR))


def test_rtl_files_exist():
    assert any(p.parent.name == "common" for p in SV_FILES), f"no .sv files under {RTL_DIR}/common"


@pytest.mark.parametrize("sv", SV_FILES, ids=[_id(p) for p in SV_FILES])
def test_verilator_lint(sv: Path):
    setup_verilator()
    text = sv.read_text()
    modules = _MODULE_RE.findall(text)
    cmd = ["verilator", "--lint-only", "-Wall", "-y", str(RTL_DIR / "common"), "-y", str(sv.parent)]
    # a core's formal checker builds on the shared checkers (rtl/common/formal)
    if sv.parent.name == "formal" and sv.parent != RTL_DIR / "common" / "formal":
        cmd += ["-y", str(RTL_DIR / "common" / "formal")]
    # a core built on another core (warp on remap) finds it in its folder
    for d in sorted(p for p in RTL_DIR.iterdir() if p.is_dir() and p not in (sv.parent, RTL_DIR / "common")):
        cmd += ["-y", str(d)]
    if modules:
        # The file's own module when it is named after the file, else its first module.
        top = sv.stem if sv.stem in modules else modules[0]
        cmd += ["--top-module", top]
    cmd += [str(p) for p in PACKAGES if p != sv]
    cmd.append(str(sv))
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    report = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0:
        pytest.fail(f"verilator lint of {_id(sv)} failed:\n{report}", pytrace=False)
    # -Wall warnings are errors by default; belt and braces for a -Wno-fatal in a future flag set.
    assert "%Warning" not in report, report

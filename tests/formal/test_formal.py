"""Formal proofs of the stream contract (docs/formal.md): the proofs pass, broken variants fail.

The common blocks prove by k-induction in seconds (default run); the cores' deep bounded checks
and remap's broken variant take minutes and are marked slow. The default-run proofs take
seconds: they run capped at three minutes (sby.DEFAULT_RUN_CAP_S), at or below the machine-lock
threshold (sby.LOCK_ABOVE_S), so they run without the tool lock; the slow ones wait for it.
"""

from __future__ import annotations

import dataclasses
import re

import pytest

from tarmac.formal import bindings, sby, variants

BINDINGS = bindings.bindings()
PROOFS = [(b.name, p.name) for b in BINDINGS.values() for p in b.proofs]


def _proof(core: str, name: str):
    b = BINDINGS[core]
    return b, next(p for p in b.proofs if p.name == name)


def test_every_block_is_bound():
    """Every common block and core on main has a binding (a new core adds its own manifest)."""
    modules = {b.module for b in BINDINGS.values()}
    for m in ("tarmac_skid_buffer", "tarmac_sync_fifo", "tarmac_line_buffer", "tarmac_sdp_ram",
              "tarmac_sdp_ram_oreg", "tarmac_threshold", "tarmac_window", "tarmac_remap",
              "tarmac_fusion", "tarmac_warp", "tarmac_sobel", "tarmac_harris", "tarmac_clahe",
              "tarmac_census", "tarmac_join2"):
        assert m in modules, f"{m} has no *.formal.yaml binding"


#: Tops that have no binding yet, with the reason; each is a known gap named in docs/formal.md,
#: and the test below fails as soon as one gets a binding (so the list cannot go stale).
NOT_YET_BOUND = {
}


def test_every_top_module_is_bound():
    """Every core's top module (its .core's toplevel under rtl/<core>/) has a binding."""
    from tarmac import paths
    from tarmac.syn import cores

    modules = {b.module for b in BINDINGS.values()}
    tops = {cores.core_top(d.name) for d in paths.RTL_DIR.iterdir()
            if d.is_dir() and d.name != "common" and (d / f"tarmac_{d.name}.core").is_file()}
    assert tops, "no core found under rtl/"
    missing = tops - modules - set(NOT_YET_BOUND)
    assert not missing, f"cores without a binding: {sorted(missing)}"
    stale = set(NOT_YET_BOUND) & modules
    assert not stale, f"bound now, drop from NOT_YET_BOUND: {sorted(stale)}"


def test_shared_checker_binds_with_expressions():
    """A checker shared by several cores gets constants and the module's own names."""
    text = BINDINGS["sobel"].bind_text()
    assert text.startswith("bind tarmac_sobel tarmac_video_checker #(.IN_W(24), .OUT_W(32), "
                           ".MAX_W(MAX_W), .MAX_H(MAX_H), .CW(XW)"), text
    assert BINDINGS["sdp_ram"].checker == BINDINGS["sdp_ram_oreg"].checker == "tarmac_ram_checker"


def test_bind_text():
    b = BINDINGS["sync_fifo"]
    text = b.bind_text()
    assert text.startswith("bind tarmac_sync_fifo tarmac_sync_fifo_checker #(.DATA_W(DATA_W), "
                           ".DEPTH(DEPTH))"), text
    assert ".f_mem(u_ram.gen_mem.mem_q)" in text


def test_cutpoints_in_job_text(tmp_path):
    """A proof's cut points become yosys `cutpoint` commands after elaboration."""
    b, pr = _proof("harris", "w4h4_cut")
    assert pr.cutpoints[0] == "w:r"
    text = sby.job_text(b, pr, list(b.sources), tmp_path / "bind.sv")
    script = text.split("[script]")[1].splitlines()
    assert script.index("cutpoint w:r") == script.index("prep -top tarmac_harris") + 1
    assert "opt_clean" in script
    _, plain = _proof("harris", "cover2")
    assert "\ncutpoint " not in sby.job_text(b, plain, list(b.sources), tmp_path / "bind.sv")


def test_default_run_cap_below_lock_threshold():
    """The default-run proofs' cap and the machine-lock threshold are two numbers; the first
    may not exceed the second, or the default run would wait behind synthesis for the lock."""
    assert sby.DEFAULT_RUN_CAP_S <= sby.LOCK_ABOVE_S < sby.DEFAULT_TIMEOUT_S


def test_nomem_in_job_text(tmp_path):
    """A proof with `nomem` maps the memories to registers after the cut points."""
    b, pr = _proof("harris", "w4h4_cut")
    assert pr.nomem
    script = sby.job_text(b, pr, list(b.sources), tmp_path / "bind.sv").split("[script]")[1]
    lines = script.splitlines()
    assert lines.index("memory_map -formal") > max(i for i, ln in enumerate(lines)
                                                   if ln.startswith("cutpoint "))
    _, plain = _proof("harris", "cover2")
    assert "memory_map" not in sby.job_text(b, plain, list(b.sources), tmp_path / "bind.sv")


@pytest.mark.formal
@pytest.mark.parametrize(
    "core,proof",
    [pytest.param(c, p, marks=[pytest.mark.slow] if _proof(c, p)[1].slow else [])
     for c, p in PROOFS],
    ids=[f"{c}-{p}" for c, p in PROOFS],
)
def test_proof(core, proof):
    b, pr = _proof(core, proof)
    r = sby.run_proof(b, pr, timeout_s=sby.DEFAULT_TIMEOUT_S if pr.slow else sby.DEFAULT_RUN_CAP_S)
    assert r.status == "PASS", (
        f"{core}:{proof} {r.status}: failed {r.failed} at step {r.step}, trace {r.trace}\n"
        f"{r.log_tail}")
    if pr.mode == "cover":
        # The cover names the step at which two whole output frames (active search: result
        # packets) have left the core.
        assert r.cell("cover").startswith("reached: "), r.cell("cover")
        assert re.search(r"cover_two_(frames|packets) at step \d+", r.cell("cover")), r.cell("cover")
    else:
        assert r.cell("stable") == ("proven" if pr.mode == "prove"
                                    else f"bounded to depth {pr.depth}")


@pytest.mark.formal
@pytest.mark.parametrize(
    "variant",
    [pytest.param(v, marks=[pytest.mark.slow] if v.slow else []) for v in variants.VARIANTS],
    ids=[f"{v.core}-{v.name}" for v in variants.VARIANTS],
)
def test_broken_variant_is_rejected(variant):
    """Each kind of property rejects a deliberately broken copy, with a trace."""
    b, pr = _proof(variant.core, variant.proof)
    pr = dataclasses.replace(pr, mode="bmc", depth=variant.depth,
                             defines=(*pr.defines, "TARMAC_FORMAL_NO_INV"))
    r = sby.run_proof(b, pr, patches=list(variant.patches), variant=variant.name,
                      timeout_s=sby.DEFAULT_TIMEOUT_S if variant.slow else sby.DEFAULT_RUN_CAP_S)
    assert r.status == "FAIL", f"{variant.name}: {r.status}, expected FAIL\n{r.log_tail}"
    assert variant.kind in r.failed_kinds(), (
        f"{variant.name}: failed {r.failed}, expected a {variant.kind}_* property")
    assert r.trace is not None and r.trace.is_file(), f"no trace: {r.trace}"
    assert r.cell(variant.kind).startswith("FAILED at step")


@pytest.mark.formal
def test_patch_must_apply():
    b, pr = _proof("skid_buffer", "w4")
    with pytest.raises(Exception, match="text not found in exactly one source"):
        sby.run_proof(b, pr, patches=[sby.Patch("tarmac_skid_buffer.sv", "no such line", "")],
                      variant="nopatch", timeout_s=sby.DEFAULT_RUN_CAP_S)


@pytest.mark.formal
def test_prove_command_table(capsys):
    from tarmac.cli import main

    assert main(["prove", "skid_buffer", "--timeout", "60"]) == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.strip()}
    for kind in ("stable", "reset", "count", "order", "resp", "inv"):
        assert "proven" in lines[kind], out
    assert "skid_buffer:w4: PASS (prove" in out


@pytest.mark.formal
def test_prove_command_broken_exit_status(capsys):
    from tarmac.cli import main

    assert main(["prove", "sync_fifo", "--broken", "--timeout", "60"]) == 0   # all rejected
    out = capsys.readouterr().out
    assert "sync_fifo:duplicate" in out and "rejected" in out and "NOT REJECTED" not in out

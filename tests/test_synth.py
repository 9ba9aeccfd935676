"""Synthesis flow: report parsers on saved tool output, and real Yosys/nextpnr runs.

The ``synth`` tests run the tools on tiny blocks (a few seconds each); the remap-sized
runs are ``slow``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tarmac import cli
from tarmac import syn as synth
from tarmac.errors import TarmacError

FIXTURES = Path(__file__).parent / "synth_fixtures"


def _fixture_job(top: str, target: str, tmp_path: Path, **kw) -> synth.SynthJob:
    """A job on a fixture core of tests/synth_fixtures, sources from its .core."""
    core = "fixture/" + top.removeprefix("tarmac_fixture_")
    return synth.SynthJob(
        top=top, target=target, sources=synth.core_sources(core, FIXTURES),
        build_dir=tmp_path / f"{top}_{target}", **kw,
    )


# ------------------------------------------------------------------ parsers (no tools)


def test_parse_yosys_stat_hierarchical_totals():
    stat = json.loads((FIXTURES / "mac_xc6v_hier.stat.json").read_text())
    cells = synth.parse_yosys_stat(stat)
    # The DSP lives in the submodule; the instance itself is not a cell type.
    assert cells == {"DSP48E1": 1, "FDRE": 32}


def test_parse_yosys_stat_without_design_section_sums_modules():
    stat = {"modules": {"\\top": {"num_cells_by_type": {"LUT6": 3, "sub": 1}},
                        "\\sub": {"num_cells_by_type": {"LUT6": 2, "FDRE": 4}}}}
    assert synth.parse_yosys_stat(stat) == {"FDRE": 4, "LUT6": 5}


def test_xc6v_resources_columns():
    cells = {"FDRE": 10, "FDSE": 2, "FDCE": 1, "LUT1": 1, "LUT3": 4, "LUT6": 5,
             "SRLC32E": 2, "RAM64M": 3, "RAM32X1D": 1, "CARRY4": 7, "MUXF7": 9,
             "RAMB36E1": 3, "RAMB18E1": 3, "DSP48E1": 4}
    r = synth.xc6v_resources(cells)
    assert (r["ff"], r["lut"], r["srl"], r["lutram"]) == (13, 10, 2, 4)
    assert (r["ramb36e1"], r["ramb18e1"], r["bram36_equiv"], r["dsp48e1"]) == (3, 3, 4.5, 4)
    assert r["carry4"] == 7


def test_parse_nextpnr_report_failing_clock():
    rep = json.loads((FIXTURES / "mac_ecp5_400mhz.report.json").read_text())
    p = synth.parse_nextpnr_report(rep)
    assert p["utilization"]["MULT18X18D"] == 1
    assert p["utilization"]["TRELLIS_FF"] == 64
    assert p["fmax"]["clk"]["constraint_mhz"] == 400.0
    assert 150.0 < p["fmax"]["clk"]["achieved_mhz"] < 400.0
    cp = p["critical_path"]
    assert cp["delay_ns"] == pytest.approx(cp["logic_ns"] + cp["routing_ns"], abs=2e-3)
    # The path's period agrees with the reported Fmax (single clock, no other path).
    assert 1000.0 / cp["delay_ns"] == pytest.approx(p["fmax"]["clk"]["achieved_mhz"], rel=1e-3)
    assert any("tarmac_fixture_mul.sv" in s for s in cp["hdl_sources"])


def test_parse_nextpnr_log_takes_post_route_figure():
    text = (FIXTURES / "mac_ecp5_400mhz.nextpnr.log").read_text()
    fmax = synth.parse_nextpnr_log(text)
    # The log has a pre-route estimate (212.72 MHz) then the routed result (187.34 MHz).
    assert "212.72 MHz" in text
    assert fmax == {"clk": {"achieved_mhz": 187.34, "constraint_mhz": 400.0, "pass": False}}
    rep = json.loads((FIXTURES / "mac_ecp5_400mhz.report.json").read_text())
    assert fmax["clk"]["achieved_mhz"] == pytest.approx(rep["fmax"]["clk"]["achieved"], abs=0.01)


def test_parse_nextpnr_log_pass_and_several_clocks():
    text = ("Info: Max frequency for clock 'clk': 300.00 MHz (PASS at 150.00 MHz)\n"
            "Info: Max frequency for clock 'pix_clk$glb': 99.50 MHz (FAIL at 100.00 MHz)\n")
    assert synth.parse_nextpnr_log(text) == {
        "clk": {"achieved_mhz": 300.0, "constraint_mhz": 150.0, "pass": True},
        "pix_clk$glb": {"achieved_mhz": 99.5, "constraint_mhz": 100.0, "pass": False},
    }


def test_fixture_core_sources_dependencies_first():
    assert [p.name for p in synth.core_sources("fixture/mac", FIXTURES)] == [
        "tarmac_fixture_mul.sv", "tarmac_fixture_mac.sv"]
    assert synth.get_core("tarmac:fixture:pipe2", FIXTURES).config_params("w7") == {"DATA_W": 7}


def test_core_descriptions_and_params():
    remap = synth.get_core("remap")
    assert remap.config_params("xga") == {"MAX_W": 1024, "MAX_H": 768, "N_LINES": 256, "DATA_W": 8}
    assert remap.config_params("vga")["MAX_W"] == 640
    assert remap.syn_configs["vga_rgb"].targets == ("xc6v",)  # 240 DP16KD > 208 on ECP5
    assert remap.default_config == "vga"
    with pytest.raises(TarmacError, match="no synthesis configuration 'qvga'"):
        remap.config_params("qvga")
    with pytest.raises(TarmacError, match="unknown core"):
        synth.get_core("nope")
    assert synth.parse_param("MAX_W=0x400") == ("MAX_W", 1024)
    for bad in ("MAX_W", "MAX_W=wide", "1X=3"):
        with pytest.raises(TarmacError):
            synth.parse_param(bad)


def test_yosys_script_sets_all_params_in_one_chparam():
    job = synth.SynthJob(top="tarmac_x", target="xc6v", params={"A": 1, "B": 2})
    script = synth.yosys_script(job, [Path("/r/tarmac_x.sv")], "s.json", "n.json")
    assert "chparam -set A 1 -set B 2 tarmac_x" in script
    assert script.count("chparam") == 1
    assert "synth_xilinx -family xc6v -top tarmac_x -flatten -noiopad -noclkbuf" in script


def test_nextpnr_argv_appends_configuration_options():
    job = synth.SynthJob(top="tarmac_x", target="ecp5", freq_mhz=120.0)
    base = synth.nextpnr_argv(job, 3, "_s3")
    assert base[-4:] == ["--report", "report_s3.json", "-l", "nextpnr_s3.log"]
    assert "--router" not in base and base[base.index("--seed") + 1] == "3"
    job.nextpnr_args = ["--router", "router2"]
    argv = synth.nextpnr_argv(job, 3, "_s3")
    # The configuration's options come after the flow's, before report and log names.
    assert argv == base[:-4] + ["--router", "router2"] + base[-4:]


def test_core_nextpnr_options(tmp_path):
    # The committed configurations keep nextpnr's defaults (the top's VGA build routes with
    # router1 since its remaps have 32 lines); a configuration's own options parse as below.
    for name in ("sart", "remap"):
        assert all(c.nextpnr == () for c in synth.get_core(name).syn_configs.values())
    fixture = (FIXTURES / "tarmac_fixture_pipe2.core").read_text()
    (tmp_path / "tarmac_fixture_pipe2.sv").write_text("")
    line = "  syn_w7: {default_tool: yosys, filesets: [rtl], toplevel: tarmac_fixture_pipe2, " \
           "parameters: [DATA_W=7]}"
    assert line in fixture

    def parse(tools: str):
        core = tmp_path / "tarmac_fixture_pipe2.core"
        core.write_text(fixture.replace(line, line[:-1] + f", tools: {{tarmac: {tools}}}}}"))
        return synth.parse_core(core).syn_configs["w7"]

    assert parse("{nextpnr: [--router, router2, --placer, heap]}").nextpnr == (
        "--router", "router2", "--placer", "heap")
    for bad, msg in (("{nextpnr: --router}", "must be a list"),
                     ("{nextpnr: [--router, 2]}", "must be a list"),
                     ("{nextpnr: [router2]}", "is not an option"),
                     ("{nextpnr: [--seed, '4']}", "--seed is set by the flow"),
                     ("{nextpnr: [--threads=2]}", "--threads=2 is set by the flow"),
                     ("{targets: [xc6v], nextpnr: [--router, router2]}", "not run on ecp5")):
        with pytest.raises(TarmacError, match=msg):
            parse(bad)


def test_cli_passes_configuration_nextpnr_options(monkeypatch, capsys):
    seen = []

    def fake_run(job):
        seen.append(job)
        raise TarmacError("stop here")

    import dataclasses
    real_get_core = synth.get_core

    def get_core(name, root=None):   # sart's vga configuration as if its .core asked for router2
        core = real_get_core(name, root)
        if core.name != "sart":
            return core
        cfgs = dict(core.syn_configs)
        cfgs["vga"] = dataclasses.replace(cfgs["vga"], nextpnr=("--router", "router2"))
        return dataclasses.replace(core, syn_configs=cfgs)

    monkeypatch.setattr(synth, "run_synth", fake_run)
    monkeypatch.setattr(synth, "get_core", get_core)
    assert cli.main(["synth", "sart", "--config", "vga", "--target", "ecp5"]) == 2
    assert cli.main(["synth", "remap", "--config", "vga", "--target", "ecp5"]) == 2
    assert [j.nextpnr_args for j in seen] == [["--router", "router2"], []]


# ------------------------------------------------------------------ real tool runs


@pytest.mark.synth
@pytest.mark.parametrize("target", synth.TARGETS)
def test_two_stage_register_exact_ff_count(target, tmp_path):
    r = synth.run_synth(_fixture_job("tarmac_fixture_pipe2", target, tmp_path,
                                     params={"DATA_W": 7}))
    assert r["resources"]["ff"] == 14
    if target == "xc6v":
        assert r["resources"]["lut"] == 0 and r["resources"]["srl"] == 0
    else:
        assert r["resources"]["lut4"] == 0
        assert r["timing"]["fmax_mhz"] > synth.DEFAULT_FREQ_MHZ


@pytest.mark.synth
@pytest.mark.parametrize("target", synth.TARGETS)
def test_multiplier_maps_to_one_dsp(target, tmp_path):
    r = synth.run_synth(_fixture_job("tarmac_fixture_mac", target, tmp_path))
    res = r["resources"]
    if target == "xc6v":
        assert res["dsp48e1"] == 1
        assert res["lut"] == 0
    else:
        assert res["mult18x18d"] == 1
        assert res["comb"] < 8  # no soft multiplier
        t = r["timing"]
        assert set(t["fmax"]) == {"clk"}
        assert t["fmax_mhz"] > 0 and t["met"] == (t["fmax_mhz"] >= 150.0)
        assert t["critical_path"]["delay_ns"] > 0


@pytest.mark.synth
def test_ecp5_missed_target_is_a_result_not_an_error(tmp_path):
    r = synth.run_synth(_fixture_job("tarmac_fixture_mac", "ecp5", tmp_path, freq_mhz=900.0))
    assert r["timing"]["met"] is False
    assert 0 < r["timing"]["fmax_mhz"] < 900.0
    assert r["timing"]["critical_path"]["hdl_sources"]


@pytest.mark.synth
def test_sdp_ram_infers_block_ram_xc6v(tmp_path):
    job = synth.SynthJob(top="tarmac_sdp_ram", target="xc6v", core="common/sdp_ram",
                         params={"DEPTH": 1024, "DATA_W": 8}, build_dir=tmp_path / "ram")
    res = synth.run_synth(job)["resources"]
    assert res["ramb18e1"] + res["ramb36e1"] >= 1
    assert res["lutram"] == 0 and res["lut"] <= 4 and res["ff"] <= 4


@pytest.mark.synth
def test_sdp_ram_infers_block_ram_ecp5_via_cli(tmp_path, capsys):
    out = tmp_path / "ram.json"
    rc = cli.main(["synth", "common/sdp_ram", "--config", "1kx8", "--target", "ecp5",
                   "--json", str(out)])
    assert rc == 0
    r = json.loads(out.read_text())
    assert r["core"] == "common/sdp_ram" and r["config"] == "1kx8"
    assert r["params"] == {"DEPTH": 1024, "DATA_W": 8}
    assert r["resources"]["dp16kd"] >= 1 and r["resources"]["ramw"] == 0
    assert r["timing"]["fmax"]["clk"]["achieved_mhz"] > 0
    assert r["tools"]["yosys"].startswith("Yosys ") and "nextpnr" in r["tools"]["nextpnr"]
    assert "DP16KD" in capsys.readouterr().out


@pytest.mark.synth
def test_tool_failure_is_a_clean_error_with_log(tmp_path):
    bad = tmp_path / "tarmac_broken.sv"
    bad.write_text("module tarmac_broken(input logic clk);\n  this is not verilog;\nendmodule\n")
    job = synth.SynthJob(top="tarmac_broken", target="xc6v", sources=[bad],
                         build_dir=tmp_path / "b")
    with pytest.raises(TarmacError) as exc:
        synth.run_synth(job)
    msg = str(exc.value)
    assert "yosys failed" in msg and "tarmac_broken.sv:2" in msg
    assert str(tmp_path / "b" / "yosys.log") in msg


@pytest.mark.synth
def test_cli_rejects_unknown_parameter(tmp_path, capsys):
    rc = cli.main(["synth", "common/skid_buffer", "--param", "NOT_A_PARAM=3"])
    assert rc == 2
    assert "NOT_A_PARAM" in capsys.readouterr().err


# ------------------------------------------------------------------ remap-sized (slow)


def _remap_ready() -> bool:
    try:
        synth.core_sources("remap")
    except TarmacError:
        return False
    return True


@pytest.mark.slow
@pytest.mark.synth
@pytest.mark.skipif(not _remap_ready(), reason="rtl/remap/tarmac_remap.sv not present")
@pytest.mark.parametrize("target", synth.TARGETS)
def test_remap_vga_buffer_lands_in_block_ram(target, tmp_path):
    core = synth.get_core("remap")
    params = core.config_params("vga")
    r = synth.run_synth(synth.SynthJob(top=core.top, target=target, params=params,
                                       core="remap", config="vga", build_dir=tmp_path / "r"))
    bits = params["N_LINES"] * params["MAX_W"] * params["DATA_W"]
    res = r["resources"]
    if target == "xc6v":
        # 8-bit words use 32 Kbit of each RAMB36 (4K x 8 of its 4K x 9 mode).
        assert res["bram36_equiv"] >= math.ceil(bits / 32768)
        assert res["lutram"] == 0
        assert res["dsp48e1"] >= 1
    else:
        assert res["dp16kd"] >= math.ceil(bits / 16384)
        assert res["ramw"] == 0
        assert r["timing"]["fmax_mhz"] > 0


def test_markdown_summary_orders_by_registry_and_flags_missed_timing():
    def xc(cfg, ff):
        return {"core": "common/sdp_ram", "config": cfg, "target": "xc6v", "top": "t",
                "params": {"DEPTH": 1}, "resources": {
                    "ff": ff, "lut": 2, "srl": 0, "lutram": 0, "ramb36e1": 3, "ramb18e1": 1,
                    "dsp48e1": 0}}
    ec = {"core": "remap", "config": "xga", "target": "ecp5", "top": "tarmac_remap",
          "params": {}, "resources": {"comb": 10, "lut4": 9, "ff": 8, "dp16kd": 128,
                                      "mult18x18d": 4},
          "timing": {"fmax_mhz": 121.04, "met": False, "target_mhz": 150.0}}
    text = synth.markdown_summary([xc("32kx8", 5), ec, xc("1kx8", 7)])
    lines = text.splitlines()
    rows = [ln for ln in lines if ln.startswith("| common") or ln.startswith("| remap")]
    assert rows[0].startswith("| common/sdp_ram | 1kx8 |") and "| 7 | 2 |" in rows[0]
    assert rows[1].startswith("| common/sdp_ram | 32kx8 |")
    assert "| 128 | 4 | 121.0 (missed) | 150 |" in rows[2]
    assert "(defaults)" in rows[2]


def test_cli_list_configs(capsys):
    assert cli.main(["synth", "--list-configs", "remap"]) == 0
    assert capsys.readouterr().out.split() == ["vga", "xga", "vga_rgb"]
    assert cli.main(["synth", "--list-configs", "nope"]) == 2


def test_cli_list_is_what_run_reports_runs(capsys):
    assert cli.main(["synth", "--list"]) == 0
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines()]
    assert ["remap", "vga_rgb", "xc6v"] in rows and ["remap", "xga", "xc6v,ecp5"] in rows
    # One report per listed (core, config, target), and no report that is not listed; a
    # target the .core marks pending (tools.tarmac.pending: not run yet) has none.
    pending = {(c, cfg, t) for c, cfg, _ in rows for t in synth.get_core(c).syn_configs[cfg].pending}
    listed = {f"{c.replace('/', '_')}_{cfg}_{t}" for c, cfg, ts in rows for t in ts.split(",")
              if (c, cfg, t) not in pending}
    assert listed == {p.stem for p in REPORTS}
    assert not any(f"{c.replace('/', '_')}_{cfg}_{t}" in {p.stem for p in REPORTS} for c, cfg, t in pending)
    # With --rtl-rev the list is that of the commit's .core files (HEAD has them; the work
    # tree's may be edited, so only the format and a stable entry are compared).
    assert cli.main(["synth", "--list", "--rtl-rev", "HEAD"]) == 0
    head = [ln.split() for ln in capsys.readouterr().out.splitlines()]
    assert ["remap", "vga", "xc6v,ecp5"] in head and all(len(r) == 3 for r in head)


# ------------------------------------------------------------------ committed reports

REPORTS = sorted((Path(synth.REPO_ROOT) / "syn" / "reports").glob("*.json"))


def test_committed_reports_are_complete():
    assert REPORTS, "syn/reports/ holds no report"
    names = {p.stem for p in REPORTS}
    for core, cfg in (("common_sdp_ram", "1kx8"), ("common_sdp_ram_oreg", "2kx8"),
                      ("common_skid_buffer", "w10"),
                      ("remap", "vga"), ("remap", "xga")):
        for target in synth.TARGETS:
            assert f"{core}_{cfg}_{target}" in names


@pytest.mark.parametrize("path", REPORTS, ids=[p.stem for p in REPORTS])
def test_committed_report_is_consistent(path):
    r = json.loads(path.read_text())
    assert path.stem == f"{r['core'].replace('/', '_')}_{r['config']}_{r['target']}"
    # Every committed figure was made from the configuration the .core describes today,
    # on a target it lists.
    cfg = synth.get_core(r["core"]).syn_configs[r["config"]]
    assert r["params"] == cfg.params and r["target"] in cfg.targets
    assert r["sources_git"]["snapshot_of_commit"], "made from the work tree, not a commit"
    res = r["resources"]
    assert all(v >= 0 for v in res.values())
    p = r["params"]
    words = p.get("DEPTH")
    if r["core"] == "remap":
        words = p["N_LINES"] * p["MAX_W"]
    if r["core"] in ("common/sdp_ram", "common/sdp_ram_oreg", "remap"):
        bits = words * p["DATA_W"]
        # Block RAM is never below its capacity floor (8-bit words: 32 Kibit per RAMB36E1,
        # 16 Kibit per DP16KD), and the array is not in distributed RAM.
        if r["target"] == "xc6v":
            assert res["bram36_equiv"] * 32768 >= bits
            assert res["lutram"] == 0
        else:
            assert res["dp16kd"] * 16384 >= bits
            assert res["ramw"] == 0
    if r["target"] == "ecp5" and not r["timing"]["fmax"]:
        # Only a block with no register-to-register path may lack a clock figure.
        assert r["resources"]["ff"] == 0 and r["timing"]["met"] is None
        assert r["timing"]["fmax_mhz"] is None
    elif r["target"] == "ecp5":
        t = r["timing"]
        assert t["fmax_mhz"] == min(v["achieved_mhz"] for v in t["fmax"].values())
        assert t["met"] == (t["fmax_mhz"] >= t["target_mhz"])
        assert t["critical_path"]["delay_ns"] == pytest.approx(1000.0 / t["fmax_mhz"], rel=1e-3)


def test_readme_tables_match_the_reports():
    readme = (Path(synth.REPO_ROOT) / "syn" / "README.md").read_text()
    table = synth.markdown_summary([json.loads(p.read_text()) for p in REPORTS])
    missing = [row for row in table.splitlines() if row.startswith("| ") and row not in readme]
    assert not missing, "syn/README.md is out of date; paste `tarmac synth --summary`:\n" + \
        "\n".join(missing)


@pytest.mark.synth
def test_several_seeds_report_the_median_run(tmp_path):
    r = synth.run_synth(_fixture_job("tarmac_fixture_mac", "ecp5", tmp_path, seeds=[3, 1, 2]))
    t = r["timing"]
    runs = t["seeds"]
    assert [x["seed"] for x in runs] == [3, 1, 2]
    fm = sorted(x["fmax_mhz"] for x in runs)
    assert t["fmax_mhz"] == fm[1]
    assert t["seed"] == r["device"]["seed"] == next(x["seed"] for x in runs
                                                    if x["fmax_mhz"] == fm[1])
    assert len([c for c in r["commands"] if "--seed" in c]) == 3
    assert "3 seeds]" in synth.markdown_summary([{**r, "core": "common/sdp_ram",
                                                  "config": "1kx8"}])


@pytest.mark.synth
def test_tool_timeout_is_a_clean_error(tmp_path):
    job = _fixture_job("tarmac_fixture_pipe2", "xc6v", tmp_path, timeout_s=0.05)
    with pytest.raises(TarmacError, match=r"yosys did not finish within 0.05 s; log: .*yosys\.out"):
        synth.run_synth(job)


def test_rtl_snapshot_survives_a_concurrent_extraction(tmp_path, monkeypatch):
    # Two `tarmac synth --rtl-rev R` runs started together (ECP5 and xc6v of one revision)
    # extract the same snapshot: the second to finish must take the first one's copy, not
    # fail on the rename (it did: "Directory not empty") nor delete the other's files.
    from tarmac.syn import provenance
    monkeypatch.setattr(provenance, "BUILD_DIR", tmp_path)
    real_open = provenance.tarfile.open
    nested = {}

    def open_while_another_run_finishes(*args, **kw):
        if not nested:  # the other run starts after this one and ends before it
            nested["result"] = None
            nested["result"] = provenance.snapshot_rtl("HEAD")
        return real_open(*args, **kw)

    monkeypatch.setattr(provenance.tarfile, "open", open_while_another_run_finishes)
    rtl, commit = provenance.snapshot_rtl("HEAD")
    assert nested["result"] == (rtl, commit)
    assert (rtl / "common" / "tarmac_skid_buffer.sv").is_file()
    # no temporary folder is left beside the snapshot
    assert [p.name for p in rtl.parent.parent.iterdir()] == [commit[:12]]

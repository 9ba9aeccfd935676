"""Synthesis: the flow resource counts on Virtex-6 (the thesis's family) and Fmax on ECP5.

Two targets, both from PyPI-packaged open tools:

``xc6v``
    Yosys ``synth_xilinx -family xc6v`` (flattened, no I/O or clock buffers: the core is a
    block inside a larger design) and ``stat -json``. Gives the counts the thesis's Table 5.1
    lists — flip-flops, LUTs, RAMB36/RAMB18, DSP48 — from Yosys's mapping, which is not
    ISE's: expect the same order of magnitude, not the same numbers. No timing.
``ecp5``
    Yosys ``synth_ecp5`` then ``nextpnr-ecp5 --85k --package CABGA381 --speed 8
    --out-of-context`` (no I/O buffers, so the core's port count does not limit placement),
    plus the configuration's own options if its ``.core`` gives some
    (``tools.tarmac.nextpnr``, e.g. another router).
    Gives the packed resource use (TRELLIS_COMB, TRELLIS_FF, DP16KD, MULT18X18D) and the
    achieved Fmax of every clock after routing, plus the critical path with the HDL source
    locations nextpnr attaches to its nets.

nextpnr exits with an error when the ``--freq`` target is not met; the flow always passes
``--timing-allow-fail`` and reads the achieved Fmax from the JSON report instead, so a
missed target is a result, not a failure. Placement is random and Fmax moves between seeds;
with several seeds (``SynthJob.seeds``) the report is that of the median run.

Sources, top module and the named parameter configurations come from the core's ``.core``
description (:mod:`tarmac.syn.cores`); there is no registry in the code.

The package by concern: :mod:`~tarmac.syn.cores` (core descriptions),
:mod:`~tarmac.syn.tools` (finding and running the tools), :mod:`~tarmac.syn.reports`
(Yosys / nextpnr report parsers), :mod:`~tarmac.syn.provenance` (git),
:mod:`~tarmac.syn.flow` (:class:`SynthJob`, :func:`run_synth`) and
:mod:`~tarmac.syn.summary` (tables). The names below are re-exported for convenience.
"""

from tarmac.paths import BUILD_DIR, REPO_ROOT, RTL_DIR
from tarmac.syn.cores import (
    Core,
    SynConfig,
    core_sources,
    find_cores,
    get_core,
    list_cores,
    parse_core,
    syn_jobs,
)
from tarmac.syn.flow import (
    DEFAULT_FREQ_MHZ,
    DEFAULT_TIMEOUT_S,
    ECP5_DEVICE,
    TARGETS,
    SynthJob,
    nextpnr_argv,
    parse_param,
    port_bit_names,
    run_synth,
    synth_netlist,
    target_define,
    yosys_script,
)
from tarmac.syn.provenance import snapshot_provenance, snapshot_rtl, source_provenance
from tarmac.syn.reports import (
    ecp5_resources,
    parse_nextpnr_log,
    parse_nextpnr_report,
    parse_yosys_stat,
    xc6v_resources,
)
from tarmac.syn.summary import format_table, markdown_summary, summary_rows
from tarmac.syn.tools import find_tool, run_tool, tool_version

__all__ = [
    "BUILD_DIR", "DEFAULT_FREQ_MHZ", "DEFAULT_TIMEOUT_S", "ECP5_DEVICE", "REPO_ROOT", "RTL_DIR",
    "TARGETS", "Core", "SynConfig", "SynthJob", "core_sources", "ecp5_resources", "find_cores",
    "find_tool", "format_table", "get_core", "list_cores", "markdown_summary",
    "nextpnr_argv", "parse_core", "parse_nextpnr_log", "parse_nextpnr_report", "parse_param",
    "parse_yosys_stat", "port_bit_names", "run_synth", "run_tool", "snapshot_provenance", "snapshot_rtl",
    "source_provenance", "summary_rows", "syn_jobs", "synth_netlist", "target_define", "tool_version",
    "xc6v_resources", "yosys_script",
]

"""Parsers of the tools' reports: Yosys ``stat -json`` and nextpnr's ``--report`` / log."""

from __future__ import annotations

import re

from tarmac.paths import REPO_ROOT

_XC_LUT = re.compile(r"^LUT[1-6]$")
_XC_FF = re.compile(r"^FD")  # FDRE, FDSE, FDCE, FDPE (and the older FD* names)
_XC_SRL = re.compile(r"^SRL")
_XC_LUTRAM = re.compile(r"^RAM(\d+)(X\d+[SDQ]|M)")  # RAM32X1D, RAM64M, RAM128X1S, ...


def parse_yosys_stat(stat: dict) -> dict[str, int]:
    """Cell counts by type from Yosys ``stat -json`` output (whole design).

    Uses the ``design`` totals, which include the cells of submodules when the design is
    not flattened (the flow flattens; this keeps hierarchical output usable too). With no
    ``design`` section, sums the modules (right only when each is instantiated once).
    Instances of user submodules and ``$scopeinfo`` (hierarchy bookkeeping left by
    ``flatten``) are not hardware and are left out.
    """
    modules = stat.get("modules", {})
    skip = {str(k).lstrip("\\") for k in modules} | {"$scopeinfo"}
    design = stat.get("design")
    cells: dict[str, int] = {}
    if design and "num_cells_by_type" in design:
        cells = {k: int(v) for k, v in design["num_cells_by_type"].items()}
    else:
        for mod in modules.values():
            for k, v in mod.get("num_cells_by_type", {}).items():
                cells[k] = cells.get(k, 0) + int(v)
    return {str(k): v for k, v in sorted(cells.items()) if k not in skip}


def xc6v_resources(cells: dict[str, int]) -> dict[str, int | float]:
    """Table 5.1's columns from Virtex-6 cell counts.

    ``lut`` counts LUT1..LUT6 (logic); shift registers (SRL16E/SRLC32E) and distributed RAM
    (RAM32M, RAM64X1D, ...) are counted apart, since both occupy slice LUTs in ISE's
    "Slice LUTs" figure. ``bram36_equiv`` = RAMB36E1 + RAMB18E1 / 2.
    """
    def total(rx: re.Pattern) -> int:
        return sum(v for k, v in cells.items() if rx.match(k))

    r36 = cells.get("RAMB36E1", 0)
    r18 = cells.get("RAMB18E1", 0)
    return {
        "ff": total(_XC_FF),
        "lut": total(_XC_LUT),
        "srl": total(_XC_SRL),
        "lutram": total(_XC_LUTRAM),
        "carry4": cells.get("CARRY4", 0),
        "ramb36e1": r36,
        "ramb18e1": r18,
        "bram36_equiv": r36 + r18 / 2,
        "dsp48e1": cells.get("DSP48E1", 0),
    }


def parse_nextpnr_report(report: dict) -> dict:
    """Utilisation, per-clock Fmax and the worst critical path from ``--report`` JSON."""
    util = {k: int(v.get("used", 0)) for k, v in report.get("utilization", {}).items()}
    fmax = {}
    for clk, v in report.get("fmax", {}).items():
        fmax[clk] = {
            "achieved_mhz": float(v["achieved"]),
            "constraint_mhz": float(v["constraint"]),
        }
    path = _critical_path(report.get("critical_paths", []), fmax)
    return {"utilization": util, "fmax": fmax, "critical_path": path}


def _critical_path(paths: list[dict], fmax: dict) -> dict | None:
    """Summarise the slowest register-to-register path nextpnr lists."""
    best = None
    for p in paths:
        steps = p.get("path", [])
        delay = sum(float(s.get("delay", 0.0)) for s in steps)
        if best is None or delay > best[0]:
            best = (delay, p)
    if best is None:
        return None
    delay, p = best
    steps = p["path"]
    logic = sum(float(s.get("delay", 0.0)) for s in steps if s.get("type") != "routing")
    sources: list[str] = []
    root = str(REPO_ROOT) + "/"
    for s in steps:
        for src in s.get("sources", []):
            src = src.replace(root, "")
            # Yosys's own techmap files (/share/...) say nothing about the design.
            if src.startswith("/share/") or src in sources:
                continue
            if src not in sources:
                sources.append(src)
    first, last = steps[0], steps[-1]
    return {
        "from_clock": p.get("from"),
        "to_clock": p.get("to"),
        "delay_ns": round(delay, 3),
        "logic_ns": round(logic, 3),
        "routing_ns": round(delay - logic, 3),
        "levels": sum(1 for s in steps if s.get("type") == "logic"),
        "start": f"{first['from']['cell']}.{first['from']['port']}",
        "end": f"{last['to']['cell']}.{last['to']['port']}",
        "nets": [s["net"] for s in steps if s.get("type") == "routing" and "net" in s],
        "hdl_sources": sources,
        # Each hop: clk-to-q / logic / routing / setup, its delay, and the cell it ends in.
        "steps": [
            {"type": s.get("type"), "delay_ns": round(float(s.get("delay", 0.0)), 3),
             "to": f"{s['to']['cell']}.{s['to']['port']}"}
            for s in steps
        ],
    }


_FMAX_RE = re.compile(
    r"Max frequency for clock\s+'([^']+)':\s+([0-9.]+)\s+MHz\s+\((PASS|FAIL)\s+at\s+([0-9.]+)\s+MHz\)"
)


def parse_nextpnr_log(text: str) -> dict[str, dict[str, float | bool]]:
    """Per-clock Fmax from a nextpnr log: the last report wins (post-route over pre-route)."""
    out: dict[str, dict[str, float | bool]] = {}
    for m in _FMAX_RE.finditer(text):
        out[m.group(1)] = {
            "achieved_mhz": float(m.group(2)),
            "constraint_mhz": float(m.group(4)),
            "pass": m.group(3) == "PASS",
        }
    return out


def ecp5_resources(util: dict[str, int], cells: dict[str, int]) -> dict[str, int]:
    """Resource columns for ECP5: packed counts from nextpnr, LUT4/carry from Yosys."""
    return {
        "comb": util.get("TRELLIS_COMB", 0),
        "lut4": cells.get("LUT4", 0),
        "ccu2c": cells.get("CCU2C", 0),
        "ff": util.get("TRELLIS_FF", cells.get("TRELLIS_FF", 0)),
        "dp16kd": util.get("DP16KD", cells.get("DP16KD", 0)),
        "mult18x18d": util.get("MULT18X18D", cells.get("MULT18X18D", 0)),
        "alu54b": util.get("ALU54B", 0),
        "ramw": util.get("TRELLIS_RAMW", 0),
    }

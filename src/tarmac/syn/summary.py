"""What the user reads: the short table ``tarmac synth`` prints, Markdown of saved reports."""

from __future__ import annotations

from pathlib import Path

from tarmac.syn.cores import find_cores


def summary_rows(report: dict) -> list[tuple[str, str]]:
    """(label, value) pairs for the short table the CLI prints."""
    r = report["resources"]
    rows = [("core", f"{report.get('core') or report['top']} [{report.get('config')}]"),
            ("target", report["target"])]
    if report["params"]:
        rows.append(("params", " ".join(f"{k}={v}" for k, v in report["params"].items())))
    if report["target"] == "xc6v":
        rows += [
            ("FF", str(r["ff"])),
            ("LUT (LUT1-6)", str(r["lut"])),
            ("SRL / LUT-RAM", f"{r['srl']} / {r['lutram']}"),
            ("RAMB36E1 / RAMB18E1", f"{r['ramb36e1']} / {r['ramb18e1']}"),
            ("DSP48E1", str(r["dsp48e1"])),
        ]
    else:
        t = report["timing"]
        rows += [
            ("TRELLIS_COMB (LUT4)", f"{r['comb']} ({r['lut4']})"),
            ("TRELLIS_FF", str(r["ff"])),
            ("DP16KD", str(r["dp16kd"])),
            ("MULT18X18D", str(r["mult18x18d"])),
        ]
        for clk, v in t["fmax"].items():
            status = "met" if v["achieved_mhz"] >= t["target_mhz"] else "MISSED"
            rows.append((f"Fmax {clk}", f"{v['achieved_mhz']:.1f} MHz "
                                        f"(target {t['target_mhz']:g}, {status})"))
        if t.get("seeds"):
            rows.append(("Fmax per seed", ", ".join(
                f"{x['seed']}: {x['fmax_mhz']:.1f}" for x in t["seeds"] if x["fmax_mhz"])
                + f" (median: seed {t['seed']})"))
        if not t["fmax"]:
            rows.append(("Fmax", "no clocked path"))
        cp = t.get("critical_path")
        if cp and not t["met"]:
            rows.append(("critical path", f"{cp['start']} -> {cp['end']} "
                                          f"({cp['delay_ns']} ns, {cp['levels']} logic levels)"))
    rows.append(("logs", report["log_dir"]))
    return rows


def format_table(report: dict) -> str:
    rows = summary_rows(report)
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


def _params_text(report: dict) -> str:
    return " ".join(f"{k}={v}" for k, v in report.get("params", {}).items()) or "(defaults)"


def _report_order(report: dict, cores: dict) -> tuple:
    names = list(cores)
    core = report.get("core")
    if core in cores:
        cfgs = list(cores[core].syn_configs)
        cfg = report.get("config")
        return (names.index(core), cfgs.index(cfg) if cfg in cfgs else len(cfgs), str(cfg))
    return (len(names), 0, str(core or report.get("top")))


def markdown_summary(reports: list[dict], root: Path | None = None) -> str:
    """Markdown tables (one per target) of saved reports, in the order of the .core files
    (cores by name, configurations as listed); reports of unknown cores come last."""
    cores = find_cores(root)
    reports = sorted(reports, key=lambda r: _report_order(r, cores))
    out: list[str] = []
    xc = [r for r in reports if r.get("target") == "xc6v"]
    ec = [r for r in reports if r.get("target") == "ecp5"]
    if xc:
        out += [
            "| core | config | parameters | FF | LUT | SRL | LUT-RAM | RAMB36E1 | RAMB18E1 | DSP48E1 |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in xc:
            s = r["resources"]
            out.append(
                f"| {r.get('core') or r['top']} | {r.get('config')} | {_params_text(r)} "
                f"| {s['ff']} | {s['lut']} | {s['srl']} | {s['lutram']} "
                f"| {s['ramb36e1']} | {s['ramb18e1']} | {s['dsp48e1']} |"
            )
    if ec:
        if out:
            out.append("")
        out += [
            "| core | config | parameters | TRELLIS_COMB | LUT4 | TRELLIS_FF | DP16KD "
            "| MULT18X18D | Fmax (MHz) | target (MHz) |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in ec:
            s, t = r["resources"], r["timing"]
            fmax = "—" if t["fmax_mhz"] is None else f"{t['fmax_mhz']:.1f}"
            if t["fmax_mhz"] is not None and not t["met"]:
                fmax += " (missed)"
            spread = [x["fmax_mhz"] for x in t.get("seeds", []) if x["fmax_mhz"] is not None]
            if len(spread) > 1:
                fmax += f" [{min(spread):.1f}–{max(spread):.1f}, {len(spread)} seeds]"
            out.append(
                f"| {r.get('core') or r['top']} | {r.get('config')} | {_params_text(r)} "
                f"| {s['comb']} | {s['lut4']} | {s['ff']} | {s['dp16kd']} "
                f"| {s['mult18x18d']} | {fmax} | {t['target_mhz']:g} |"
            )
    return "\n".join(out)

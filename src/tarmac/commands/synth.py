"""``tarmac synth``: synthesize a core for Virtex-6 (resources) or ECP5 (resources + Fmax)."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from tarmac import syn as synth
from tarmac.errors import TarmacError


def register(sub):
    p = sub.add_parser(
        "synth",
        help="synthesize a core: resources (xc6v, ecp5) and Fmax (ecp5)",
        description=(
            "Run Yosys (and nextpnr-ecp5 for --target ecp5) on a core and report its "
            "resources; logs go to build/synth/<core>_<config>_<target>/."
        ),
    )
    p.add_argument("core", metavar="CORE", nargs="?",
                   help="core name (see --list), e.g. remap or common/sdp_ram: the core "
                        "described by rtl/**/*.core")
    p.add_argument("--target", choices=synth.TARGETS, default="xc6v",
                   help="xc6v: Virtex-6 resource counts; ecp5: place and route, Fmax "
                        "(default: %(default)s)")
    p.add_argument("--config", metavar="NAME",
                   help="named parameter configuration (a syn_NAME target of the core's .core; "
                        "default: the one marked default there)")
    p.add_argument("--param", metavar="K=V", action="append", default=[],
                   help="override one parameter (integer); repeatable, applied after --config")
    p.add_argument("--json", metavar="FILE", type=Path, help="write the full report as JSON")
    p.add_argument("--freq", metavar="MHZ", type=float, default=synth.DEFAULT_FREQ_MHZ,
                   help="ECP5 clock target in MHz (default: %(default)g)")
    p.add_argument("--seed", metavar="N", type=int, default=1,
                   help="nextpnr placement seed (default: %(default)s)")
    p.add_argument("--seeds", metavar="N,N,...",
                   help="place and route with each seed and report the median run "
                        "(Fmax can move by 20 %% between seeds); overrides --seed")
    p.add_argument("--timeout", metavar="S", type=float, default=synth.DEFAULT_TIMEOUT_S,
                   help="give up when a tool runs longer than this (default: %(default)g s)")
    p.add_argument("--rtl-rev", metavar="REV",
                   help="synthesize rtl/ as committed in git revision REV (e.g. HEAD) "
                        "instead of the work tree")
    p.add_argument("--list", action="store_true",
                   help="print every core, synthesis configuration and its targets, one "
                        "'CORE CONFIG TARGET,TARGET' a line (what syn/run_reports.sh runs; "
                        "with --rtl-rev: as described in that commit)")
    p.add_argument("--list-configs", metavar="CORE",
                   help="print the configuration names of CORE, one a line (for scripts)")
    p.add_argument("--summary", metavar="REPORT", nargs="+", type=Path,
                   help="print a Markdown table of saved JSON reports instead of running")
    p.set_defaults(func=run)


def _list(root: Path | None) -> int:
    jobs = synth.syn_jobs(root)
    w = max((len(c) for c, _, _ in jobs), default=0)
    wc = max((len(c) for _, c, _ in jobs), default=0)
    for core, cfg, targets in jobs:
        print(f"{core:<{w}}  {cfg:<{wc}}  {','.join(targets)}")
    return 0


def _seeds(text: str | None) -> list[int]:
    if not text:
        return []
    try:
        seeds = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise TarmacError(f"--seeds {text!r}: expected integers separated by commas") from None
    if not seeds:
        raise TarmacError("--seeds: give at least one seed")
    return seeds


def run(args) -> int:
    rtl_dir = rtl_commit = None
    if args.rtl_rev:
        rtl_dir, rtl_commit = synth.snapshot_rtl(args.rtl_rev)
    if args.list:
        return _list(rtl_dir)
    if args.list_configs:
        core = synth.get_core(args.list_configs, rtl_dir)
        print("\n".join(core.syn_configs or ["default"]))
        return 0
    if args.summary:
        reports = []
        for path in args.summary:
            try:
                reports.append(json.loads(path.read_text()))
            except (OSError, ValueError) as exc:
                raise TarmacError(f"cannot read report {path}: {exc}") from None
        print(synth.markdown_summary(reports))
        return 0
    if not args.core:
        raise TarmacError("give a CORE (tarmac synth --list shows them)")
    core = synth.get_core(args.core, rtl_dir)
    config = args.config or core.default_config
    params = core.config_params(config)
    cfg = core.syn_configs.get(config)
    nextpnr_args = list(cfg.nextpnr) if cfg else []
    extra = dict(synth.parse_param(p) for p in args.param)
    params.update(extra)
    if extra:
        config = config + "+" + "+".join(f"{k}={v}" for k, v in extra.items())
    job = synth.SynthJob(
        top=core.top, target=args.target, params=params, core=core.name, config=config,
        freq_mhz=args.freq, seed=args.seed, seeds=_seeds(args.seeds), timeout_s=args.timeout,
        rtl_dir=rtl_dir, rtl_commit=rtl_commit, nextpnr_args=nextpnr_args,
    )
    report = synth.run_synth(job)
    argv = ["tarmac", "synth", *sys.argv[2:]] if sys.argv[1:2] == ["synth"] else None
    report["command"] = shlex.join(argv) if argv else None
    print(synth.format_table(report))
    if args.json:
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(report, indent=2) + "\n")
        except OSError as exc:
            raise TarmacError(f"cannot write {args.json}: {exc}") from None
        print(f"report written to {args.json}")
    return 0

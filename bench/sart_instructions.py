"""Instructions per simulated clock on the fast path, counted by callgrind, and the design
instances they go to (issue 17).

The timed figures of ``bench/bench_sart.py`` move by 10-25 % with this shared machine's load;
an instruction count does not: callgrind gives the same total for the same binary and input
whatever else runs, so a change to the RTL or the flags can be judged by one run of each
build. This script builds a scratch copy of the fast path of ``tarmac_sart_top`` (``SartHost``'s
flags and defines, the build without the search core, plain ``-O3`` with ``-g``, and
``-march=x86-64-v3`` in place of ``native``: valgrind 3.19 decodes no AVX-512), runs the PGO
training frame of the configuration's size through it under ``valgrind --tool=callgrind``,
and attributes every line of the generated model's annotated source to the design instance
that its statement assigns or tests: the instance of the first ``...u_top__DOT__...``
name of the statement, cut to ``--depth`` levels of hierarchy ("top" for the top's own
signals and for a statement that names none; Verilator's temporaries of a statement count
with it). Lines of the harness and of Verilator's runtime are counted in the total, not in
the table. The instructions are those of the whole run (reset, the frame, the drain); per
clock means divided by the run's clocks.

Run: ``python bench/sart_instructions.py [--config qxga] [--depth 2] [--top 30]
[--keep DIR] [--md bench/results/sart_instructions.md]``; needs ``valgrind`` and
``callgrind_annotate`` (on every machine kind here). qxga takes about a minute.
"""

from __future__ import annotations

import argparse
import collections
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from tarmac.sart import host as H  # noqa: E402
from tarmac.sim.toolchain import setup_verilator  # noqa: E402

#: the top inside the harness's wrapper (src/tarmac/sart/fast/sart_fast_tb.sv)
TOP_PREFIX = f"{H.FAST_TOP}__DOT__u_top__DOT__"
#: the wrapper's own signals (its input registers), counted as "(wrapper)"
WRAPPER = f"{H.FAST_TOP}__DOT__"
#: a line that starts a statement of the generated model (the others continue one)
STATEMENT = re.compile(r"\s*(vlSelfRef\.|if \(|\} else|__V|tarmac_sart_(?:top|fast_tb)__|for \(|while \(|[A-Z]Data)")


def build(host: H.SartHost, d: Path) -> Path:
    host.verilate(d / "obj", d / "sart_fast", H.HARNESS, search=False, march="x86-64-v3")
    host._make(d / "obj", f"OPT_FAST={H.OPT} -g")
    return d / "sart_fast"


def annotated_lines(text: str) -> dict[tuple[str, int], int]:
    """(generated file, line) -> instructions, from ``callgrind_annotate --auto=yes --context=0``
    (the rows of calls, which carry the callee's inclusive cost, are left out)."""
    out: dict[tuple[str, int], int] = {}
    cur, line = None, None
    for row in text.splitlines():
        m = re.match(r"-- Auto-annotated source: (.*)", row)
        if m:
            cur = m.group(1)
            continue
        m = re.match(r"-- line (\d+) -", row)
        if m:
            line = int(m.group(1))
            continue
        m = re.match(r"\s*([\d,]+) (.*)", row)
        if (m and cur and "___024root__" in cur and line is not None
                and not m.group(2).lstrip().startswith("=>") and "events annotated" not in m.group(2)):
            out[(cur, line)] = int(m.group(1).replace(",", ""))
    return out


def instance_of(name: str, depth: int) -> str:
    """``u_a__DOT__u_b__DOT__sig`` -> ``u_a.u_b`` (at most ``depth`` levels; the last part is
    the signal, a top-level signal's instance is "top")."""
    parts = name.split("__DOT__")[:-1][:depth]
    return ".".join(parts) if parts else "top"


def by_instance(counts: dict[tuple[str, int], int], base: Path, depth: int) -> collections.Counter:
    """Instructions per design instance (the statement's first instance name, ``depth`` levels)."""
    agg: collections.Counter = collections.Counter()
    for f in sorted({k[0] for k in counts}):
        path = Path(f) if Path(f).is_absolute() else base / f
        owner = "top"
        pending = False
        for i, src in enumerate(path.read_text().splitlines(), 1):
            names = re.findall(TOP_PREFIX + r"(\w+)", src)
            if STATEMENT.match(src):
                pending = not names
                owner = instance_of(names[0], depth) if names else ("(wrapper)" if WRAPPER in src else "top")
            elif pending and names:
                owner = instance_of(names[0], depth)
                pending = False
            c = counts.get((f, i))
            if c and f"V{H.FAST_TOP}___024root___" not in src:   # not a call line
                agg[owner] += c
    return agg


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="qxga")
    ap.add_argument("--depth", type=int, default=2, help="hierarchy levels of the instance names")
    ap.add_argument("--top", type=int, default=30, help="rows of the table")
    ap.add_argument("--keep", type=Path, help="build here and keep it (default: a temporary folder)")
    ap.add_argument("--md", type=Path, help="also write the table as Markdown to this file")
    a = ap.parse_args()
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            print(f"error: {tool} not found (Debian package valgrind)", file=sys.stderr)
            return 2
    host = H.SartHost(a.config, pgo=False)
    d = a.keep or Path(tempfile.mkdtemp(prefix="sart_instr_"))
    d.mkdir(parents=True, exist_ok=True)
    setup_verilator()
    exe = d / "sart_fast"
    if not exe.exists():
        build(host, d)
    out = d / "callgrind.out"
    wrap = d / "callgrind.sh"
    wrap.write_text(f'#!/bin/sh\nexec valgrind --tool=callgrind --callgrind-out-file="{out}" "{exe}" "$@"\n')
    wrap.chmod(0o755)
    res = host._train(wrap)
    ann = subprocess.run(["callgrind_annotate", "--auto=yes", "--show-percs=no", "--context=0", str(out)],
                         capture_output=True, text=True, cwd=d, check=True).stdout
    total = int(re.search(r"([\d,]+)\s+(?:\(100.0%\)\s+)?PROGRAM TOTALS", ann).group(1).replace(",", ""))
    agg = by_instance(annotated_lines(ann), d, a.depth)
    model = sum(agg.values())
    clocks = res.cycles
    w, h = host.parameters["MAX_W"], host.parameters["MAX_H"]
    head = (f"{a.config} ({w}x{h}), no-search build, plain {H.OPT}, one synthetic frame: {clocks} clocks, "
            f"{total:,} instructions in all = {total / clocks:,.0f} per clock; the generated model's "
            f"own lines {model / clocks:,.0f} per clock")
    rows = [f"| {name} | {v / clocks:,.0f} | {100 * v / model:.1f} % |" for name, v in agg.most_common(a.top)]
    table = ["| instance | instructions per clock | share of the model's |", "|---|---|---|", *rows]
    print(head)
    print("\n".join(table))
    if a.md:
        from machine import machine_line

        a.md.write_text(f"# Fast path: instructions per clock (callgrind)\n\n{machine_line()}\n\n"
                        f"`python bench/sart_instructions.py --config {a.config} --depth {a.depth}`\n\n"
                        f"{head}.\n\n" + "\n".join(table) + "\n")
    if not a.keep:
        shutil.rmtree(d, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

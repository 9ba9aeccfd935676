"""How often Verilator's scheduler regions run per clock on the fast path, and where a clock's
CPU time goes (issue 17, lead 1).

Builds a scratch copy of the fast path of ``tarmac_sart_top`` (``SartHost``'s flags, the
build without the search core, plain ``-O3``, no PGO) in which

* every body of the generated scheduler counts its calls: the input-combinational region
  (``ico_sequent``), the NBA region (``eval_nba``), the clocked logic of ``clk`` and of the
  held ``ipm_clk``, the combinational logic after the NBA pass (``nba_comb``), the active and
  ico phases (a counter line is inserted at the top of each generated function);
* the harness (a copy of ``src/tarmac/sart/fast/sart_main.cpp``) reads the time-stamp counter
  around each of the two scheduler calls of its main loop (``clk = 0``, the rising edge) and
  around the whole loop.

Then it runs one synthetic frame of the build's size (the same frame ``SartHost`` trains PGO
with) and prints the counts per clock and the shares of the loop's TSC ticks: the clk = 0
call, the rising edge (the harness's ``tb_step`` runs inside it, called by the wrapper
``sart_fast_tb.sv``), and the rest. Nothing here is used by the project's builds; the counts
are exact, the shares move with the machine's load. The figures in ``docs/cores/sart.md``
taken before the wrapper (2026-12-25) came from this script as it was then
(``git show 93f0dcf:bench/sart_eval_regions.py``, with that commit's harness).

Run: ``python bench/sart_eval_regions.py [--config xga] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from tarmac.sart import host as H  # noqa: E402
from tarmac.sim.toolchain import setup_verilator  # noqa: E402

#: generated function -> counter index (the definitions' first line, Verilator 5.48.0)
COUNTED = ["ico_sequent__TOP__0", "eval_nba", "nba_sequent__TOP__0", "nba_sequent__TOP__2",
           "nba_comb__TOP__0", "eval_phase__act", "eval_phase__ico"]


def patch_generated(obj: Path, top: str) -> int:
    n = 0
    for f in sorted(obj.glob(f"V{top}___024root__[0-9].cpp")):
        s = f.read_text()
        for i, name in enumerate(COUNTED):
            pat = re.compile(r"^((?:void|bool) V%s___024root___%s\(V%s___024root\* vlSelf\) \{)$"
                             % (top, re.escape(name), top), re.M)
            s, k = pat.subn(r"\1 g_cnt[%d]++;" % i, s)
            n += k
        s = s.replace(f'#include "V{top}__pch.h"', f'#include "V{top}__pch.h"\nextern uint64_t g_cnt[16];', 1)
        f.write_text(s)
    return n


def patch_harness(src: str) -> str:
    s = src.replace('#include "verilated.h"\n',
                    '#include "verilated.h"\n#include <x86intrin.h>\nuint64_t g_cnt[16];\n'
                    'static uint64_t t_neg, t_pos;\n', 1)
    loop = re.search(r"  while \(!t\.done && !t\.fail\) \{\n    top->clk = 0; (\w+\(root\));\n"
                     r"    top->clk = 1; (\w+\(root\));[^\n]*\n  \}\n", s)
    assert loop, "harness changed: the main loop's two calls not found"
    names = ", ".join(f'"{n}"' for n in COUNTED)
    s = s[:loop.start()] + """  uint64_t c0[16];
  for (int i = 0; i < 16; i++) c0[i] = g_cnt[i];
  const uint64_t c_start = t.cycle, t_loop0 = __rdtsc();
  while (!t.done && !t.fail) {
    top->clk = 0;
    { const uint64_t a = __rdtsc(); %s; t_neg += __rdtsc() - a; }
    top->clk = 1;
    { const uint64_t a = __rdtsc(); %s; t_pos += __rdtsc() - a; }
  }
  {
    const uint64_t t_loop = __rdtsc() - t_loop0, cycle = t.cycle - c_start;
    const char *nm[] = {%s};
    std::fprintf(stderr, "loop_clocks %%llu\\n", (unsigned long long)cycle);
    for (unsigned i = 0; i < sizeof nm / sizeof nm[0]; i++)
      std::fprintf(stderr, "count %%s %%llu %%.4f\\n", nm[i], (unsigned long long)(g_cnt[i] - c0[i]),
                   double(g_cnt[i] - c0[i]) / cycle);
    std::fprintf(stderr, "tsc loop %%llu neg %%llu pos %%llu\\n", (unsigned long long)t_loop,
                 (unsigned long long)t_neg, (unsigned long long)t_pos);
  }
""" % (loop.group(1), loop.group(2), names) + s[loop.end():]
    return s


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="xga")
    ap.add_argument("--keep", type=Path, help="build here and keep it (default: a temporary folder)")
    a = ap.parse_args()
    host = H.SartHost(a.config, pgo=False)
    d = a.keep or Path(tempfile.mkdtemp(prefix="sart_regions_"))
    d.mkdir(parents=True, exist_ok=True)
    setup_verilator()
    obj = d / "obj"
    harness = d / "sart_main.cpp"
    harness.write_text(patch_harness(H.HARNESS.read_text()))
    host.verilate(obj, d / "sart_fast", harness, search=False)
    n = patch_generated(obj, H.FAST_TOP)
    if n != len(COUNTED):
        print(f"warning: {n} of {len(COUNTED)} generated functions found (some may not exist in this build)")
    host._make(obj, f"OPT_FAST={H.OPT}")
    exe = d / "sart_fast"
    # the PGO training frame, run through this binary (SartHost.run writes the files)
    out = {}
    real_run = subprocess.run

    def spy(args, **kw):
        p = real_run(args, **kw)
        if args and str(args[0]) == str(exe):
            out["stderr"] = p.stderr
        return p

    H.subprocess.run = spy
    try:
        host._train(exe)
    finally:
        H.subprocess.run = real_run
    lines = out["stderr"].splitlines()
    clocks = int(next(ln.split()[1] for ln in lines if ln.startswith("loop_clocks")))
    print(f"{a.config}, no-search build, plain {H.OPT}: {clocks} clocks in the main loop")
    for ln in lines:
        if ln.startswith("count "):
            _, name, c, per = ln.split()
            print(f"  {name:22s} {int(c):>10d}  {float(per):.3f} per clock")
    t = next(ln.split() for ln in lines if ln.startswith("tsc "))
    loop, neg, pos = int(t[2]), int(t[4]), int(t[6])
    print(f"  TSC shares of the loop: clk=0 eval {100 * neg / loop:.1f} %, rising edge (tb_step in it) "
          f"{100 * pos / loop:.1f} %, the loop itself {100 * (loop - neg - pos) / loop:.1f} %; TSC ticks per clock: "
          f"loop {loop / clocks:.0f}, clk=0 eval {neg / clocks:.0f}, rising edge {pos / clocks:.0f}")
    if not a.keep:
        shutil.rmtree(d, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

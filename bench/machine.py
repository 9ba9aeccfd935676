"""What machine a benchmark ran on: the line every result file starts its description with."""

from __future__ import annotations

import os

import platform
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or what ``platform`` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_line() -> str:
    """One line for a result file: date, CPU, cores, and the library versions that matter."""
    import os
    import time

    import cv2
    import numpy as np

    return (f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {cpu_model()}, "
            f"{os.cpu_count()} logical cores (shared with other jobs: compare within one run), "
            f"Python {platform.python_version()}, NumPy {np.__version__}, OpenCV {cv2.__version__}.")


def median_times(fns, repeats, clock=None):
    """Median run time in seconds of each function, after one warm-up call each.

    The calls are interleaved (a, b, c, a, b, c, ...) so that a change in the machine's load
    during the run hits every peer alike: the ratios stay meaningful on a shared machine.
    ``clock`` defaults to ``time.perf_counter``; ``time.thread_time`` counts only this
    thread's CPU time (fair against a peer that would use more threads).
    """
    import time

    import numpy as np

    clock = clock or time.perf_counter
    for fn in fns:
        fn()
    ts = [[] for _ in fns]
    for _ in range(repeats):
        for fn, t in zip(fns, ts):
            t0 = clock()
            fn()
            t.append(clock() - t0)
    return [float(np.median(t)) for t in ts]


def median_ms(fn, repeats, clock=None):
    """Median run time of one function in milliseconds (see :func:`median_times`)."""
    return 1e3 * median_times([fn], repeats, clock)[0]


def machine_lines(threads_note: str = "the model is single-threaded Numba") -> list[str]:
    """The "Machine:" block of a result file: CPU, load at the end of the run, versions."""
    import os

    import cv2
    import numpy as np

    try:
        import numba
        nb = f", Numba {numba.__version__}"
    except ImportError:  # pragma: no cover - numba is a dependency
        nb = ""
    load = os.getloadavg()
    return [
        "Machine:",
        f"* CPU: {cpu_model()}, {os.cpu_count()} logical cores visible, shared with other jobs "
        f"(load average at the end {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f})",
        f"* OpenCV threads: 1 (cv2.setNumThreads(1)); {threads_note}",
        f"* Python {platform.python_version()}, NumPy {np.__version__}{nb}, OpenCV {cv2.__version__}",
    ]


def write_result(text: str, out) -> None:
    """Print a result and write it to ``out`` (a path, or None for print only)."""
    print(text)
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text, encoding="utf-8")


def speed_args(doc: str, repeats: int = 30):
    """The command line of a speed bench (``--repeats``, ``--out``), parsed; OpenCV is held
    to one thread, as every model here is single-threaded."""
    import argparse

    import cv2

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=repeats, help=f"timed calls of each peer (default {repeats})")
    ap.add_argument("--out", help="also write the result as Markdown to this file")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    return args


def speed_footer(*facts: str, note: str = "Ratios are time ratios (> 1: the model is slower).",
                 threads_note: str = "the model is single-threaded Numba") -> list[str]:
    """The lines a speed table ends with: how to read its ratios, the machine, then ``facts``
    (the input frames, ...)."""
    return ["", note, "", *machine_lines(threads_note), *facts]


def speed_page(title: str, command: str, repeats: int, what: str, table: list[str], *notes: str,
               threads_note: str = "the model is single-threaded Numba") -> str:
    """A speed result page: title, the command that made it (run from the repository root) and
    what was timed, the machine, the table, then ``notes``."""
    return "\n".join([f"# {title}", "", f"Command: `{command} --repeats {repeats}` (from the repository root); {what}",
                      "", *machine_lines(threads_note), "", *table, "", *notes]) + "\n"


def interleaved_header(title: str, script: str, repeats: int, facts: str) -> list[str]:
    """The first lines of a page of interleaved medians: title, the command (``bench/<script>``,
    run from the repository root), the machine, then ``facts`` (threads, input frames)."""
    return [f"# {title}", "",
            f"Command: `.venv/bin/python bench/{script} --repeats {repeats}` (from the repository "
            f"root); medians of {repeats} interleaved calls after a warm-up.", "",
            machine_line() + " " + facts, ""]


def load_note() -> str:
    load = os.getloadavg()
    return f"Load average at the end: {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}."


def write_with_footer(lines: list[str], out, *facts: str, **footer) -> None:
    """Write ``lines`` followed by :func:`speed_footer` (its ``facts`` and keywords)."""
    write_result("\n".join(lines + speed_footer(*facts, **footer)) + "\n", out)


def bench_page_main(doc: str, title: str, script: str, what: str, measure, table, *notes: str,
                    repeats: int = 30, threads_note: str = "the model is single-threaded Numba") -> None:
    """The whole main() of a one-table speed page: arguments, ``table(measure(repeats))``, the
    page (:func:`speed_page`; ``{repeats}`` in ``what`` is filled in) written to ``--out``."""
    args = speed_args(doc, repeats=repeats)
    write_result(speed_page(title, f".venv/bin/python bench/{script}", args.repeats,
                            what.format(repeats=args.repeats), table(measure(args.repeats)), *notes,
                            threads_note=threads_note), args.out)


def write_notes(lines: list[str], out, *notes: str) -> None:
    """Write ``lines``, a blank line, then ``notes`` (the reading of the table) to ``out``."""
    write_result("\n".join([*lines, "", *notes]) + "\n", out)


def steady_heap():
    """glibc: serve large allocations from the heap and never trim it (mallopt
    M_MMAP_THRESHOLD / M_TRIM_THRESHOLD at 1 GiB), so that repeated calls reuse warm pages."""
    import ctypes

    try:
        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(-3, 1 << 30)) and bool(libc.mallopt(-1, 1 << 30))
    except (OSError, AttributeError):
        return False

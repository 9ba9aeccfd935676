"""Speed of the ``belt_accum`` core's model (log-odds accumulation of two grids) against NumPy.

    .venv/bin/python bench/bench_belt_accum.py [--repeats 20] [--out bench/results/belt_accum.md]

On the camera-belt case of ``bench/belt_case.py`` (frame 2 of a rendered belt drive):
``accumulate`` of the frame's grid moved into the 600×600 world grid, and of the 300×300 robot
grid onto the previous one, each against a NumPy ``int16`` add + ``clip`` (the same saturating
sum); results checked equal in the run. Medians of interleaved calls.
"""

from __future__ import annotations

from belt_case import belt_case, describe
from machine import machine_lines, median_times, speed_args, write_result

import numpy as np

from tarmac.models import belt as bm


def np_accumulate(acc, m):
    return np.clip(acc.astype(np.int16) + m, -bm.L_MAX, bm.L_MAX).astype(np.int8)


def measure(c, repeats):
    """(name, model s, NumPy s) rows; the model checked equal to the NumPy sum first."""
    rng = np.random.default_rng(0)
    accw = rng.integers(-bm.L_MAX, bm.L_MAX + 1, c.wspec.shape).astype(np.int8)  # a grid already filled
    accr = rng.integers(-bm.L_MAX, bm.L_MAX + 1, c.spec.shape).astype(np.int8)
    for acc, m in ((accw, c.wm), (accr, c.m)):
        if not np.array_equal(bm.accumulate(acc, m), np_accumulate(acc, m)):
            raise SystemExit("accumulate differs from the NumPy add + clip")
    t = median_times([lambda: bm.accumulate(accw, c.wm), lambda: np_accumulate(accw, c.wm),
                      lambda: bm.accumulate(accr, c.m), lambda: np_accumulate(accr, c.m)], repeats)
    return [(f"world grid {c.wspec.rows}×{c.wspec.cols}", t[0], t[1]),
            (f"robot grid {c.spec.rows}×{c.spec.cols}", t[2], t[3])]


def table(rows) -> list[str]:
    return ["| accumulate | model ms | NumPy add + clip ms | model / NumPy |", "|---|---|---|---|",
            *[f"| {n} | {tm * 1e3:.2f} | {tn * 1e3:.2f} | {tm / tn:.2f} |" for n, tm, tn in rows]]


def main():
    args = speed_args(__doc__, repeats=20)
    c = belt_case()
    rows = measure(c, args.repeats)
    lines = ["# belt_accum model speed (occupancy grid accumulation)", "",
             describe(c, ".venv/bin/python bench/bench_belt_accum.py", args.repeats), "",
             *machine_lines("the model is NumPy"), "", *table(rows), "",
             "The model equals the NumPy sum on both grids (checked in this run)."]
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

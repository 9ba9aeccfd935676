"""Speed of the ``belt_rigid`` core's model (the occupancy grid's frame change) against OpenCV.

    .venv/bin/python bench/bench_belt_rigid.py [--repeats 20] [--out bench/results/belt_rigid.md]

On the camera-belt case of ``bench/belt_case.py`` (frame 2 of a rendered belt drive):
``rigid_addresses`` (the core's address words), ``rigid_fetch`` (the same arithmetic with the
read) of the robot grid into the 600×600 world grid and of the previous 300×300 robot grid,
each against ``cv2.warpAffine`` (``INTER_NEAREST``, float map, ``WARP_INVERSE_MAP``). OpenCV on
one thread; medians of interleaved calls.
"""

from __future__ import annotations

from belt_case import belt_case, cv_rigid, describe
from machine import machine_lines, median_times, speed_args, write_result

import numpy as np

from tarmac.models import belt as bm


def measure(c, repeats):
    """(name, model s, peer s) rows and the share of world cells where the peer agrees."""
    acc_r = np.zeros(c.spec.shape, np.int8)
    acc_r[:] = c.m
    agree = float(np.mean(cv_rigid(c.m, c.Mw, c.wspec.shape) == c.wm))
    t = median_times([
        lambda: bm.rigid_addresses(c.qw, c.wspec.shape, c.spec.shape),
        lambda: bm.rigid_fetch(c.m, c.qw, c.wspec.shape),
        lambda: cv_rigid(c.m, c.Mw, c.wspec.shape),
        lambda: bm.rigid_fetch(acc_r, c.qr, c.spec.shape),
        lambda: cv_rigid(acc_r, c.Mr, c.spec.shape),
    ], repeats)
    rows = [(f"addresses alone, world {c.wspec.rows}×{c.wspec.cols} (`rigid_addresses`)", t[0], None),
            (f"robot -> world grid {c.wspec.rows}×{c.wspec.cols} (`rigid_fetch`)", t[1], t[2]),
            (f"previous robot grid {c.spec.rows}×{c.spec.cols} (`rigid_fetch`)", t[3], t[4])]
    return rows, agree


def table(rows) -> list[str]:
    out = ["| frame change | model ms | cv2.warpAffine nearest ms | model / OpenCV |", "|---|---|---|---|"]
    for name, tm, tc in rows:
        out.append(f"| {name} | {tm * 1e3:.2f} | " + (f"{tc * 1e3:.2f} | {tm / tc:.2f} |" if tc else "— | — |"))
    return out


def main():
    args = speed_args(__doc__, repeats=20)
    c = belt_case()
    rows, agree = measure(c, args.repeats)
    lines = ["# belt_rigid model speed (occupancy grid frame change)", "",
             describe(c, ".venv/bin/python bench/bench_belt_rigid.py", args.repeats), "",
             *machine_lines(), "", *table(rows), "",
             f"`cv2.warpAffine` (float map) agrees with the fixed-point `rigid_fetch` on {100 * agree:.3f} % of "
             "the world cells (checked in this run). `rigid_addresses` is NumPy (the address words as the core "
             "emits them), `rigid_fetch` Numba."]
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

"""Speed of the CLAHE golden model against cv2.createCLAHE on the same 16-bit frames.

    .venv/bin/python bench/bench_clahe.py [--repeats 30] [--out bench/results/clahe.md]

Peers, measured in the same run on the same frames (the 1024x768 CSQ thermal frames and
the 640x512 FLIR Duo Pro R radiometric frame of ``shared/data/thermal_raw16``; random HDR
frames when the data is absent), 256x256 tiles (the thesis's grid, §4.2.2.2):

* ``cv2.createCLAHE(...).apply`` on the uint16 frame (OpenCV's 16-bit path: 65536 bins),
  tile grid ceil(W/256) x ceil(H/256), clip limit the same count per used bin;
* ``cv2.createCLAHE(...).apply`` on ``frame >> 8`` (uint8, 256 bins), for orientation;
* ``ClaheModel.frame`` (Numba, integer arithmetic, bit-exact with the RTL): one frame of the
  core in steady state: output through the previous LUTs, histograms, LUT build.

OpenCV is limited to one thread (``cv2.setNumThreads(1)``): the model is single-threaded.
Each figure is the median of ``--repeats`` calls after a warm-up, the peers interleaved.
"""

from __future__ import annotations


from machine import median_times, speed_args, speed_footer, write_result  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.models.clahe import ClaheModel, clip_factor, grid


def frames():
    try:
        from tarmac.paths import shared_data

        base = shared_data("thermal_raw16")
        csq = [cv2.imread(str(base / f"thermimage_csq1024_frame0000{i}.png"), cv2.IMREAD_UNCHANGED) for i in (1, 2, 3)]
        duo = cv2.imread(str(base / "flirpy_duopror_radiometric.png"), cv2.IMREAD_UNCHANGED)
        return [("1024×768 CSQ frames 1-3", csq), ("640×512 Duo Pro R", [duo])], "shared/data/thermal_raw16"
    except Exception:  # no data: the speed hardly depends on the content
        rng = np.random.default_rng(0)
        f = [rng.integers(13000, 17000, (768, 1024)).astype(np.uint16) for _ in range(3)]
        return [("1024×768 random", f)], "random HDR frames (shared data absent)"



def main():
    args = speed_args(__doc__, repeats=30)
    c = clip_factor(50, 64)
    sets, source = frames()
    rows = []
    for name, fs in sets:
        h, w = fs[0].shape
        ntx, nty = grid(w, h, 256, 256)
        cl16 = cv2.createCLAHE(clipLimit=c / 256 * 64, tileGridSize=(ntx, nty))
        cl8 = cv2.createCLAHE(clipLimit=c / 256 / 4, tileGridSize=(ntx, nty))
        f8 = [(f >> 8).astype(np.uint8) for f in fs]
        m = ClaheModel(256, 256, w, h)
        for f in fs * 2:
            m.frame(f, clip=c)
        k = {"i": 0}

        def nxt():
            k["i"] += 1
            return k["i"] % len(fs)

        t16, t8, tm = median_times([
            lambda: cl16.apply(fs[k["i"] % len(fs)]),
            lambda: cl8.apply(f8[k["i"] % len(fs)]),
            lambda: m.frame(fs[nxt()], clip=c),
        ], args.repeats)
        rows.append((name, t16, t8, tm, w * h))
    lines = [
        "# CLAHE golden model speed",
        "",
        f"Command: `python bench/bench_clahe.py --repeats {args.repeats}`; median of {args.repeats} calls after a "
        "warm-up, the three peers' calls interleaved; 256×256 tiles, clip factor 32.5 (α = 50, Smax = 64).",
        "",
        "| frames | cv2 CLAHE uint16 ms | cv2 CLAHE uint8 ms | model ms | model Mpx/s | model / cv2 uint16 | model / cv2 uint8 |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, t16, t8, tm, n in rows:
        lines.append(f"| {name} | {t16 * 1e3:.2f} | {t8 * 1e3:.2f} | {tm * 1e3:.2f} | {n / tm / 1e6:.0f} | "
                     f"{tm / t16:.2f} | {tm / t8:.2f} |")
    lines += speed_footer(f"* frames: {source}", note=(
        "Ratios are time ratios (< 1: the model is faster). The model's figure is a whole frame of the core: "
        "interpolated output through the previous frame's LUTs, the 1024-bin tile histograms and the LUT build."))
    write_result("\n".join(lines) + "\n", args.out)


if __name__ == "__main__":
    main()

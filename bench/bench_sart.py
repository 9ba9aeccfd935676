"""Benchmark of the SART accelerator: the model pipeline vs its OpenCV peer chain, and the
simulated top on its two harnesses (cocotb VideoTB vs the compiled fast path), same run.

* model: ``tarmac.models.sart.SartModel.frame`` per frame pair (CLAHE, two remaps, fusion,
  Harris tile points); peer: ``cv2.createCLAHE`` on the 16-bit frame (then >> 8), two
  ``cv2.remap`` (float maps), a luma-max fusion in NumPy and ``cv2.cornerHarris``;
* RTL: simulated clock cycles per second of ``tarmac_sart_top`` through
  ``tarmac.sim.sart_rtl`` (cocotb, formal checkers bound) and through
  ``tarmac.sart.host.SartHost`` (Verilator C++ harness, no checkers), each output compared
  with the model bit for bit.

Writes ``bench/results/sart.md``. Run: ``python bench/bench_sart.py [--frames 3]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from machine import machine_line  # noqa: E402

from tarmac.models.sart import SartModel, SartSettings  # noqa: E402


def scene(scale: float, frames: int, n_lines: int):
    from tarmac.geometry.registration import pad_to, registration_tables
    from tarmac.scene.generate import render_views, scene_cameras
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    cams = scene_cameras(scale)
    reg = registration_tables(cams["ir"].calib, cams["ir"].T_vehicle_camera, cams["vis"].calib,
                              cams["vis"].T_vehicle_camera, n_lines=n_lines)
    airport, weather = build_airport(3), get_weather("night")
    traj = taxi_trajectory(frames, fps=30.0, seed=3, t0=20.0)
    irs, viss = [], []
    for i in range(frames):
        im, _ = render_views(airport, cams, weather, traj.poses[i], frame=i, seed=3)
        irs.append(pad_to(im["ir"], reg.out_size))
        viss.append(pad_to(cv2.cvtColor(im["vis"], cv2.COLOR_BGR2RGB), reg.out_size))
    return irs, viss, reg


def peer_frame(ir16, vis, maps_ir, maps_vis, clahe):
    ir8 = (clahe.apply(ir16) >> 8).astype(np.uint8)
    a = cv2.remap(ir8, *maps_ir, cv2.INTER_LINEAR)
    b = cv2.remap(vis, *maps_vis, cv2.INTER_LINEAR)
    y = (77 * b[..., 0].astype(np.int32) + 150 * b[..., 1] + 29 * b[..., 2] + 128) >> 8
    d = np.maximum(a.astype(np.int32), y) - y
    out = np.clip(b.astype(np.int32) + d[..., None], 0, 255).astype(np.uint8)
    r = cv2.cornerHarris(a, 3, 3, 0.04)
    return out, r


def maps_of(table):
    from tarmac.geometry.registration import table_source_points

    x, y, _ = table_source_points(table)
    return x.astype(np.float32), y.astype(np.float32)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--skip-cocotb", action="store_true")
    a = ap.parse_args()
    cv2.setNumThreads(1)
    load0 = os.getloadavg()
    rows, rtl_rows = [], []
    for name, scale, n_lines, config in (("256×192", 0.25, 64, "qxga"), ("1024×768", 1.0, 256, "xga")):
        irs, viss, reg = scene(scale, a.frames, n_lines)
        h, w = irs[0].shape
        params = {"MAX_W": w, "MAX_H": h, "CLAHE_TILE": 64 if scale < 1 else 256, "N_LINES": n_lines,
                  "HARRIS_TILE": 5 if scale < 1 else 7}
        m = SartModel(reg.ir_table, reg.vis_table, params)
        m.frame(irs[0], viss[0])  # warm-up (Numba)
        m = SartModel(reg.ir_table, reg.vis_table, params)
        t_model = []
        want = []
        for ir, vis in zip(irs, viss):
            t0 = time.perf_counter()
            want.append(m.frame(ir, vis, SartSettings()))
            t_model.append(time.perf_counter() - t0)
        mi, mv = maps_of(reg.ir_table), maps_of(reg.vis_table)
        clahe = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(4, 3))
        peer_frame(irs[0], viss[0], mi, mv, clahe)
        t_peer = []
        for ir, vis in zip(irs, viss):
            t0 = time.perf_counter()
            peer_frame(ir, vis, mi, mv, clahe)
            t_peer.append(time.perf_counter() - t0)
        tm, tp = statistics.median(t_model) * 1e3, statistics.median(t_peer) * 1e3
        rows.append(f"| {name} | {tm:.1f} | {tp:.1f} | {tm / tp:.2f} |")

        from tarmac.sart.host import SartHost

        host = SartHost(config)
        t0 = time.perf_counter()
        host.build(search=False)  # no request sets in this bench: the build without the search core
        tb_build = time.perf_counter() - t0
        r = host.run(irs, viss, reg.ir_table, reg.vis_table)
        ok = all(np.array_equal(d, f.display) for d, f in zip(r.displays, want)) and \
            all(np.array_equal(p, f.points) for p, f in zip(r.points, want)) and \
            all(np.array_equal(c, f.contour) for c, f in zip(r.contours, want))
        rtl_rows.append(f"| {name} | fast path (C++) | {a.frames} | {r.cycles} | {r.sim_s:.2f} | "
                        f"{r.cycles / r.sim_s / 1e6:.3f} | {r.cpu_s:.2f} | {r.cycles / r.cpu_s / 1e6:.3f} | "
                        f"{'yes' if ok else 'NO'} |")
        print(rtl_rows[-1], f"(build {tb_build:.0f} s)", flush=True)
        if not a.skip_cocotb and scale < 1:
            from tarmac.sim.sart_rtl import OUT, PTS, queue_frames, sart_tb

            tb = sart_tb(config)
            mm = SartModel(reg.ir_table, reg.vis_table, {k: int(v) for k, v in tb.parameters.items()})
            fr = queue_frames(tb, mm, irs, viss, [SartSettings()] * a.frames)
            res = tb.run("none", seed=1)
            ok = all(np.array_equal(g, f.display) for g, f in zip(res.frames[OUT], fr)) and \
                all(np.array_equal(g, f.points) for g, f in zip(res.frames[PTS], fr))
            rtl_rows.append(f"| {name} | cocotb VideoTB | {a.frames} | {res.n_cycles} | {res.wall_s:.2f} | "
                            f"{res.n_cycles / res.wall_s / 1e6:.3f} | {res.cpu_s:.2f} | "
                            f"{res.n_cycles / res.cpu_s / 1e6:.3f} | {'yes' if ok else 'NO'} |")
            print(rtl_rows[-1], flush=True)
    load = os.getloadavg()
    text = "\n".join([
        "# SART accelerator: model pipeline and simulated top",
        "",
        f"Command: `python bench/bench_sart.py --frames {a.frames}`; night taxi scene (tarmac.scene, seed 3).",
        "",
        "## Model pipeline vs OpenCV peer chain (ms per frame pair, median)",
        "",
        "| size | model ms | OpenCV peer ms | model / peer |",
        "|---|---|---|---|",
        *rows,
        "",
        "Peer: cv2.createCLAHE (16-bit, 4×3 tiles) >> 8, cv2.remap ×2 (float maps from the same",
        "tables), luma-max fusion in NumPy, cv2.cornerHarris; not bit-exact, the same work.",
        "",
        "## Simulated top: clock cycles per second",
        "",
        "| size | harness | frames | cycles | seconds | M cycles/s | CPU s | M cycles / CPU s | == model |",
        "|---|---|---|---|---|---|---|---|---|",
        *rtl_rows,
        "",
        "Seconds: the clock loop only (the fast path's own timer; VideoTB's wall time of the run,",
        "build excluded). CPU s: the fast path's process (user + system, its file I/O included);",
        "VideoTB's simulator process. On this shared machine the CPU figure is the one to compare",
        "with the issue's 2 M cycles/s (the wall figure also counts the other jobs). The cocotb",
        "build binds the formal stream checkers; the fast path has none. == model: display, points +",
        "descriptors (and on the fast path the contour stream) bit for bit.",
        "",
        f"Machine: {machine_line()} Load average (1 / 5 / 15 min) at the start {load0[0]:.2f} / "
        f"{load0[1]:.2f} / {load0[2]:.2f}, at the end {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}.",
        "",
    ])
    (HERE / "results" / "sart.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

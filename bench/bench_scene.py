"""Rendering speed of synthetic sequences at full size, per weather preset, both cameras.

    /work/venv/bin/python bench/bench_scene.py [--frames 8] [--start 20] [--out bench/results/scene.md]

For each preset, the generator's own loop is timed piece by piece on the same poses
(``--frames`` frames from ``--start`` s along the route, so the turn and the runway crossing
are in view): LWIR render (1024x768), visible render (960x720), writing the frame (PNG
encoding of images and masks, depth .npy, atomic renames). One end-to-end
``generate_sequence`` (clear) run checks that the pieces add up. The first frame of each
camera is a warm-up (ray tables and ground maps are cached per camera/airport) and is timed
separately.

Peer, measured in the same run before and after each preset: ``cv2.remap`` of a 1024x768 RGB
frame (float maps, INTER_LINEAR), a fixed, well-known per-pixel operation, so figures from
other machines can be compared through the ratio.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

from machine import cpu_model  # bench/machine.py: scripts run from bench/

import cv2
import numpy as np

from tarmac.scene.generate import generate_sequence, render_views, scene_cameras
from tarmac.scene.sequence import SequenceWriter
from tarmac.scene.trajectory import taxi_trajectory
from tarmac.scene.weather import get_weather
from tarmac.scene.world import build_airport

PRESETS = ("clear", "night", "fog", "night-fog", "rain")


def remap_peer(repeats=20) -> float:
    w, h = 1024, 768
    K = np.array([[706.0, 0, 515.3], [0, 706.0, 380.8], [0, 0, 1]])
    mx, my = cv2.initUndistortRectifyMap(K, np.array([-0.085, 0.012, 0, 0, 0]), None, K, (w, h), cv2.CV_32FC1)
    img = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
    cv2.remap(img, mx, my, cv2.INTER_LINEAR)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        cv2.remap(img, mx, my, cv2.INTER_LINEAR)
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def bench_preset(preset, frames, start, seed, tmp):
    cams = scene_cameras(1.0)
    airport = build_airport(seed)
    weather = get_weather(preset)
    traj = taxi_trajectory(frames + 1, seed=seed, t0=start)
    w = SequenceWriter(tmp / preset, {n: c.calib for n, c in cams.items()},
                       {n: c.T_vehicle_camera for n, c in cams.items()})
    per = {"ir": [], "vis": [], "write": []}
    warm = {}
    for i in range(frames + 1):
        images, truth = {}, {}
        for name in ("ir", "vis"):
            t = time.perf_counter()
            im, tr = render_views(airport, {name: cams[name]}, weather, traj.poses[i], frame=i, seed=seed)
            dt = time.perf_counter() - t
            images.update(im)
            truth.update(tr)
            if i == 0:
                warm[name] = dt
            else:
                per[name].append(dt)
        t = time.perf_counter()
        w.write_frame(i, images, truth)
        if i:
            per["write"].append(time.perf_counter() - t)
    size = sum(p.stat().st_size for d in ("ir", "vis", "truth") for p in (tmp / preset / d).rglob("*") if p.is_file())
    med = {k: float(np.median(v)) for k, v in per.items()}
    med["mb"] = size / (frames + 1) / 1e6
    return med, warm


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--start", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "scene.md"))
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_scene_"))
    try:
        rows = []
        for preset in PRESETS:
            peer = remap_peer()  # just before each preset: the load of the shared machine drifts
            med, warm = bench_preset(preset, args.frames, args.start, args.seed, tmp)
            peer = min(peer, remap_peer())
            total = med["ir"] + med["vis"] + med["write"]
            rows.append((preset, med, warm, total, peer))
            print(f"{preset}: ir {med['ir'] * 1e3:.0f} ms, vis {med['vis'] * 1e3:.0f} ms, write {med['write'] * 1e3:.0f} ms "
                  f"-> {1 / total:.2f} frames/s", flush=True)
        t = time.perf_counter()
        generate_sequence(tmp / "e2e", preset="clear", frames=args.frames, seed=args.seed, start=args.start,
                          progress=False)
        e2e = (time.perf_counter() - t) / args.frames
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    lines = [
        "# Synthetic scene rendering speed (full size, both cameras)",
        "",
        f"Command: `python bench/bench_scene.py --frames {args.frames} --start {args.start:g}`; median over "
        f"{args.frames} frames (poses from t = {args.start:g} s on the route, seed {args.seed}) after one warm-up frame.",
        "",
        "| preset | LWIR 1024×768 ms | visible 960×720 ms | write ms | frames/s (both cameras + truth + write) "
        "| warm-up frame s (ir, vis) | MB on disk / frame | cv2.remap peer ms | frame / remap |",
        "|---|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for preset, med, warm, total, peer in rows:
        lines.append(f"| {preset} | {med['ir'] * 1e3:.0f} | {med['vis'] * 1e3:.0f} | {med['write'] * 1e3:.0f} | "
                     f"{1 / total:.2f} | {warm['ir']:.2f}, {warm['vis']:.2f} | {med['mb']:.2f} | {peer * 1e3:.2f} | "
                     f"{total / peer:.0f} |")
    la = os.getloadavg()
    lines += [
        "",
        f"End to end, `generate_sequence(preset='clear', frames={args.frames})` including airport build, trajectory, "
        f"IMU/odometry, tables and warm-up: {e2e:.2f} s/frame ({1 / e2e:.2f} frames/s).",
        "",
        "`write` is the frame's share of `SequenceWriter.write_frame`: two 16/8-bit PNG images, six mask PNGs and two "
        "lossless float32 depth TIFFs (deflate + floating-point predictor), each through a temporary file and a rename.",
        "",
        "Peer (same run): `cv2.remap` of a 1024×768 RGB frame, float maps, INTER_LINEAR, median of 20, timed just "
        "before and just after each preset (the faster of the two is shown); the last column is (one sequence "
        "frame) / (one remap). On a loaded shared machine the figures move by tens of per cent between runs.",
        "",
        "Machine:",
        f"* CPU: {platform.processor() or platform.machine()} ({cpu_model()}), {os.cpu_count()} logical cores, "
        f"shared with other jobs (load average at the end {la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f})",
        f"* Python {platform.python_version()}, NumPy {np.__version__}, OpenCV {cv2.__version__} "
        f"(default threads: {cv2.getNumThreads()}); the renderer is NumPy, single-threaded apart from OpenCV calls",
        f"* Date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

"""Rendering speed of synthetic sequences at full size, per weather preset, both cameras.

    python bench/bench_scene.py [--frames 8] [--start 20] [--out bench/results/scene.md]
                                [--baseline-src DIR] [--baseline-name NAME]

For each preset, the generator's own loop is timed piece by piece on the same poses
(``--frames`` frames from ``--start`` s along the route, so the turn and the runway crossing
are in view): LWIR render (1024x768), visible render (960x720), writing the frame (PNG
encoding of images and masks, depth TIFFs, atomic renames), then ``generate_sequence``'s own
frame loop over the same poses (cameras on threads, writing on a background thread while the
next frame renders): its CPU time per frame gives the one-core figure, its wall time the
two-core figure of this (shared) machine. One end-to-end
``generate_sequence`` (clear) run checks that the pieces add up. The first frame of each
camera is a warm-up (ray tables and ground maps are cached per camera/airport) and is timed
separately.

Every stage is timed twice: wall clock (what a user waits on this machine) and the process's
CPU time (all its threads; on a shared machine far less disturbed by the other jobs than the
wall clock). ``--baseline-src DIR`` also times another version of the renderer in the same run:
``DIR`` is a source tree (e.g. ``git worktree add /tmp/old <commit>`` or ``git archive``) whose
``src`` goes first on ``PYTHONPATH`` of a child process running this script; its rows are shown
next to this tree's, preset by preset, alternating which version runs first.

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
import numba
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


def bench_preset(preset, frames, start, seed, tmp, workers=2):
    cams = scene_cameras(1.0)
    airport = build_airport(seed)
    weather = get_weather(preset)
    traj = taxi_trajectory(frames + 1, seed=seed, t0=start)
    w = SequenceWriter(tmp / preset, {n: c.calib for n, c in cams.items()},
                       {n: c.T_vehicle_camera for n, c in cams.items()})
    per = {k: [] for k in ("ir", "vis", "both", "write", "ir_cpu", "vis_cpu", "both_cpu", "write_cpu")}
    warm = {}
    for i in range(frames + 1):
        images, truth = {}, {}
        for name in ("ir", "vis"):
            t, c = time.perf_counter(), time.process_time()
            im, tr = render_views(airport, {name: cams[name]}, weather, traj.poses[i], frame=i, seed=seed)
            dt, dc = time.perf_counter() - t, time.process_time() - c
            images.update(im)
            truth.update(tr)
            if i == 0:
                warm[name] = dt
            else:
                per[name].append(dt)
                per[name + "_cpu"].append(dc)
        # both cameras as the generator renders them (on threads since the Numba renderer)
        t, c = time.perf_counter(), time.process_time()
        render_views(airport, cams, weather, traj.poses[i], frame=i, seed=seed)
        if i:
            per["both"].append(time.perf_counter() - t)
            per["both_cpu"].append(time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        w.write_frame(i, images, truth)
        if i:
            per["write"].append(time.perf_counter() - t)
            per["write_cpu"].append(time.process_time() - c)
    size = sum(p.stat().st_size for d in ("ir", "vis", "truth") for p in (tmp / preset / d).rglob("*") if p.is_file())
    med = {k: float(np.median(v)) for k, v in per.items()}
    med["mb"] = size / (frames + 1) / 1e6
    med["loop"], med["loop_cpu"] = generator_loop(airport, cams, weather, traj, frames, seed, tmp / f"{preset}_loop")
    if workers > 1:
        la0 = os.getloadavg()[0]
        med["proc"], med["proc_cpu"] = generator_workers(airport, cams, weather, traj, frames, seed,
                                                         tmp / f"{preset}_proc", workers)
        med["steady"], med["steady_cpu"] = generator_workers_steady(airport, cams, weather, traj, frames, seed,
                                                                     tmp / f"{preset}_steady", workers)
        med["proc_load"] = 0.5 * (la0 + os.getloadavg()[0])
    return med, warm


def generator_loop(airport, cams, weather, traj, frames, seed, out):
    """``generate_sequence``'s own frame loop on the same (warm) poses: both cameras through
    ``render_views`` (on threads), frame i written on a background thread while frame i + 1
    renders. Returns (wall, CPU) seconds per frame."""
    from concurrent.futures import ThreadPoolExecutor

    w = SequenceWriter(out, {n: c.calib for n, c in cams.items()}, {n: c.T_vehicle_camera for n, c in cams.items()})
    with ThreadPoolExecutor(max_workers=1) as background:
        pending = None
        t, c = time.perf_counter(), time.process_time()
        for i in range(1, frames + 1):
            images, truth = render_views(airport, cams, weather, traj.poses[i], frame=i, seed=seed)
            if pending is not None:
                pending.result()
            pending = background.submit(w.write_frame, i, images, truth)
        pending.result()
        return (time.perf_counter() - t) / frames, (time.process_time() - c) / frames


def generator_workers(airport, cams, weather, traj, frames, seed, out, workers=2):
    """``generate_sequence``'s frame loop with ``workers`` forked worker processes on the same
    poses (each renders and encodes whole frames, this process writes them in order), from
    starting the pool to the last file written and the workers joined. Returns (wall, CPU)
    seconds per frame; CPU = this process + its workers (``RUSAGE_CHILDREN``)."""
    import multiprocessing
    import resource

    import tarmac.scene.generate as gen

    w = SequenceWriter(out, {n: c.calib for n, c in cams.items()}, {n: c.T_vehicle_camera for n, c in cams.items()})
    counter = np.arange(frames + 1)
    gen._JOB = dict(airport=airport, cams=cams, weather=weather, poses=traj.poses, counter=counter, seed=seed, nuc=0,
                    ego_body=None, blurs=[], blur_px=9, gain_jump=None, occupancy=None, writer=w)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t, c = time.perf_counter(), time.process_time()
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            for files in pool.imap(gen._frame_files, range(1, frames + 1)):
                w.write_encoded(files)
            pool.close()
            pool.join()
    finally:
        gen._JOB = None
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu += (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return wall / frames, cpu / frames


def _warm_worker(barrier):
    """Worker initializer of the steady-state loop: one warm-up frame (Numba kernels loaded, the
    worker's buffers faulted in; its files are not written), then wait for the other workers."""
    import tarmac.scene.generate as gen

    gen._frame_files(0)
    barrier.wait()


def _timed_frame(i):
    import tarmac.scene.generate as gen

    c = time.process_time()
    files = gen._frame_files(i)
    return files, time.process_time() - c


def generator_workers_steady(airport, cams, weather, traj, frames, seed, out, workers=2):
    """The worker-process loop of :func:`generator_workers` once the workers are warm (each has
    rendered a warm-up frame first): what a long sequence gives per frame. Wall from the first
    frame submitted to the last written; CPU = this process's + each frame's in its worker."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    import tarmac.scene.generate as gen

    w = SequenceWriter(out, {n: c.calib for n, c in cams.items()}, {n: c.T_vehicle_camera for n, c in cams.items()})
    gen._JOB = dict(airport=airport, cams=cams, weather=weather, poses=traj.poses, counter=np.arange(frames + 1),
                    seed=seed, nuc=0, ego_body=None, blurs=[], blur_px=9, gain_jump=None, occupancy=None, writer=w)
    ctx = multiprocessing.get_context("fork")
    try:
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_warm_worker,
                                 initargs=(ctx.Barrier(workers),)) as pool:
            pool.submit(os.getpid).result()  # (returns once every worker is warm)
            t, c = time.perf_counter(), time.process_time()
            worker_cpu = 0.0
            for files, dc in pool.map(_timed_frame, range(1, frames + 1)):
                w.write_encoded(files)
                worker_cpu += dc
            wall, cpu = time.perf_counter() - t, time.process_time() - c + worker_cpu
    finally:
        gen._JOB = None
    return wall / frames, cpu / frames


def _fps(med):
    """frames/s from wall clock (both cameras as render_views does it + write) and from CPU time."""
    return 1 / (med["both"] + med["write"]), 1 / (med["both_cpu"] + med["write_cpu"])


def _row_line(label, med, warm, peer):
    fw, fc = _fps(med)
    ms = " | ".join(f"{med[k] * 1e3:.0f} ({med[k + '_cpu'] * 1e3:.0f})" for k in ("ir", "vis", "both", "write", "loop"))
    if "proc" in med:
        proc = (f"{med['proc'] * 1e3:.0f} ({med['proc_cpu'] * 1e3:.0f}) | {med['steady'] * 1e3:.0f} "
                f"({med['steady_cpu'] * 1e3:.0f}) | **{1 / med['steady']:.2f}** ({1 / med['proc']:.2f}) | "
                f"**{2 / med['steady_cpu']:.2f}** ({2 / med['proc_cpu']:.2f}) | {med['proc_load']:.1f}")
    else:
        proc = "— | — | — | — | —"
    return (f"| {label} | {ms} | {proc} | {1 / med['loop_cpu']:.2f} | {1 / med['loop']:.2f} | {fw:.2f} | {fc:.2f} | "
            f"{warm['ir']:.2f}, {warm['vis']:.2f} | {med['mb']:.2f} | {peer * 1e3:.2f} | {med['loop_cpu'] / peer:.0f} |")


def _run_baseline(src: Path, preset, args, tmp):
    """This script on another source tree, in a child process; returns its (med, warm, peer)."""
    import json
    import subprocess
    import sys

    out = tmp / f"baseline_{preset}.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(src / "src"), os.environ.get("PYTHONPATH", "")]))
    subprocess.run([sys.executable, str(Path(__file__).resolve()), "--presets", preset, "--frames", str(args.frames),
                    "--start", str(args.start), "--seed", str(args.seed), "--json", str(out), "--no-e2e",
                    "--workers", "1"],
                   env=env, check=True, cwd=Path(__file__).resolve().parent)
    r = json.loads(out.read_text())[0]
    return r["med"], r["warm"], r["peer"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--start", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--presets", default=",".join(PRESETS), help="comma-separated weather presets")
    ap.add_argument("--baseline-src", type=Path, default=None,
                    help="source tree of another renderer version to time in the same run")
    ap.add_argument("--baseline-name", default="baseline", help="label of the baseline rows")
    ap.add_argument("--json", type=Path, default=None, help=argparse.SUPPRESS)  # child of --baseline-src
    ap.add_argument("--workers", type=int, default=2,
                    help="worker processes of the process loop (1: skip it; the baseline child runs with 1)")
    ap.add_argument("--no-e2e", action="store_true", help="skip the end-to-end generate_sequence run")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "scene.md"))
    args = ap.parse_args()
    presets = [p for p in args.presets.split(",") if p]
    tmp = Path(tempfile.mkdtemp(prefix="bench_scene_"))
    e2e = None
    try:
        rows = []
        for k, preset in enumerate(presets):
            base = None
            if args.baseline_src is not None and k % 2 == 0:
                base = _run_baseline(args.baseline_src, preset, args, tmp)
            peer = remap_peer()  # just before each preset: the load of the shared machine drifts
            med, warm = bench_preset(preset, args.frames, args.start, args.seed, tmp, args.workers)
            peer = min(peer, remap_peer())
            if args.baseline_src is not None and k % 2 == 1:
                base = _run_baseline(args.baseline_src, preset, args, tmp)
            rows.append((preset, med, warm, peer, base))
            fw, fc = _fps(med)
            print(f"{preset}: ir {med['ir'] * 1e3:.0f} ms, vis {med['vis'] * 1e3:.0f} ms, both {med['both'] * 1e3:.0f} ms, "
                  f"write {med['write'] * 1e3:.0f} ms -> {fw:.2f} frames/s (from CPU time {fc:.2f}); generator loop "
                  f"{med['loop'] * 1e3:.0f} ms wall, {med['loop_cpu'] * 1e3:.0f} ms CPU / frame"
                  + (f"; {args.workers} processes {med['proc'] * 1e3:.0f} ms wall, {med['proc_cpu'] * 1e3:.0f} ms CPU / "
                     f"frame -> {1 / med['proc']:.2f} frames/s, warm {med['steady'] * 1e3:.0f} ms wall, "
                     f"{med['steady_cpu'] * 1e3:.0f} ms CPU -> {1 / med['steady']:.2f} frames/s, from CPU "
                     f"{2 / med['steady_cpu']:.2f} (load {med['proc_load']:.1f})" if "proc" in med else "")
                  + (f"; {args.baseline_name}: {_fps(base[0])[0]:.2f} ({_fps(base[0])[1]:.2f})" if base else ""),
                  flush=True)
        if args.json is not None:
            import json

            args.json.write_text(json.dumps([dict(preset=p, med=m, warm=w, peer=pe) for p, m, w, pe, _ in rows]))
            return
        if not args.no_e2e:
            t = time.perf_counter()
            generate_sequence(tmp / "e2e", preset="clear", frames=args.frames, seed=args.seed, start=args.start,
                              progress=False)
            e2e = (time.perf_counter() - t) / args.frames
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    lines = [
        "# Synthetic scene rendering speed (full size, both cameras)",
        "",
        f"Command: `python bench/bench_scene.py --frames {args.frames} --start {args.start:g}"
        + (f" --baseline-src <{args.baseline_name}>" if args.baseline_src is not None else "")
        + f"`; median over {args.frames} frames (poses from t = {args.start:g} s on the route, seed {args.seed}) "
        "after one warm-up frame.",
        "",
        "Each time is wall clock, with the process's CPU time (all threads) in brackets. *both* is one call of "
        "`render_views` for the two cameras (on threads); *write* one `SequenceWriter.write_frame`; *threads loop* "
        "is `generate_sequence`'s one-process loop over the same poses (both cameras on threads, frame i written on "
        "a background thread while frame i + 1 renders), per frame. *2 processes* is its default loop for "
        "full-size sequences (`workers`: two forked worker processes, each rendering and encoding whole frames, "
        "the parent writing them in order), from starting the workers to the last file written, per frame, CPU "
        "of the parent and both workers in brackets (so it includes starting two workers: each loads the Numba "
        "kernels and faults in its ~100 MB of buffers once, ~0.25 s of CPU); *2 processes, warm*: the same "
        "loop once each worker has rendered a warm-up frame (what a long sequence gives per frame; CPU = the "
        "parent's + each frame's in its worker). **Their wall clock is the figure of the goal (5 frames/s on "
        "this 2-core machine)**, measured with the machine's other jobs running (*load*: the 1-min load average "
        "during it; above 2 the workers get less than the two cores: the wall figures then say little); *from "
        "CPU* = 2 / (CPU per frame), what two otherwise idle cores give (warm, and in brackets from the cold "
        "loop). *One core* = 1 / (CPU per frame of the threads loop). The two serial columns are 1 / (both + "
        "write) wall and CPU (the figures of the earlier tables).",
        "",
        "| preset | LWIR 1024×768 ms | visible 960×720 ms | both cameras ms | write ms | threads loop ms / frame | "
        "2 processes ms / frame | 2 processes, warm, ms / frame | **frames/s, 2 processes, wall, warm** (cold) | "
        "**frames/s, 2 processes, from CPU (idle 2 cores), warm** (cold) | "
        "load | frames/s, one core (1 / CPU) | frames/s, threads loop, wall | frames/s serial, wall | "
        "frames/s serial, from CPU | warm-up frame s (ir, vis) | MB on disk / frame | cv2.remap peer ms | "
        "frame CPU / remap |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for preset, med, warm, peer, base in rows:
        lines.append(_row_line(preset, med, warm, peer))
        if base is not None:
            lines.append(_row_line(f"{preset}, {args.baseline_name}", *base))
    la = os.getloadavg()
    if e2e is not None:
        lines += ["", f"End to end, `generate_sequence(preset='clear', frames={args.frames})` including airport build, "
                  f"trajectory, IMU/odometry, tables and warm-up: {e2e:.2f} s/frame ({1 / e2e:.2f} frames/s)."]
    lines += [
        "",
        "`write` is the frame's share of `SequenceWriter.write_frame`: two 16/8-bit PNG images, six mask PNGs and two "
        "lossless float32 depth TIFFs (deflate + floating-point predictor), rows filtered with NumPy and deflated by "
        "ISA-L (`tarmac.scene.sequence.png`), encoded side by side on a few threads (in a worker process: one "
        "after the other), each written through a temporary file and a rename.",

        "",
        "Peer (same run): `cv2.remap` of a 1024×768 RGB frame, float maps, INTER_LINEAR, median of 20, timed just "
        "before and just after each preset (the faster of the two is shown); the last column is (CPU time of one "
        "frame of the generator loop) / (one remap). On a loaded shared machine the figures move by tens of per cent between runs.",
        "",
        "Machine:",
        f"* CPU: {platform.processor() or platform.machine()} ({cpu_model()}), {os.cpu_count()} logical cores, "
        f"shared with other jobs (load average at the end {la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f})",
        f"* Python {platform.python_version()}, NumPy {np.__version__}, Numba {numba.__version__}, OpenCV "
        f"{cv2.__version__} (default threads: {cv2.getNumThreads()}); the renderer is NumPy + single-threaded "
        "Numba kernels, one thread per camera (threads loop) or one process per frame (2 processes), the writer "
        "encodes on up to 4 threads, deflate by ISA-L (isal); glibc heap kept "
        "(`generate.steady_heap`, this tree's renderer sets it)",
        f"* Date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

"""Speed of the whole ``tarmac run`` frame at full size, stage by stage, against the same
chain written with OpenCV calls, in one run.

    python bench/bench_run.py [--frames 10] [--out bench/results/run.md] [--seq DIR]
                              [--repeats N] [--in-flight N] [--switch-interval MS]

Renders a full-size sequence (IR 1024x768 + visible 960x720, night-fog, 16.5 s into the route,
``--frames`` frames), then runs it through :class:`tarmac.sart.pipeline.Pipeline` (model
backend, after a warm-up, without the truth stages: what a camera link runs) twice: in order on
one thread (the time of each stage: median over the frames where every stage runs, i.e. mono
IPM has its frame n - 4 and CLAHE its table), and on the two-thread scheduler of
``Pipeline.run_frames`` with two frames in flight (the frame period); the scheduler's period on
two idle cores is also simulated from the measured stage times (``simulated_period``). The filters' state (CLAHE tables, SLAM, IPM history)
runs across the frames, so every frame is a real step of the sequence, not a repeat.

One more two-thread run with the frames in memory times every stage three ways in the thread
that runs it (``_lanes_run``): CPU time, the time it waited for a core (the run queue,
``/proc/thread-self/schedstat``) and the rest of its wall time, in which it was blocked — the
stages do no I/O there, so that is the time it waited for the GIL. ``--in-flight`` and
``--switch-interval`` change the scheduler's frames in flight and the interpreter's GIL switch
interval for all runs (to try them on idle cores; the outputs do not depend on either).

The OpenCV peer chain on the same frame: ``np.percentile`` + ``convertScaleAbs`` for the IR
(CLAHE's peer: ``cv2.createCLAHE`` on the 8-bit frame); ``cv2.remap`` of both cameras with the
same registration maps (``CV_16SC2``); the ``max`` fusion of ``bench_fusion.py``;
``cv2.cornerHarris`` for the points, ``cv2.Sobel`` x2 for the contours,
``cv2.warpPerspective`` for the bird's-eye view and for the IPM ego-motion warp, ``absdiff``,
``threshold``, ``erode``, ``dilate`` and ``connectedComponentsWithStats`` for IPM. Host stages
(SLAM, envelope, pose, display) have no peer: the same code on both sides. OpenCV runs on one
thread, as the model.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from machine import machine_line, median_ms  # bench/machine.py: scripts run from bench/


def cv_max(ir, vis):
    y = cv2.cvtColor(vis, cv2.COLOR_RGB2GRAY)
    d = cv2.subtract(cv2.max(ir, y), y)
    return cv2.add(vis, cv2.merge([d, d, d]))


def simulated_period(pipe, cost: dict, workers: int = 2, frames: int = 60) -> float:
    """The frame period (ms) of :meth:`Pipeline.run_frames`' scheduler on ``workers`` idle cores
    with stage times ``cost`` (ms; the measured CPU times): an event simulation of the same rule
    (a free worker reads the next admitted frame's files if it may, else takes the ready task of
    the earliest frame, stages in order; a task is ready
    when the stages it reads are done for its frame and it is done for the previous frame; at
    most ``IN_FLIGHT`` frames beyond the last finished one). Ignores the GIL and the memory the
    two cores share: a bound, not a measurement."""
    order = ["load"] + [info.name for info, _ in pipe.stages]
    deps = {"load": (), **{n: ("load",) + d for n, d in pipe._deps().items()}}
    done = [set() for _ in range(frames)]
    started = [set() for _ in range(frames)]
    running = []  # (end, frame, stage)
    now, admitted, finish = 0.0, min(frames, pipe.IN_FLIGHT), []
    while len(finish) < frames:
        picked = True
        while len(running) < workers and picked:
            picked = False
            for k in range(admitted):  # the files first (the scheduler's read-ahead)
                if "load" not in started[k] and (k == 0 or "load" in done[k - 1]):
                    started[k].add("load")
                    running.append((now + cost.get("load", 0.0), k, "load"))
                    picked = True
                    break
            if picked:
                continue
            for k in range(admitted):
                if len(done[k]) == len(order):
                    continue
                for n in order:
                    if n in started[k] or (k and n not in done[k - 1]) or not all(d in done[k] for d in deps[n]):
                        continue
                    started[k].add(n)
                    running.append((now + cost.get(n, 0.0), k, n))
                    picked = True
                    break
                if picked:
                    break
        running.sort()
        now, k, n = running.pop(0)
        done[k].add(n)
        while len(finish) < frames and len(done[len(finish)]) == len(order):
            finish.append(now)
            admitted = min(frames, len(finish) + pipe.IN_FLIGHT)
    half = frames // 2
    return (finish[-1] - finish[half]) / (frames - 1 - half)


def _run(seq, threads, frames, in_memory=False):
    """One run of ``frames`` frames; ``in_memory``: the frames decoded before the run and
    handed to the pipeline from memory (as a camera link gives them: no PNG decoding).
    Also returns the wall clock of the frames where every stage runs (first to last result,
    the frame period of the run as a user sees it) and the load average around the run."""
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline

    pipe = Pipeline(seq, envelope_for("A320"), threads=threads, metrics=False)
    pipe.warm_up()
    if in_memory:
        # the frames as the load task leaves them (the visible frame already in the remap
        # core's padded RGB frame, as a camera link's DMA would write it)
        cache = {i: pipe._load(i) for i in range(frames)}
        pipe._load = cache.__getitem__  # the scheduler's load task then only picks the frame up
    per, cpu, walls, cpus, full, ends = {}, {}, [], [], [], []
    load0 = os.getloadavg()[0]
    c0 = time.process_time()
    for i, r in enumerate(pipe.run_frames(range(frames))):
        c1 = time.process_time()
        ends.append(time.perf_counter())
        cpus.append((c1 - c0) * 1e3)  # the process's CPU time from the last frame's result to this one's
        c0 = c1
        walls.append(r.times_ms["frame"])
        if r.core_flags.get("ipm", {}).get("primed"):
            full.append(i)
            for k, v in r.times_ms.items():
                per.setdefault(k, []).append(v)
            for k, v in r.cpu_ms.items():
                cpu.setdefault(k, []).append(v)
    pipe.close()
    load1 = os.getloadavg()[0]
    # the wall period over the steady frames: from the first full frame's result to the last's
    span = (ends[full[-1]] - ends[full[0]]) * 1e3 / max(len(full) - 1, 1) if len(full) > 1 else float("nan")
    return pipe, (per, cpu), walls, cpus, full, {"period": span, "load": (load0 + load1) / 2,
                                                 "cpu": float(np.median([cpus[i] for i in full[1:]]))}


def _schedstat():
    """(wall ns, this thread's CPU ns, its run-queue wait ns): ``/proc/thread-self/schedstat``'s
    second field is the time the thread was runnable but waited for a core (Linux)."""
    with open("/proc/thread-self/schedstat") as fh:
        wait = int(fh.read().split()[1])
    return time.perf_counter_ns(), time.thread_time_ns(), wait


def _lanes_run(seq, frames):
    """One two-thread run with the frames in memory in which every stage (and the load) is timed
    by the thread that runs it three ways: its wall time, its CPU time, and the time it waited
    for a core (run queue). The rest of its wall time it was blocked; the stages do no I/O here
    (frames in memory), so that is the time it waited for the GIL held by the other lane (or the
    main thread). Medians per stage over the frames where every stage runs; the probe's own
    cost (two reads of a /proc file per stage) makes this run's wall clock no measurement."""
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline

    pipe = Pipeline(seq, envelope_for("A320"), threads=2, metrics=False)
    pipe.warm_up()
    cache = {i: pipe._load(i) for i in range(frames)}
    rec: dict = {}

    def timed(name, fn):
        def run(*a):
            t0, c0, q0 = _schedstat()
            out = fn(*a)
            t1, c1, q1 = _schedstat()
            idx = a[0] if name == "load" else a[0]["index"]
            rec.setdefault(name, {})[idx] = ((t1 - t0) / 1e6, (c1 - c0) / 1e6, (q1 - q0) / 1e6)
            return out
        return run

    pipe.stages = [(info, timed(info.name, fn)) for info, fn in pipe.stages]
    pipe._load = timed("load", cache.__getitem__)
    full = [r.index for r in pipe.run_frames(range(frames)) if r.core_flags.get("ipm", {}).get("primed")]
    pipe.close()
    out = {}
    for name in ["load"] + [info.name for info, _ in pipe.stages]:
        by_frame = rec.get(name, {})
        a = np.array([by_frame[i] for i in full if i in by_frame])
        if len(a):
            wall, cpu, rq = (float(np.median(a[:, k])) for k in range(3))
            out[name] = {"cpu": cpu, "rq": rq, "gil": float(np.median(a[:, 0] - a[:, 1] - a[:, 2])),
                         "gil_mean": float(np.mean(a[:, 0] - a[:, 1] - a[:, 2]))}
    return out


def _lanes_lines(lanes, one_thread_cpu):
    if not lanes:
        return ["(No per-thread scheduler statistics on this system: the lanes' waits are not measured.)", ""]
    rows = []
    for name, v in lanes.items():
        c1 = one_thread_cpu.get(name)
        rows.append(f"| {name} | " + ("—" if c1 is None else f"{c1:.2f}") + f" | {v['cpu']:.2f} | {v['rq']:.2f} | "
                    f"{v['gil']:.2f} | {v['gil_mean']:.2f} |")
    tot = {k: sum(v[k] for v in lanes.values()) for k in ("cpu", "rq", "gil", "gil_mean")}
    return ["Where the two lanes wait (one more two-thread run, frames in memory; each stage timed by "
            "the thread that runs it: CPU time, the time it was runnable but waited for a core — "
            "`/proc/thread-self/schedstat` — and the rest of its wall time, in which it was blocked: "
            "the stages do no I/O here, so that is waiting for the GIL; medians over the frames where "
            "every stage runs, and the mean of the GIL wait):", "",
            "| stage | CPU, one thread (ms) | CPU, two threads (ms) | waiting for a core (ms) | "
            "waiting for the GIL (ms, median) | (mean) |", "|---|---:|---:|---:|---:|---:|", *rows,
            f"| all stages | {sum(one_thread_cpu.get(k, 0.0) for k in lanes):.1f} | {tot['cpu']:.1f} | "
            f"{tot['rq']:.1f} | {tot['gil']:.1f} | {tot['gil_mean']:.1f} |", ""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "run.md")
    ap.add_argument("--seq", type=Path, help="run on this full-size sequence folder (rendered by an earlier run of "
                    "this script's generate_sequence call) instead of rendering one; the renderer is then not timed")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each pipeline configuration (medians over all)")
    ap.add_argument("--in-flight", type=int, default=None,
                    help="frames in flight of the two-thread scheduler (default: Pipeline.IN_FLIGHT)")
    ap.add_argument("--switch-interval", type=float, default=None,
                    help="the GIL switch interval in ms of the two-thread runs (default: Pipeline.SWITCH_INTERVAL; "
                         "0 or less: Python's own, 5 ms): how long a thread that wants the GIL waits before the "
                         "holder must let it go")
    args = ap.parse_args(argv)
    if args.frames < 8:
        ap.error("--frames must be >= 8 (IPM runs from frame 6 on: CLAHE's table, then frame n - 4)")
    cv2.setNumThreads(1)
    from tarmac.sart.pipeline import Pipeline as _Pipe

    if args.in_flight is not None:
        if args.in_flight < 1:
            ap.error("--in-flight must be >= 1")
        _Pipe.IN_FLIGHT = args.in_flight
    if args.switch_interval is not None:
        # the two-thread runs' interval (the scheduler sets it while it runs; the one-thread
        # runs do not switch threads)
        _Pipe.SWITCH_INTERVAL = args.switch_interval / 1e3 if args.switch_interval > 0 else None
    from tarmac.geometry.registration import pad_to, table_source_points
    from tarmac.scene.generate import generate_sequence
    from tarmac.scene.sequence import load_sequence

    with tempfile.TemporaryDirectory() as tmp:
        render_fps = None
        if args.seq is None:
            t0 = time.perf_counter()
            generate_sequence(Path(tmp) / "s", preset="night-fog", frames=args.frames, start=16.5, progress=False)
            render_fps = args.frames / (time.perf_counter() - t0)
            seq = load_sequence(Path(tmp) / "s")
        else:
            seq = load_sequence(args.seq)
            args.frames = min(args.frames, len(seq))
        per, cpu, walls1, cpus1, full, walls2, cpus2, full2 = {}, {}, [], [], [], [], [], []
        #: the wall clock of each configuration's runs: the steady period, the load around it
        clock = {"one thread, files": [], "two threads, files": [], "two threads, frames in memory": []}
        for rep in range(args.repeats):  # alternate the configurations (the load drifts)
            pipe, (p1, c1), w1, u1, f1, m1 = _run(seq, 1, args.frames)
            for d, src in ((per, p1), (cpu, c1)):
                for k, v in src.items():
                    d.setdefault(k, []).extend(v)
            walls1 += [w1[i] for i in f1]
            cpus1 += [u1[i] for i in f1]
            full = f1
            clock["one thread, files"].append(m1)
            _, _, w2, u2, f2, m2 = _run(seq, 2, args.frames)
            walls2 += [w2[i] for i in f2]
            cpus2 += [u2[i] for i in f2]
            full2 = f2
            clock["two threads, files"].append(m2)
            clock["two threads, frames in memory"].append(_run(seq, 2, args.frames, in_memory=True)[-1])
        lanes = _lanes_run(seq, args.frames) if os.path.exists("/proc/thread-self/schedstat") else None
        model = {k: float(np.median(v)) for k, v in per.items() if k != "frame"}
        model_cpu = {k: float(np.median(v)) for k, v in cpu.items()}
        load_cpu = model_cpu.pop("load", 0.0)  # PNG decoding of the sequence's files: no stage
        seq_frame = float(np.median(walls1))
        two_frame = float(np.median(walls2))
        cpu1 = float(np.median(cpus1))
        cpu2 = float(np.median(cpus2))

        # the OpenCV chain on the same inputs and geometry
        k = full[-1]
        ir16, bgr, bgr_prev = seq.ir(k), seq.vis(k), seq.vis(k - 4)
        reg = pipe.reg
        sx, sy, valid = table_source_points(reg.ir_table)
        ir_maps = cv2.convertMaps(np.where(valid, sx, -1).astype(np.float32),
                                  np.where(valid, sy, -1).astype(np.float32), cv2.CV_16SC2)
        vx, vy, vvalid = table_source_points(reg.vis_table)
        vis_maps = cv2.convertMaps(np.where(vvalid, vx, -1).astype(np.float32),
                                   np.where(vvalid, vy, -1).astype(np.float32), cv2.CV_16SC2)
        clahe = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(4, 3))

        def ir_8bit():
            lo, hi = np.percentile(ir16[::4, ::4], (1, 99))
            a = 255.0 / max(hi - lo, 1)
            return clahe.apply(cv2.convertScaleAbs(ir16, alpha=a, beta=-lo * a))

        ir8 = ir_8bit()
        irp = pad_to(ir8, reg.out_size)
        rgb = pad_to(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), reg.out_size)
        ir_reg = cv2.remap(irp, *ir_maps, cv2.INTER_LINEAR)
        vis_u = cv2.remap(rgb, *vis_maps, cv2.INTER_LINEAR)
        fused = cv_max(ir_reg, vis_u)
        grey = cv2.cvtColor(vis_u, cv2.COLOR_RGB2GRAY)
        bev = cv2.cvtColor(cv2.warpPerspective(fused, pipe.bev_h, pipe.bev.size), cv2.COLOR_RGB2GRAY)
        prev = cv2.cvtColor(cv2.warpPerspective(cv_max(ir_reg, cv2.remap(pad_to(cv2.cvtColor(
            bgr_prev, cv2.COLOR_BGR2RGB), reg.out_size), *vis_maps, cv2.INTER_LINEAR)), pipe.bev_h, pipe.bev.size),
            cv2.COLOR_RGB2GRAY)
        Hm = np.eye(3)
        Hm[1, 2] = 8.0

        def sobel():
            g = cv2.cvtColor(fused, cv2.COLOR_RGB2GRAY)
            return cv2.threshold(cv2.add(cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 1, 0)),
                                         cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 0, 1))), 95, 255,
                                 cv2.THRESH_BINARY)[1]

        def ipm():
            b = cv2.warpPerspective(prev, Hm, pipe.bev.size)
            m = cv2.threshold(cv2.absdiff(bev, b), 15, 255, cv2.THRESH_BINARY)[1]
            m = cv2.dilate(cv2.erode(m, np.ones((3, 3), np.uint8)), np.ones((5, 5), np.uint8))
            return cv2.connectedComponentsWithStats(m, connectivity=8)

        def cpu_ms(fn, n=10):
            out = []
            for _ in range(n):
                c = time.thread_time()
                fn()
                out.append((time.thread_time() - c) * 1e3)
            return float(np.median(out))

        peers = {
            "ir_8bit": median_ms(ir_8bit, 10),
            "remap_ir": median_ms(lambda: cv2.remap(irp, *ir_maps, cv2.INTER_LINEAR), 10),
            "remap_vis": median_ms(lambda: cv2.remap(rgb, *vis_maps, cv2.INTER_LINEAR), 10),
            "fusion": median_ms(lambda: cv_max(ir_reg, vis_u), 10),
            "harris": median_ms(lambda: cv2.cornerHarris(grey, 3, 3, 0.04), 10),
            "sobel": median_ms(sobel, 10),
            "birdseye": median_ms(lambda: cv2.warpPerspective(fused, pipe.bev_h, pipe.bev.size), 10),
            "ipm": median_ms(ipm, 10),
        }
        peer_fns = {"ir_8bit": ir_8bit, "remap_ir": lambda: cv2.remap(irp, *ir_maps, cv2.INTER_LINEAR),
                    "remap_vis": lambda: cv2.remap(rgb, *vis_maps, cv2.INTER_LINEAR),
                    "fusion": lambda: cv_max(ir_reg, vis_u), "harris": lambda: cv2.cornerHarris(grey, 3, 3, 0.04),
                    "sobel": sobel, "birdseye": lambda: cv2.warpPerspective(fused, pipe.bev_h, pipe.bev.size),
                    "ipm": ipm}
        peers_cpu = {k: cpu_ms(fn) for k, fn in peer_fns.items()}
    from tarmac.sart.pipeline import Pipeline as _P

    sim_link = simulated_period(pipe, model_cpu)
    sim_files = simulated_period(pipe, {**model_cpu, "load": load_cpu})
    rows = []
    for k, v in model.items():
        p, c, pc = peers.get(k), model_cpu.get(k), peers_cpu.get(k)
        rows.append(f"| {k} | {v:.2f} | " + ("—" if c is None else f"{c:.2f}") + " | "
                    + ("— (same host code)" if p is None else f"{p:.2f} | {pc:.2f}")
                    + ("" if p is not None else " | ") + " | " + ("" if not pc or not c else f"{c / pc:.2f}") + " |")
    core = [k for k in peers if k in model]
    core_model = sum(model_cpu[k] for k in core)
    core_cv = sum(peers_cpu[k] for k in core)
    stage_sum = sum(model.values())
    stage_cpu = sum(model_cpu.values())
    w, h = reg.out_size
    lines = ["# `tarmac run` frame at full size, stage by stage (bench/bench_run.py)", "", machine_line(), "",
             f"IR 1024x768 + visible 960x720 (night-fog, rendered), common view {w}x{h}; {args.frames} frames, "
             f"medians over the {len(full)} frames where every stage runs (frames {full[0]}..{full[-1]}) "
             f"of {args.repeats} run(s) of each configuration; "
             "model backend, no truth stages; OpenCV one thread; "
             "GIL switch interval of the two-thread runs "
             + (f"Python's, {sys.getswitchinterval() * 1e3:g} ms" if _P.SWITCH_INTERVAL is None
                else f"{_P.SWITCH_INTERVAL * 1e3:g} ms") + ".", "",
             "The machine was shared (load average in the header's run far above its 2 cores): wall times "
             "measure the share this process got, CPU times (`time.thread_time` of the thread that ran the "
             "stage) the work. The ratio column compares CPU times.", "",
             "| stage | model wall (ms) | model CPU (ms) | OpenCV wall (ms) | OpenCV CPU (ms) | model / OpenCV (CPU) |",
             "|---|---:|---:|---:|---:|---:|", *rows,
             f"| sum of the stages | {stage_sum:.1f} | {stage_cpu:.1f} | | | |",
             f"| cores only ({', '.join(core)}), CPU | | {core_model:.1f} ({1e3 / core_model:.1f} frames/s) | | "
             f"{core_cv:.1f} ({1e3 / core_cv:.1f} frames/s) | {core_model / core_cv:.2f} |", "",
             "| whole frame | wall (ms) | frames/s | CPU time of the process (ms) |", "|---|---:|---:|---:|",
             f"| in order, one thread | {seq_frame:.1f} | {1e3 / seq_frame:.2f} | {cpu1:.1f} |",
             f"| two threads, scheduler, {_P.IN_FLIGHT} frames in flight | {two_frame:.1f} | {1e3 / two_frame:.2f} "
             f"| {cpu2:.1f} |", "",
             "Measured on the wall clock (the real runs: from the first to the last result of the frames "
             "where every stage runs, per frame; each run's load average, the mean of the 1-minute figure "
             "before and after it; the process's CPU time per frame):", "",
             "| run | wall period (ms) | frames/s | load average (2 cores) | process CPU per frame (ms) |",
             "|---|---:|---:|---:|---:|",
             *[f"| {name}, run {n + 1} | {m['period']:.1f} | {1e3 / m['period']:.1f} | {m['load']:.1f} | {m['cpu']:.1f} |"
               for name, ms in clock.items() for n, m in enumerate(ms)], "",
             f"Reading the files (PNG decoding, a task of the scheduler; a camera link has none): "
             f"{load_cpu:.1f} ms CPU per frame.", "",
             "The scheduler on two idle cores (event simulation of its rule with the CPU times above, "
             "`simulated_period`; no GIL, no shared memory bandwidth: a bound):", "",
             "| input | frame period (ms) | frames/s |", "|---|---:|---:|",
             f"| frames in memory (camera link) | {sim_link:.1f} | {1e3 / sim_link:.1f} |",
             f"| frames read from the PNG files | {sim_files:.1f} | {1e3 / sim_files:.1f} |", "",
             *_lanes_lines(lanes, model_cpu),
             ("Renderer: not timed in this run (--seq)." if render_fps is None else
              f"Renderer (both cameras, full size, with truth): {render_fps:.2f} frames/s for this "
              f"{args.frames}-frame sequence, its one-off set-up included (camera rays and sky caches, "
              "flat-field frames, starting the workers and loading their Numba kernels: several seconds); "
              "the per-frame rate of a long sequence is `bench_scene.py`'s."), "",
             "## What stands in the way of 30 frames/s (33.3 ms per frame)", ""]
    ranked = sorted(model_cpu.items(), key=lambda kv: -kv[1])
    lines += ["Stages by CPU time: " + ", ".join(f"{k} {v:.1f} ms" for k, v in ranked[:8]) + ".", ""]

    lines += [f"* The work: {stage_cpu:.0f} ms of CPU per frame for the stages ({1e3 / stage_cpu:.1f} frames/s on "
              f"one idle core), of which the cores' models {core_model:.0f} ms (their OpenCV peers "
              f"{core_cv:.0f} ms), the SLAM filter {model_cpu.get('slam', 0):.0f} ms (Python / NumPy EKF, "
              f"30 landmarks) and the display {model_cpu.get('hmi', 0):.0f} ms; reading the PNG files "
              f"{load_cpu:.0f} ms more.",
              f"* Two cores: the scheduler keeps both busy (frame n + 1's front end beside frame n's back "
              f"end), so its period on two idle cores is about half the work: {sim_link:.1f} ms "
              f"({1e3 / sim_link:.1f} frames/s) with the frames in memory, as from a camera link, "
              f"{sim_files:.1f} ms ({1e3 / sim_files:.1f} frames/s) with the PNG decoding of a stored "
              "sequence. The simulation ignores the GIL (the filter's and the display's Python hold it, "
              "the Numba kernels, libdeflate and OpenCV release it) and the memory bandwidth the cores "
              "share. The real runs' wall clock is the table above: "
              + "; ".join(f"{name} {float(np.median([m['period'] for m in ms])):.1f} ms "
                          f"({1e3 / float(np.median([m['period'] for m in ms])):.1f} frames/s) at load "
                          f"{float(np.median([m['load'] for m in ms])):.1f}" for name, ms in clock.items())
              + " — on a machine whose load is above its two cores that is the share of the cores this "
              "process got, not the period on two idle cores.",
              f"* 30 frames/s on two cores needs the work under 66.7 ms per frame (with the files: "
              f"{66.7 - load_cpu:.0f} ms of stages). The largest remaining items: the bird's-eye warp "
              f"{model_cpu.get('birdseye', 0):.1f} ms "
              f"({model_cpu.get('birdseye', 0) / peers_cpu['birdseye']:.0f}x `warpPerspective`: the warp model "
              "generates every word of the 1024x768 streamed frame for the reach flags) and the IPM's "
              f"{model_cpu.get('ipm', 0):.1f} ms (a second warp-model pass), the visible remap "
              f"{model_cpu.get('remap_vis', 0):.1f} ms, the filter, Harris + BRIEF "
              f"{model_cpu.get('harris', 0):.1f} ms ({model_cpu['harris'] / peers_cpu['harris']:.1f}x "
              "`cornerHarris`, which computes no tile maxima nor descriptors), CLAHE "
              f"{model_cpu.get('ir_8bit', 0):.1f} ms, the display, fusion {model_cpu.get('fusion', 0):.1f} ms "
              f"({model_cpu.get('fusion', 0) / peers_cpu['fusion']:.1f}x its OpenCV peer).",
              "* On the FPGA every core streams at 1 pixel/clock: 1024x768 at the ECP5 Fmax of remap "
              "(>= 150 MHz, `syn/`) is about 5.2 ms per frame, the cores running concurrently; the host keeps "
              "SLAM and the display.", ""]
    lines += [f"Load average at the end of the run: {os.getloadavg()[0]:.1f} (2 cores).", ""]
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""CPU time per full-size frame of the sequence generator's worker loop, this tree against another.

    python bench/scene_cpu.py --baseline-src DIR [--baseline-name NAME] [--presets clear,rain]
                              [--frames 16] [--starts 20,28] [--out bench/results/scene_cpu.md]

What one worker process of ``generate_sequence`` does per frame (``generate._frame_files`` and
the parent's ``write_encoded``): both cameras rendered one after the other (``render_views``,
``parallel=False``), the frame's files encoded (``encode_frame(parallel=False)``) and written.
For each (preset, start) two child processes are started, one per source tree; each builds the
airport, renders a warm-up frame (Numba kernels loaded, caches built) and then renders the
frames ``1 .. --frames`` of the route from ``--start`` s (30 Hz, seed 0) one at a time when the
parent asks, returning the frame's CPU time (``time.process_time``). The parent asks the two
trees in turn, frame by frame (which one goes first alternates), so every pair of figures is
measured within a second or so, under the same load of the shared machine; the table gives the
median CPU per frame of each tree and the median (and quartiles) of the per-frame ratio, the
figure to read: absolute times move with the load. ``--starts 20,28``: 20 s is on the first
straight (the camera rotation stays the same from frame to frame), 28 s in the turn (it changes
every frame).

``DIR`` is a source tree of the other version (``git archive <commit> | tar -x -C DIR``); its
``src`` goes first on the child's ``PYTHONPATH`` (each child reports where it imported
``tarmac`` from, and the run stops if that is not the tree asked for).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from machine import machine_line, write_result  # bench/machine.py: scripts run from bench/

HERE = Path(__file__).resolve().parent


def serve(preset: str, start: float, frames: int) -> None:
    """Child: render frame i (read from stdin) and print its CPU time, until stdin closes."""
    import shutil
    import tempfile

    import tarmac.scene.generate as gen
    from tarmac.scene.sequence import SequenceWriter
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    cams = gen.scene_cameras(1.0)
    airport = build_airport(0)
    weather = get_weather(preset)
    traj = taxi_trajectory(frames + 1, seed=0, t0=start)
    tmp = Path(tempfile.mkdtemp(prefix="scene_cpu_"))
    try:
        w = SequenceWriter(tmp / "s", {n: c.calib for n, c in cams.items()},
                           {n: c.T_vehicle_camera for n, c in cams.items()})

        def frame(i):
            c = time.process_time()
            images, truth = gen.render_views(airport, cams, weather, traj.poses[i], frame=i, seed=0, parallel=False)
            w.write_encoded(w.encode_frame(i, images, truth, parallel=False))
            return time.process_time() - c

        frame(0)
        print(json.dumps(dict(src=str(Path(gen.__file__).resolve().parents[3]))), flush=True)
        for line in sys.stdin:
            print(json.dumps(dict(cpu=frame(int(line)))), flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


class Child:
    def __init__(self, src: Path | None, preset: str, start: float, frames: int):
        env = dict(os.environ)
        if src is not None:
            env["PYTHONPATH"] = os.pathsep.join([str(src / "src"), env.get("PYTHONPATH", "")])
        self.p = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--serve", preset, "--start",
                                   str(start), "--frames", str(frames)], env=env, cwd=HERE, text=True,
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.src = Path(json.loads(self.p.stdout.readline())["src"])

    def frame(self, i: int) -> float:
        self.p.stdin.write(f"{i}\n")
        self.p.stdin.flush()
        return float(json.loads(self.p.stdout.readline())["cpu"])

    def close(self):
        self.p.stdin.close()
        self.p.wait()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-src", type=Path, default=None)
    ap.add_argument("--baseline-name", default="baseline")
    ap.add_argument("--presets", default="clear,rain")
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument("--starts", default="20,28")
    ap.add_argument("--start", type=float, default=20.0, help=argparse.SUPPRESS)
    ap.add_argument("--serve", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "scene_cpu.md")
    args = ap.parse_args(argv)
    if args.serve:
        serve(args.serve, args.start, args.frames)
        return 0
    if args.baseline_src is None:
        ap.error("--baseline-src is required")
    presets = [p for p in args.presets.split(",") if p]
    starts = [float(s) for s in args.starts.split(",") if s]
    rows, loads = [], []
    for p in presets:
        for s in starts:
            kids = {"this": Child(None, p, s, args.frames), "base": Child(args.baseline_src, p, s, args.frames)}
            try:
                for t, want in (("this", HERE.parent), ("base", args.baseline_src.resolve())):
                    if kids[t].src != want:
                        raise SystemExit(f"the {t} child imported tarmac from {kids[t].src}, not {want}")
                cpu = {"this": [], "base": []}
                for i in range(1, args.frames + 1):
                    for t in (("this", "base") if i % 2 else ("base", "this")):
                        cpu[t].append(kids[t].frame(i))
                loads.append(os.getloadavg()[0])
            finally:
                for k in kids.values():
                    k.close()
            ratio = np.array(cpu["this"]) / np.array(cpu["base"]) - 1
            rows.append((p, s, float(np.median(cpu["base"])), float(np.median(cpu["this"])),
                         np.percentile(ratio, [25, 50, 75])))
            print(f"{p} t={s:g}: {args.baseline_name} {rows[-1][2] * 1e3:.0f} ms, this {rows[-1][3] * 1e3:.0f} ms, "
                  f"change {100 * rows[-1][4][1]:+.0f} % (load {loads[-1]:.1f})", flush=True)
    label = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                           cwd=HERE).stdout.strip()
    lines = [
        f"# CPU per full-size frame, worker loop: this tree ({label}) against {args.baseline_name}",
        "",
        machine_line(),
        "",
        f"Command: `python bench/scene_cpu.py --baseline-src <{args.baseline_name}> --presets {args.presets} "
        f"--frames {args.frames} --starts {args.starts}`. Per frame: both cameras (LWIR 1024×768, visible "
        "960×720) rendered one after the other with truth, the frame's files encoded and written, as one worker "
        "process of `generate_sequence` does; CPU time (`time.process_time`) of each of the frames 1 .. "
        f"{args.frames} after a warm-up frame (30 Hz from the start time, seed 0), the two trees in two processes "
        "asked in turn frame by frame. *change*: the median of the per-frame ratio this / "
        f"{args.baseline_name} (its quartiles in brackets). Start 20 s: the first straight (camera rotation the "
        "same every frame); 28 s: the turn (rotation changes every frame). Two worker processes on two idle "
        "cores cost more CPU per frame than one process alone (they share the memory system), so 2 / CPU here is "
        "not the idle two-worker rate: that is `bench_scene.py`'s figure.",
        "",
        f"| preset | start s | {args.baseline_name} ms / frame | this tree ms / frame | change (quartiles) |",
        "|---|---:|---:|---:|---:|",
    ]
    for p, s, mb, mn, q in rows:
        lines.append(f"| {p} | {s:g} | {mb * 1e3:.0f} | {mn * 1e3:.0f} | **{100 * q[1]:+.0f} %** "
                     f"({100 * q[0]:+.0f} %, {100 * q[2]:+.0f} %) |")
    lines += ["", f"1-min load average at the end of each preset: {min(loads):.1f}–{max(loads):.1f} (the two "
              "cores were shared with other jobs: the CPU times of both trees are inflated alike, the ratio holds)."]
    write_result("\n".join(lines) + "\n", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

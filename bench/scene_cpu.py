"""CPU time per full-size frame of the sequence generator's worker loop, this tree against another.

    python bench/scene_cpu.py --baseline-src DIR [--baseline-name NAME] [--presets clear,rain]
                              [--frames 8] [--starts 20,28] [--rounds 3] [--out bench/results/scene_cpu.md]

What one worker process of ``generate_sequence`` does per frame (``generate._frame_files`` and
the parent's ``write_encoded``): both cameras rendered one after the other (``render_views``,
``parallel=False``), the frame's files encoded (``encode_frame(parallel=False)``) and written.
Each (tree, preset, start) is measured in a fresh child process: one warm-up frame (Numba
kernels loaded, caches built), then ``--frames`` consecutive frames of the route from
``--start`` s (30 Hz, seed 0), the median of the process's CPU time per frame
(``time.process_time``). ``--starts 20,28``: 20 s is on the first straight (the camera rotation
stays the same from frame to frame), 28 s in the turn (it changes every frame). The two trees
alternate within every round (which one goes first alternates too) and the table gives the
median over the rounds, so both meet the same load of the shared machine; the ratio is the
figure to read, the absolute times move with the load (given per round).

``DIR`` is a source tree of the other version (``git archive <commit> | tar -x -C DIR``); its
``src`` goes first on the child's ``PYTHONPATH``.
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

from machine import machine_line  # bench/machine.py: scripts run from bench/

HERE = Path(__file__).resolve().parent


def child(preset: str, start: float, frames: int) -> dict:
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
    per = []
    try:
        w = SequenceWriter(tmp / "s", {n: c.calib for n, c in cams.items()},
                           {n: c.T_vehicle_camera for n, c in cams.items()})
        for i in range(frames + 1):
            c = time.process_time()
            images, truth = gen.render_views(airport, cams, weather, traj.poses[i], frame=i, seed=0, parallel=False)
            w.write_encoded(w.encode_frame(i, images, truth, parallel=False))
            if i:
                per.append(time.process_time() - c)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dict(cpu=float(np.median(per)), src=str(Path(gen.__file__).resolve().parents[3]))


def run_child(src: Path | None, preset: str, start: float, frames: int) -> dict:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src / "src"), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", preset, "--start", str(start),
                          "--frames", str(frames)], env=env, check=True, capture_output=True, text=True, cwd=HERE)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-src", type=Path, default=None)
    ap.add_argument("--baseline-name", default="baseline")
    ap.add_argument("--presets", default="clear,rain")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--starts", default="20,28")
    ap.add_argument("--start", type=float, default=20.0, help=argparse.SUPPRESS)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "scene_cpu.md")
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.start, args.frames)))
        return 0
    if args.baseline_src is None:
        ap.error("--baseline-src is required")
    presets = [p for p in args.presets.split(",") if p]
    starts = [float(s) for s in args.starts.split(",") if s]
    trees = {"this": None, "base": args.baseline_src}
    res = {(p, s, t): [] for p in presets for s in starts for t in trees}
    loads = []
    for r in range(args.rounds):
        for p in presets:
            for s in starts:
                order = list(trees) if r % 2 == 0 else list(trees)[::-1]
                for t in order:
                    got = run_child(trees[t], p, s, args.frames)
                    want = HERE.parent if trees[t] is None else trees[t].resolve()
                    if Path(got["src"]) != want:
                        raise SystemExit(f"the {t} child imported tarmac from {got['src']}, not {want}")
                    res[(p, s, t)].append(got["cpu"])
                loads.append(os.getloadavg()[0])
                print(f"round {r + 1} {p} t={s:g}: this {res[(p, s, 'this')][-1] * 1e3:.0f} ms, "
                      f"{args.baseline_name} {res[(p, s, 'base')][-1] * 1e3:.0f} ms (load {loads[-1]:.1f})", flush=True)
    label = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                           cwd=HERE).stdout.strip()
    lines = [
        f"# CPU per full-size frame, worker loop: this tree ({label}) against {args.baseline_name}",
        "",
        machine_line(),
        "",
        f"Command: `python bench/scene_cpu.py --baseline-src <{args.baseline_name}> --presets {args.presets} "
        f"--frames {args.frames} --starts {args.starts} --rounds {args.rounds}`. Per frame: both cameras "
        "(LWIR 1024×768, visible 960×720) rendered one after the other with truth, the frame's files encoded and "
        "written, as one worker process of `generate_sequence` does; median CPU time (`time.process_time`) over "
        f"{args.frames} consecutive frames after a warm-up frame, seed 0, in a fresh process per measurement; the "
        "two trees alternate within each round; the table shows the median over the rounds (each round's "
        "figures in brackets); *change* is the median over the rounds of each round's ratio (this / "
        f"{args.baseline_name}, measured back to back), the range in brackets. Start 20 s: the first straight "
        "(camera rotation the same every frame); 28 s: the turn (rotation changes every frame). Two worker "
        "processes on two idle cores cost more CPU per frame than this one process alone (they share the "
        "memory system), so 2 / CPU here is not the idle two-worker rate: that is `bench_scene.py`'s figure.",
        "",
        f"| preset | start s | {args.baseline_name} ms / frame | this tree ms / frame | change |",
        "|---|---:|---:|---:|---:|",
    ]
    for p in presets:
        for s in starts:
            b, n = res[(p, s, "base")], res[(p, s, "this")]
            mb, mn = float(np.median(b)), float(np.median(n))
            ratio = [x / y - 1 for x, y in zip(n, b)]
            lines.append(f"| {p} | {s:g} | {mb * 1e3:.0f} ({', '.join(f'{x * 1e3:.0f}' for x in b)}) | "
                         f"{mn * 1e3:.0f} ({', '.join(f'{x * 1e3:.0f}' for x in n)}) | "
                         f"{100 * float(np.median(ratio)):+.0f} % "
                         f"({100 * min(ratio):+.0f} … {100 * max(ratio):+.0f} %) |")
    lines += ["", f"1-min load average after each pair: {min(loads):.1f}–{max(loads):.1f} (the machine's two cores "
              "were shared with other jobs: CPU times of both trees are inflated alike; compare the ratio)."]
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Where a full-size synthetic frame's time goes, stage by stage (CPU time, both cameras + truth).

    python bench/profile_scene.py [--preset clear] [--frames 4] [--out bench/results/scene_profile.md]
                                  [--label NAME]

Renders ``--frames`` frames (after one warm-up frame) of both cameras at full size the way
``bench_scene.py`` does (one camera at a time, so the stages do not overlap) and writes them
with :class:`SequenceWriter`, timing each stage by wrapping the renderer's functions where they
are called: ray casting (``cast``), ground texture fields, sun shadows, the wet-ground mirror,
the rest of shading + sensor (``shade_vis``/``shade_ir`` themselves), the rest of
``render_frame``/``render_views`` (truth masks, BGR) and the writer (encoding + files). Times
are the process's CPU time (all threads; the writer encodes on threads), exclusive of nested
stages, median per frame. The wrappers only use names that exist in every version of the
renderer since the sequence format, so the script also profiles an older source tree put first
on ``PYTHONPATH``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from machine import machine_line, write_result  # bench/machine.py: scripts run from bench/

STAGES = (
    ("cast", "ray casting: ground plane + obstacle primitives in their pixel windows, hit points"),
    ("ground_fields", "ground texture: pavement, markings (4 cm raster), three octaves of value noise"),
    ("ground_shadow", "sun shadows on the ground (clear only)"),
    ("mirror_cast", "wet-ground mirror rays (rain only)"),
    ("shade", "the rest of shading: sky, albedo, lighting, Koschmieder, lights, sensor noise, gamma / counts"),
    ("frame", "render_frame / render_views: truth masks, ids, BGR conversion"),
    ("write", "SequenceWriter.write_frame: PNG/TIFF encoding (on threads in the new writer) and atomic file writes"),
)


class Timer:
    """Exclusive CPU time per stage through a stack of wrapped calls (one thread)."""

    def __init__(self):
        self.acc = {k: 0.0 for k, _ in STAGES}
        self.stack = []

    def wrap(self, key, fn):
        def inner(*a, **kw):
            now = time.process_time()
            if self.stack:
                k, t0 = self.stack[-1]
                self.acc[k] += now - t0
            self.stack.append([key, now])
            try:
                return fn(*a, **kw)
            finally:
                end = time.process_time()
                k, t0 = self.stack.pop()
                self.acc[k] += end - t0
                if self.stack:
                    self.stack[-1][1] = end
        return inner


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="clear")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--start", type=float, default=20.0)
    ap.add_argument("--label", default=None, help="name of the renderer version (default: the git commit)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "scene_profile.md")
    args = ap.parse_args(argv)

    import tarmac.scene.generate as gen
    import tarmac.scene.render as R
    import tarmac.scene.render.shading as S
    from tarmac.scene.sequence import SequenceWriter
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    tm = Timer()
    R.cast = tm.wrap("cast", R.cast)
    S._ground_fields = tm.wrap("ground_fields", S._ground_fields)
    S.ground_shadow = tm.wrap("ground_shadow", S.ground_shadow)
    S.mirror_cast = tm.wrap("mirror_cast", S.mirror_cast)
    R.shade_vis = tm.wrap("shade", R.shade_vis)
    R.shade_ir = tm.wrap("shade", R.shade_ir)
    render_views = tm.wrap("frame", gen.render_views)
    write_frame = tm.wrap("write", SequenceWriter.write_frame)

    cams = gen.scene_cameras(1.0)
    airport = build_airport(0)
    weather = get_weather(args.preset)
    traj = taxi_trajectory(args.frames + 1, seed=0, t0=args.start)
    tmp = Path(tempfile.mkdtemp(prefix="profile_scene_"))
    per = []
    try:
        w = SequenceWriter(tmp / "s", {n: c.calib for n, c in cams.items()},
                           {n: c.T_vehicle_camera for n, c in cams.items()})
        for i in range(args.frames + 1):
            for k in tm.acc:
                tm.acc[k] = 0.0
            images, truth = {}, {}
            for name in ("ir", "vis"):
                im, tr = render_views(airport, {name: cams[name]}, weather, traj.poses[i], frame=i, seed=0)
                images.update(im)
                truth.update(tr)
            write_frame(w, i, images, truth)
            if i:
                per.append(dict(tm.acc))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = {k: float(np.median([p[k] for p in per])) for k, _ in STAGES}
    total = sum(med.values())
    label = args.label
    if label is None:
        import subprocess

        try:
            label = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                   cwd=Path(R.__file__).parent, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            label = "this tree"
    lines = [
        f"# Synthetic frame profile, {args.preset}, full size ({label})",
        "",
        machine_line(),
        "",
        f"Command: `python bench/profile_scene.py --preset {args.preset} --frames {args.frames}"
        + (f" --start {args.start:g}" if args.start != 20.0 else "") + "`; IR 1024×768 + "
        f"visible 960×720 with truth, poses from t = {args.start:g} s, median CPU time per frame over {args.frames} "
        "frames after a warm-up frame, each stage exclusive of the stages it calls.",
        "",
        "| stage | CPU ms / frame | share | what |",
        "|---|---:|---:|---|",
    ]
    for k, what in STAGES:
        lines.append(f"| {k} | {med[k] * 1e3:.1f} | {100 * med[k] / total:.0f} % | {what} |")
    lines += ["", f"Total {total * 1e3:.0f} ms of CPU per frame: {1 / total:.2f} frames/s on one idle core. "
              f"Load average at the end: {' / '.join(f'{x:.2f}' for x in os.getloadavg())}."]
    write_result("\n".join(lines) + "\n", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

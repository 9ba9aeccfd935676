"""Check that a renderer change keeps every frame and truth array bit-identical.

    python bench/scene_frames_equal.py save REF.npz [--extra]      # on the tree before the change
    python bench/scene_frames_equal.py compare REF.npz [--extra]   # on the tree after it

Renders all five weather presets at two poses of the taxi route (frames 3 and 31 of 30 Hz from
t = 20 s: t = 20.1 s and 21.03 s; seed 0), both cameras at full size through
``generate.render_views`` (the sequence generator's call), and saves every image and truth
array, or compares them with a saved set (same dtype, equal values, NaN equal to NaN); exits 1
listing the arrays that differ. Used for every speed change of the renderer (docs/scene.md,
*Speed*); the same NumPy, OpenCV and CPU are assumed on both sides. ``--extra`` adds the camera
belt's four fisheye cameras (full size) and the stereo pair (``ir``, ``vis``, ``vis_right`` at
half size, a NUC frame every 5) in clear, rain and night-fog, with the ego body's sun shadow,
at the two straight poses and two poses in the turn (t = 28.03 s and 28.07 s, where the camera
rotation changes from frame to frame).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

PRESETS = ("clear", "night", "fog", "night-fog", "rain")
EGO_BODY = (-1.0, 3.0, -0.9, 0.9, 1.6)


def render_extra(airport, out: dict) -> None:
    import tarmac.scene.generate as gen
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather

    straight = taxi_trajectory(40, seed=0, t0=20.0)
    turn = taxi_trajectory(4, seed=0, t0=28.0)
    poses = (("s3", straight.poses[3], 3), ("s31", straight.poses[31], 31), ("t1", turn.poses[1], 1),
             ("t2", turn.poses[2], 2))
    rigs = {"belt": gen.scene_cameras(1.0, gen.RIGS["belt"]),
            "stereo": gen.scene_cameras(0.5, ("ir", "vis", "vis_right"))}
    for rig, cams in rigs.items():
        for p in ("clear", "rain", "night-fog"):
            weather = get_weather(p)
            for tag, pose, i in poses:
                images, truth = gen.render_views(airport, cams, weather, pose, frame=i, seed=0,
                                                 nuc_period=5 if rig == "stereo" else 0, ego_body=EGO_BODY)
                for c in cams:
                    out[f"{rig}/{p}/{tag}/{c}/image"] = images[c]
                    for k, v in truth[c].items():
                        out[f"{rig}/{p}/{tag}/{c}/{k}"] = np.asarray(v)


def render_all(presets, extra: bool = False) -> dict:
    import tarmac.scene.generate as gen
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    cams = gen.scene_cameras(1.0)
    airport = build_airport(0)
    traj = taxi_trajectory(40, seed=0, t0=20.0)
    out = {}
    for p in presets:
        weather = get_weather(p)
        for i in (3, 31):
            images, truth = gen.render_views(airport, cams, weather, traj.poses[i], frame=i, seed=0)
            for c in cams:
                out[f"{p}/{i}/{c}/image"] = images[c]
                for k, v in truth[c].items():
                    out[f"{p}/{i}/{c}/{k}"] = np.asarray(v)
    if extra:
        render_extra(airport, out)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("save", "compare"))
    ap.add_argument("ref")
    ap.add_argument("--presets", default=",".join(PRESETS))
    ap.add_argument("--extra", action="store_true", help="also the belt rig and the stereo pair (see above)")
    args = ap.parse_args(argv)
    out = render_all([p for p in args.presets.split(",") if p], args.extra)
    if args.mode == "save":
        np.savez(args.ref, **out)
        print(f"saved {len(out)} arrays to {args.ref}")
        return 0
    ref = np.load(args.ref)
    bad = [k for k in out if k not in ref or not (out[k].dtype == ref[k].dtype
                                                  and np.array_equal(out[k], ref[k], equal_nan=True))]
    print(f"compared {len(out)} arrays: " + ("all equal" if not bad else f"{len(bad)} differ: {', '.join(bad)}"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

"""Obstacle detection by IPM on the synthetic scenes: mono vs stereo, per object, against
exact truth (``tarmac.ipm.truth``), by range, height, class and weather; failure pictures.

    .venv/bin/python bench/ipm_detection.py [--scenes DIR] [--frames 60] [--every 2]

Renders (once, into ``--scenes``, default ``build/ipm_scenes``) the route from 3 s in, 60
frames at 30 Hz, stereo (0.3 m baseline), visible 480x360 (``--scale 0.5``), seed 0, for
clear, night, fog and rain; runs ``tarmac ipm``'s pipeline with its defaults in both modes,
plus mono with an ego-motion error and with the dead-reckoned odometry; writes
``bench/results/ipm_detection.md`` and pictures into ``docs/cores/img/``.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from machine import machine_line  # noqa: E402

from tarmac.ipm.pipeline import Ipm, IpmSettings  # noqa: E402
from tarmac.ipm.render import overlay  # noqa: E402
from tarmac.ipm.truth import GridTruth, summary  # noqa: E402
from tarmac.scene.generate import generate_sequence  # noqa: E402
from tarmac.scene.sequence import load_sequence  # noqa: E402

PRESETS = ("clear", "night", "fog", "rain")
#: scene name -> (preset, start s, frames, cameras): the four weathers 3 s into the route (the
#: tug, a person and cones ahead), and clear 17 s in (8 m/s, x 109-119 m: a person, a cone, the
#: parked aircraft's wing overhanging the taxiway 3.3 m up, signs)
SCENES = {p: (p, 3.0, None, ("ir", "vis", "vis_right")) for p in PRESETS}
SCENES["clear_17s"] = ("clear", 17.0, 40, ("vis", "vis_right"))
RANGE_BINS = ((0, 10), (10, 20), (20, 30), (30, 1e9))
HEIGHT_BINS = ((0, 1.0), (1.0, 2.0), (2.0, 1e9))
IMG = ROOT / "docs" / "cores" / "img"


def scene(root: Path, name: str, frames: int) -> Path:
    preset, start, n, cams = SCENES[name]
    p = root / name
    if not (p / "meta.yaml").is_file():
        generate_sequence(p, preset=preset, frames=n or frames, seed=0, scale=0.5, start=start, progress=True,
                          cameras=cams, baseline=0.3, force=True)
    return p


def run(seq, settings: IpmSettings, every: int):
    ipm = Ipm(seq, settings)
    gt = GridTruth(ipm)
    frames, objs, dets = [], [], {}
    for i in list(ipm.frames())[::every]:
        d = ipm.detect(i)
        f, o = gt.score(d)
        frames.append(f)
        objs += o
        dets[i] = (d, f, o)
    return ipm, gt, frames, objs, dets


def rate(objs, pred) -> str:
    sel = [o for o in objs if o.scored and pred(o)]
    if not sel:
        return "—"
    det = sum(o.detected for o in sel)
    iou = np.mean([o.iou for o in sel if o.detected]) if det else 0.0
    return f"{100 * det / len(sel):.0f} % ({det}/{len(sel)}), IoU {iou:.2f}"


def picture(path: Path, items, scale: int = 2) -> None:
    tiles = []
    for title, d, region in items:
        o = cv2.cvtColor(overlay(d, region), cv2.COLOR_RGB2BGR)
        o = cv2.resize(o, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        cv2.putText(o, title, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 0), 1, cv2.LINE_AA)
        tiles.append(o)
    cv2.imwrite(str(path), np.hstack(tiles))


def motion_picture(runs, probe_runs, pics) -> None:
    """Clear, mono: the frame where a 0.5 degree yaw error adds most false alarms."""
    ipm, gt, fr, ob, dets = probe_runs["mono, motion +0.5°"]
    ipm0, gt0, _, _, dets0 = runs[("clear", "mono")]
    i = max((k for k in dets if k in dets0), key=lambda k: dets[k][1].false_alarms - dets0[k][1].false_alarms)
    picture(IMG / "ipm_mono_motion_error.png", [("true motion", dets0[i][0], gt0.region(i)),
                                                ("yaw +0.5 deg", dets[i][0], gt.region(i))])
    pics.append(f"* `docs/cores/img/ipm_mono_motion_error.png`: clear, mono, frame {i}, true motion vs a yaw 0.5° "
                f"off: the far ground, markings and lights stop cancelling ({dets0[i][1].false_alarms} → "
                f"{dets[i][1].false_alarms} false alarms; the objects 'detected' then are partly hit by them).")


def reflection_picture(runs, pics) -> None:
    """Rain, per mode: the frame with most false alarms, its camera view beside its grid, and
    the grid of the same frame in clear weather when that scene ran (same route, same poses)."""
    for mode in ("stereo", "mono"):
        if ("rain", mode) not in runs:
            continue
        ipm, gt, fr, ob, dets = runs[("rain", mode)]
        i = max(dets, key=lambda k: dets[k][1].false_alarms)
        cam = ipm.seq.image("vis", i).copy()
        cv2.putText(cam, f"rain, camera, frame {i}", (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (255, 255, 0), 1, cv2.LINE_AA)
        tiles = [cam]
        items = [(f"rain, {mode}: {dets[i][1].false_alarms} false alarms", dets[i][0], gt.region(i))]
        clear = runs.get(("clear", mode))
        if clear and i in clear[4]:
            items.append((f"clear, same frame: {clear[4][i][1].false_alarms}", clear[4][i][0],
                          clear[1].region(i)))
        for title, d, region in items:
            g = cv2.cvtColor(overlay(d, region), cv2.COLOR_RGB2BGR)
            g = cv2.resize(g, (int(g.shape[1] * cam.shape[0] / g.shape[0]), cam.shape[0]),
                           interpolation=cv2.INTER_NEAREST)
            cv2.putText(g, title, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 0), 1, cv2.LINE_AA)
            tiles.append(g)
        name = f"ipm_{mode}_rain_reflections.png"
        cv2.imwrite(str(IMG / name), np.hstack(tiles))
        pics.append(f"* `docs/cores/img/{name}`: rain, {mode}, frame {i} (the most false alarms of the run): "
                    "the wet pavement mirrors the lights and the obstacles; a mirror image lies below the "
                    "ground, so it moves between views (stereo) or frames (mono) like an object and does "
                    f"not cancel: {dets[i][1].false_alarms} false alarm(s)"
                    + (f" against {clear[4][i][1].false_alarms} on the same frame in clear weather."
                       if clear and i in clear[4] else "."))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", type=Path, default=ROOT / "build" / "ipm_scenes")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--every", type=int, default=2, help="score every k-th frame (default 2)")
    ap.add_argument("--presets", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "ipm_detection.md")
    args = ap.parse_args(argv)
    IMG.mkdir(parents=True, exist_ok=True)

    runs = {}
    for preset in args.presets:
        seq = load_sequence(scene(args.scenes, preset, args.frames))
        for mode in ("mono", "stereo"):
            runs[(preset, mode)] = run(seq, IpmSettings(mode=mode), args.every)
            print(preset, mode, summary(runs[(preset, mode)][2], runs[(preset, mode)][3]), flush=True)
    probes = {
        "mono, odometry motion": IpmSettings(mode="mono", motion="odometry"),
        "mono, motion +0.2 m": IpmSettings(mode="mono", motion_error=(0.2, 0.0, 0.0)),
        "mono, motion +0.5°": IpmSettings(mode="mono", motion_error=(0.0, 0.0, 0.5)),
    }
    probe_runs = {}
    if "clear" in args.presets:
        clear = load_sequence(args.scenes / "clear")
        probe_runs = {k: run(clear, s, args.every) for k, s in probes.items()}

    L = ["# IPM obstacle detection on the synthetic scenes (mono vs stereo)", "",
         machine_line(), "",
         "Reproduce: `.venv/bin/python bench/ipm_detection.py` (renders the scenes once into "
         "`build/ipm_scenes`: 60 frames from 3 s into the route per weather, 40 frames of clear from "
         "17 s, visible 480x360 + right camera 0.3 m away, seed 0). Pipeline = `tarmac ipm` defaults: grid 4–30 m ahead, ±8 m, 0.1 m/px; "
         f"threshold 16, erosion 3x3, dilation 5x5, blobs ≥ 12 px; mono against the frame 4 before "
         f"(133 ms), true ego motion. Every {args.every}nd frame scored.", "",
         "Scoring (`tarmac.ipm.truth`): an object's *region* is where its pixels land on the ground "
         "grid (its IPM shadow; mono: now ∪ 4 frames ago, stereo: left ∪ right); it counts when the "
         "region has ≥ 10 valid grid px, and is *detected* when the mask covers ≥ 20 px or 10 % of "
         "it. A blob less than 10 % inside every region (widened 2 px) is a false alarm. IoU: "
         "region vs the blobs touching it (per object), mask vs all regions (per frame).", "",
         "## Per scene", "",
         "| scene | mode | objects detected | false alarms / frame | false-alarm pixel rate | mean frame IoU |",
         "|---|---|---|---|---|---|"]
    for (preset, mode), (_, _, fr, ob, _) in runs.items():
        s = summary(fr, ob)
        L.append(f"| {preset} | {mode} | {100 * s['detection_rate']:.0f} % ({s['detected']}/{s['objects']}) | "
                 f"{s['false_alarms_per_frame']:.2f} | {100 * s['fp_pixel_rate']:.2f} % | {s['mean_iou']:.3f} |")
    L += ["", f"## By range and height ({', '.join(args.presets)})", "",
          "| | mono | stereo |", "|---|---|---|"]
    allo = {m: [o for (p, mm), r in runs.items() if mm == m for o in r[3]] for m in ("mono", "stereo")}
    for lo, hi in RANGE_BINS:
        lab = f"range {lo}–{hi:g} m" if hi < 1e8 else f"range ≥ {lo} m"
        L.append(f"| {lab} | " + " | ".join(rate(allo[m], lambda o: lo <= o.range_m < hi) for m in allo) + " |")
    for lo, hi in HEIGHT_BINS:
        lab = f"height {lo:g}–{hi:g} m" if hi < 1e8 else f"height ≥ {lo:g} m"
        L.append(f"| {lab} | " + " | ".join(rate(allo[m], lambda o: lo <= o.height_m < hi) for m in allo) + " |")
    L.append("| no ground contact (lowest visible point > 0.2 m) | " + " | ".join(
        rate(allo[m], lambda o: o.bottom_m > 0.2) for m in allo) + " |")
    L += ["", f"## By class ({', '.join(args.presets)})", "", "| class | mono | stereo |", "|---|---|---|"]
    for cls in sorted({o.cls for m in allo for o in allo[m]}):
        L.append(f"| {cls} | " + " | ".join(rate(allo[m], lambda o: o.cls == cls) for m in allo) + " |")
    un = [o for m in allo for o in allo[m] if not o.scored]
    if un:
        L += ["", "## Objects standing on the grid that cast no region on it (not scored above)", "",
              "| class | frames × modes | height (m) | lowest visible point (m) |", "|---|---|---|---|"]
        for cls in sorted({o.cls for o in un}):
            sel = [o for o in un if o.cls == cls]
            L.append(f"| {cls} | {len(sel)} | {min(o.height_m for o in sel):.1f}–{max(o.height_m for o in sel):.1f} | "
                     f"{min(o.bottom_m for o in sel):.1f}–{max(o.bottom_m for o in sel):.1f} |")
    L += ["", "## Ego-motion probes (clear, mono)", "",
          "| run | objects detected | false alarms / frame | false-alarm pixel rate |", "|---|---|---|---|"]
    s0 = summary(runs[("clear", "mono")][2], runs[("clear", "mono")][3]) if probe_runs else None
    if s0:
        L.append(f"| mono, true motion | {100 * s0['detection_rate']:.0f} % | {s0['false_alarms_per_frame']:.2f} | "
                 f"{100 * s0['fp_pixel_rate']:.2f} % |")
    for k, (_, _, fr, ob, _) in probe_runs.items():
        s = summary(fr, ob)
        L.append(f"| {k} | {100 * s['detection_rate']:.0f} % | {s['false_alarms_per_frame']:.2f} | "
                 f"{100 * s['fp_pixel_rate']:.2f} % |")

    # ---- pictures: the frame with most misses, most false alarms, and the motion probe
    pics = []
    for mode in ("mono", "stereo") if probe_runs else ():
        ipm, gt, fr, ob, dets = runs[("clear", mode)]
        miss = max(dets, key=lambda i: sum(not o.detected for o in dets[i][2]))
        fa = max(dets, key=lambda i: dets[i][1].false_alarms)
        for tag, i in (("misses", miss), ("false_alarms", fa)):
            d, f, o = dets[i]
            missed = ", ".join(f"{x.cls} {x.range_m:.0f} m" for x in o if not x.detected) or "none"
            name = f"ipm_{mode}_{tag}.png"
            picture(IMG / name, [(f"{mode} frame {i}", d, gt.region(i))])
            pics.append(f"* `docs/cores/img/{name}`: clear, {mode}, frame {i}: missed {missed}; "
                        f"{f.false_alarms} false alarm(s).")
    if probe_runs:
        motion_picture(runs, probe_runs, pics)
    reflection_picture(runs, pics)
    if ("clear_17s", "stereo") in runs:
        ipm, gt, fr, ob, dets = runs[("clear_17s", "stereo")]
        cands = [k for k in dets if any(not o.scored and o.cls == "wing" for o in dets[k][2])]
        if cands:
            i = cands[len(cands) // 2]
            cam = ipm.seq.image("vis", i).copy()
            oid = [o.id for o in dets[i][2] if not o.scored and o.cls == "wing"][0]
            wing = (ipm.seq.truth(i, "vis").object_id == oid).astype(np.uint8)
            cnt, _ = cv2.findContours(wing, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            cv2.drawContours(cam, cnt, -1, (0, 255, 255), 1)
            g = cv2.cvtColor(overlay(dets[i][0], gt.region(i)), cv2.COLOR_RGB2BGR)
            g = cv2.resize(g, (int(g.shape[1] * cam.shape[0] / g.shape[0]), cam.shape[0]), interpolation=cv2.INTER_NEAREST)
            cv2.imwrite(str(IMG / "ipm_wing_no_shadow.png"), np.hstack([cam, g]))
            pics.append(f"* `docs/cores/img/ipm_wing_no_shadow.png`: clear 17 s in, stereo, frame {i}: the parked "
                        "aircraft's wing (outlined yellow in the left camera), 3.3 m up, above the 1.6 m camera: none "
                        "of its rays meets the ground, so the grid (right) shows nothing of it.")
    L += ["", "## Failure pictures (grid view; mask red; truth regions green; dim: not seen by both views)", ""] + pics
    args.out.write_text("\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

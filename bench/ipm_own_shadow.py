"""The vehicle's own shadow in IPM (thesis §5.5.1's third named failure), mono vs stereo.

    .venv/bin/python bench/ipm_own_shadow.py [--scenes DIR] [--frames 12]

Renders (once, into ``--scenes``, default ``build/ipm_scenes``) two sequences of the same
route, poses, noise and sun: a sun 30° high straight behind the vehicle, so the
shadow of its body falls ahead into the grid, once with the ego vehicle's shadow
(``tarmac scene --sun 30,180 --ego-shadow``) and once without it. Visible 480x360 + the right
camera 0.3 m away, seed 0, from 8 s into the route (cruising at 8 m/s). Runs ``tarmac ipm``'s pipeline with its
defaults in both modes, scores against the truth (``tarmac.ipm.truth``; the shadow is not an
obstacle, so a blob on it is a false alarm) and writes ``bench/results/ipm_own_shadow.md``
and ``docs/cores/img/ipm_mono_own_shadow.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from ipm_detection import IMG, run  # noqa: E402
from machine import machine_line  # noqa: E402

from tarmac.commands.scene import EGO_BODY  # noqa: E402
from tarmac.ipm.pipeline import IpmSettings  # noqa: E402
from tarmac.ipm.render import overlay  # noqa: E402
from tarmac.ipm.truth import summary  # noqa: E402
from tarmac.scene.generate import generate_sequence  # noqa: E402
from tarmac.scene.sequence import load_sequence  # noqa: E402

SUN = (30.0, 180.0)
START = 8.0


def scene(root: Path, ego: bool, frames: int) -> Path:
    p = root / ("low_sun_ego_shadow" if ego else "low_sun")
    if not (p / "meta.yaml").is_file():
        generate_sequence(p, preset="clear", frames=frames, seed=0, scale=0.5, start=START, progress=True,
                          cameras=("vis", "vis_right"), baseline=0.3, force=True, sun=SUN,
                          ego_body=EGO_BODY if ego else None)
    return p


def grid_tile(d, region, h, title):
    g = cv2.cvtColor(overlay(d, region), cv2.COLOR_RGB2BGR)
    g = cv2.resize(g, (int(g.shape[1] * h / g.shape[0]), h), interpolation=cv2.INTER_NEAREST)
    cv2.putText(g, title, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 0), 1, cv2.LINE_AA)
    return g


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", type=Path, default=ROOT / "build" / "ipm_scenes")
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "ipm_own_shadow.md")
    args = ap.parse_args(argv)
    IMG.mkdir(parents=True, exist_ok=True)
    runs = {}
    for ego in (False, True):
        seq = load_sequence(scene(args.scenes, ego, args.frames))
        for mode in ("mono", "stereo"):
            runs[(ego, mode)] = run(seq, IpmSettings(mode=mode), 1)
    x0, x1, y0, y1, h = EGO_BODY
    L = ["# The vehicle's own shadow in IPM (mono vs stereo)", "", machine_line(), "",
         "Reproduce: `.venv/bin/python bench/ipm_own_shadow.py` (renders two scenes once into "
         f"`build/ipm_scenes`: clear, {args.frames} frames from {START:g} s into the route, visible 480x360 + "
         f"right camera 0.3 m away, seed 0, sun {SUN[0]:g}° high straight behind the vehicle "
         f"(`--sun {SUN[0]:g},{SUN[1]:g}`); one with the ego vehicle's shadow (`--ego-shadow`: a "
         f"{x1 - x0:g} × {y1 - y0:g} × {h:g} m box, whose shadow reaches {x1 + h / np.tan(np.radians(SUN[0])):.1f} m "
         "ahead of the vehicle origin), one without). Pipeline = `tarmac ipm` defaults; scoring as in "
         "`ipm_detection.md` (the shadow is ground, not an obstacle: a blob on it is a false alarm).", "",
         "| scene | mode | objects detected | false alarms / frame | false-alarm pixel rate |", "|---|---|---|---|---|"]
    for (ego, mode), (_, _, fr, ob, _) in runs.items():
        s = summary(fr, ob)
        L.append(f"| {'own shadow' if ego else 'no own shadow'} | {mode} | {100 * s['detection_rate']:.0f} % "
                 f"({s['detected']}/{s['objects']}) | {s['false_alarms_per_frame']:.2f} | "
                 f"{100 * s['fp_pixel_rate']:.2f} % |")
    # picture: the mono frame where the own shadow adds most false alarms
    ipm, gt, _, _, dets = runs[(True, "mono")]
    _, gt0, _, _, dets0 = runs[(False, "mono")]
    i = max(dets, key=lambda k: (dets[k][1].false_alarms - dets0[k][1].false_alarms, -k))
    cam = ipm.seq.image("vis", i).copy()
    cv2.putText(cam, f"camera, own shadow, frame {i}", (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (255, 255, 0), 1, cv2.LINE_AA)
    tiles = [cam, grid_tile(dets[i][0], gt.region(i), cam.shape[0], f"mono: {dets[i][1].false_alarms} false alarms"),
             grid_tile(dets0[i][0], gt0.region(i), cam.shape[0],
                       f"no own shadow: {dets0[i][1].false_alarms}")]
    st, st_gt = runs[(True, "stereo")][4], runs[(True, "stereo")][1]
    if i in st:
        tiles.append(grid_tile(st[i][0], st_gt.region(i), cam.shape[0],
                               f"stereo, own shadow: {st[i][1].false_alarms}"))
    cv2.imwrite(str(IMG / "ipm_mono_own_shadow.png"), np.hstack(tiles))
    L += ["", f"Picture `docs/cores/img/ipm_mono_own_shadow.png`: frame {i}, the camera view; the mono grid with "
          f"the own shadow ({dets[i][1].false_alarms} false alarm(s)); the same frame without it "
          f"({dets0[i][1].false_alarms}); stereo with it"
          + (f" ({st[i][1].false_alarms})." if i in st else ".")
          + " Mask red, truth regions green."]
    args.out.write_text("\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

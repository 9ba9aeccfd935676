"""``tarmac run``: the SART system end to end (thesis §5.10) — the main job.

    tarmac run [SEQ_DIR] [-o OUT_DIR] [--preset P] [--frames N] [--backend model|rtl]

Without SEQ_DIR it first renders the built-in sequence into OUT_DIR/sequence: 40 frames of
the synthetic airport (default weather night-fog) at half sensor size (IR 512x384, visible
480x360), taxiing at ~7 m/s from 16.5 s into the route past a person 4 m left of the centre
line towards an aircraft wing across the taxiway, with one IR NUC shutter frame and one dropped
frame; about 21 s of CPU time on 2 cores (2026-12-24).
With SEQ_DIR it runs on that sequence folder (``docs/scene.md``), a real drive without
ground truth included (the metrics that need truth are then skipped, said once).

Per frame, through ``tarmac.stages``: IR pre-histogram + CLAHE, remap of both cameras onto the
visible camera's undistorted view (lens + ground registration), Harris/BRIEF points into the
EKF-SLAM pose, fusion (max), Sobel contours, bird's-eye view, mono-IPM obstacles (warp,
ipm_diff, morph), the aircraft's envelope and the pilot's display (``docs/hmi.md``); the
ground truth, when the sequence has it, only scores the detections and the trajectory.
Writes OUT_DIR/display.mp4, hmi_NNNNNN.png (exact display frames) and frame_NNNNNN.png
(picture form) of the key frames, run.json and report.html.
"""

from __future__ import annotations

from pathlib import Path

from tarmac.commands import add_command
from tarmac.errors import TarmacError

PRESETS = ("clear", "night", "fog", "night-fog", "rain")


def register(sub):
    from tarmac.sart.aircraft import AIRCRAFT

    p = add_command(sub, "run", "the SART system end to end: cameras -> LDF -> pilot's display, video, report", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR", nargs="?",
                   help="sequence folder (default: render the built-in sequence into OUT_DIR/sequence)")
    p.add_argument("-o", "--out", default="out/run", metavar="OUT_DIR", help="output folder (default out/run)")
    p.add_argument("--preset", choices=PRESETS, default="night-fog",
                   help="weather of the built-in sequence (default night-fog; not with SEQ_DIR)")
    p.add_argument("--frames", type=int, metavar="N", help="frames to run (default: all; built-in: 40)")
    p.add_argument("--backend", choices=("model", "rtl"), default="model",
                   help="golden models (default) or the RTL under Verilator (slow: minutes per frame)")
    p.add_argument("--aircraft", default="A320", choices=sorted(AIRCRAFT), help="envelope of this type (default A320)")
    p.add_argument("--lookahead", type=float, default=40.0, metavar="M", help="envelope length ahead (default 40 m)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-flat-field", action="store_true",
                   help="skip the IR flat-field correction (calib/ir_flat_*.png) before CLAHE, to compare")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.sart.run import builtin_sequence, run_sequence

    out = Path(args.out)
    if args.frames is not None and args.frames < 1:
        raise TarmacError(f"--frames must be at least 1 (got {args.frames})")
    if args.seq_dir is None:
        seq_dir = out / "sequence"
        print(f"rendering the built-in sequence ({args.preset}) into {seq_dir}")
        builtin_sequence(seq_dir, preset=args.preset, frames=args.frames, progress=not args.no_progress)
    else:
        if args.preset != "night-fog":
            raise TarmacError("--preset is for the built-in sequence; a sequence folder has its own weather")
        seq_dir = Path(args.seq_dir)
        if out.resolve() == seq_dir.resolve():
            raise TarmacError("OUT_DIR must not be the sequence folder")
    doc = run_sequence(seq_dir, out, frames=args.frames, backend=args.backend, aircraft=args.aircraft,
                       lookahead=args.lookahead, progress=not args.no_progress,
                       flat_field=not args.no_flat_field)
    print(doc["summary"])
    m = doc["metrics"]
    if "registration_ground_error_ir_px" in m:
        r = m["registration_ground_error_ir_px"]
        print(f"registration of ground pixels (IR px vs truth depth): mean {r['mean_px']:.3f}, max {r['max_px']:.3f}")
    if "pose_error_m" in m:
        print(f"pose ({m['pose_error_m']['source']}) vs ground truth: ATE {m['pose_error_m']['ate_rmse']:.3f} m")
    d = m.get("detection")
    if isinstance(d, dict) and d["detection_rate"] is not None:
        print(f"obstacles (IPM) vs truth: {100 * d['detection_rate']:.0f} % of {d['object_frames']} object-frames "
              f"detected, {d['false_alarms_per_frame']:.2f} false alarms per frame")
    print(f"wrote {out / 'display.mp4'}, {out / 'report.html'}, {out / 'run.json'}")
    return 0

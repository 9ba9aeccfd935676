"""``tarmac scene``: render a synthetic airport sequence (or calibration-rig views) to a folder.

A sequence (format: ``docs/scene.md``, section *Sequence format*)::

    tarmac scene --preset {clear,night,fog,night-fog,rain} --frames N [--seed S] OUT_DIR

The vehicle starts at rest and taxis along the route at 30 Hz (it enters the turn 23-25 s in and
leaves it 34-38 s in; ``--start`` skips ahead). Both cameras are rendered at full size
unless ``--scale`` shrinks the sensors. Chessboard views for ``tarmac calibrate``::

    tarmac scene --calibration-rig [--camera ir|vis|both] [--views 15] OUT_DIR
    tarmac calibrate OUT_DIR/vis/*.png --board 9x6 --square 40 -o vis.yaml

writes ``OUT_DIR/<cam>/NNNNNN.png`` (8-bit grey) and the true ``OUT_DIR/calib/<cam>.yaml``.
The same arguments always give byte-identical files. A non-empty OUT_DIR is refused unless
``--force`` (which replaces a previous sequence, never other files).
"""

from __future__ import annotations

import time

from tarmac.commands import add_command
from tarmac.errors import TarmacError

PRESETS = ("clear", "night", "fog", "night-fog", "rain")
#: The ego vehicle's body for --ego-shadow, (x0, x1, y0, y1, height) m in the vehicle frame: a 3 m high
#: service truck whose front carries the visible camera (mounted at x = 1.5 m, 1.6 m up).
EGO_BODY = (-2.5, 1.6, -1.0, 1.0, 3.0)


def register(sub):
    p = add_command(sub, "scene", "render a synthetic airport sequence (IR + visible + ground truth) or a calibration rig", __doc__)
    p.add_argument("out_dir", metavar="OUT_DIR", help="output folder (created; must be empty unless --force)")
    p.add_argument("--preset", choices=PRESETS, default="clear", help="weather (default: clear)")
    p.add_argument("--frames", type=int, metavar="N", help="number of frames (required for a sequence)")
    p.add_argument("--fps", type=float, default=30.0, metavar="HZ",
                   help="camera frame rate (default 30; lower renders long drives in fewer frames)")
    p.add_argument("--seed", type=int, default=0, help="airport layout, speeds and sensor noise (default 0)")
    p.add_argument("--start", type=float, default=0.0, metavar="SECONDS",
                   help="time along the route of the first frame (default 0: at rest at the start)")
    p.add_argument("--scale", type=float, default=1.0,
                   help="sensor size factor, same lenses (default 1 = full size: IR 1024x768, visible 960x720)")
    p.add_argument("--nuc-period", type=int, default=0, metavar="K",
                   help="LWIR NUC shutter frame every K frames (default 0: none)")
    p.add_argument("--drop", default="", metavar="K[,K...]",
                   help="camera frames lost in transmission (not written; a time-stamp gap in the sequence)")
    p.add_argument("--blur", default="", metavar="K[,K...]",
                   help="camera frames with horizontal motion blur (a jolt during the exposure)")
    p.add_argument("--blur-px", type=int, default=9, metavar="N", help="motion blur length in pixels (default 9)")
    p.add_argument("--gain-jump", default="", metavar="K:A",
                   help="thermal AGC gain switch by factor A from camera frame K on")
    p.add_argument("--rig", choices=("car", "belt"), default="car",
                   help="car: the LWIR + visible pair (default); belt: four fisheye visible cameras "
                        "(front, rear, left, right) and a ground-truth occupancy grid per frame")
    p.add_argument("--stereo", action="store_true",
                   help="also render the right visible camera vis_right/ (stereo IPM, census stereo)")
    p.add_argument("--baseline", type=float, default=None, metavar="M",
                   help="with --stereo: distance from vis to vis_right in metres (default 0.3)")
    p.add_argument("--sun", default="", metavar="ELEV,AZ",
                   help="sun elevation and azimuth in degrees (default 40,-135; azimuth in the world frame "
                        "from +x toward +y, the route starts heading +x: 15,180 is a low sun behind the vehicle)")
    p.add_argument("--ego-shadow", action="store_true",
                   help=f"the vehicle casts its own sun shadow (a {EGO_BODY[1] - EGO_BODY[0]:g} x "
                        f"{EGO_BODY[3] - EGO_BODY[2]:g} x {EGO_BODY[4]:g} m box from x = {EGO_BODY[0]:g} to "
                        f"{EGO_BODY[1]:g} m in the vehicle frame; shadow only, not seen by the cameras)")
    p.add_argument("--calibration-rig", action="store_true", help="render chessboard views instead of a sequence")
    p.add_argument("--camera", choices=("ir", "vis", "both"), default="both", help="rig: which camera(s) (default both)")
    p.add_argument("--views", type=int, default=15, help="rig: chessboard views per camera (default 15)")
    p.add_argument("--board", default="9x6", metavar="COLSxROWS", help="rig: inner corners (default 9x6)")
    p.add_argument("--square", type=float, default=None, metavar="MM",
                   help="rig: square side in mm (default: 40 for the visible board, 30 for the IR one)")
    p.add_argument("--force", action="store_true", help="replace a sequence already in OUT_DIR")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes rendering frames side by side (default: one per core, at most 2, "
                        "for sequences of 0.25 Mpixel a frame or more; 1: one process, the cameras on threads)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _board(text: str) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise TarmacError(f"--board: expected COLSxROWS such as 9x6 (got {text!r})") from None
    if cols < 3 or rows < 3 or cols == rows:
        raise TarmacError(f"--board: need at least 3x3 inner corners and COLS != ROWS (got {text})")
    return cols, rows


def run(args) -> int:
    from tarmac.scene.generate import generate_rig, generate_sequence, rig_square_m
    from tarmac.scene.sequence import validate_sequence

    if args.calibration_rig:
        if args.frames is not None:
            raise TarmacError("--frames is for sequences; a rig takes --views")
        if args.square is not None and not args.square > 0:
            raise TarmacError(f"--square must be positive (got {args.square})")
        root = generate_rig(args.out_dir, camera=args.camera, views=args.views, seed=args.seed,
                            board=_board(args.board), square_m=None if args.square is None else args.square / 1000.0,
                            scale=args.scale, force=args.force, progress=not args.no_progress)
        cams = ["ir", "vis"] if args.camera == "both" else [args.camera]
        print(f"wrote {args.views} chessboard views per camera ({', '.join(cams)}) to {root}")
        for c in cams:
            sq = args.square if args.square is not None else rig_square_m(c) * 1000.0
            print(f"  tarmac calibrate {root / c}/*.png --board {args.board} --square {sq:g} -o {c}.yaml"
                  f"   (true calibration: {root / 'calib' / (c + '.yaml')})")
        return 0
    if args.frames is None:
        raise TarmacError("--frames N is required (or --calibration-rig)")
    if args.frames < 1:
        raise TarmacError(f"--frames must be at least 1 (got {args.frames})")
    if not args.fps > 0:
        raise TarmacError(f"--fps must be positive (got {args.fps})")
    if args.nuc_period < 0:
        raise TarmacError(f"--nuc-period must be >= 0 (got {args.nuc_period})")
    if args.baseline is not None and not args.stereo:
        raise TarmacError("--baseline is for --stereo")
    from tarmac.scene.generate import RIGS

    if args.rig == "belt" and args.stereo:
        raise TarmacError("--stereo is for the car rig (--rig belt has its own four cameras)")
    cams = ("ir", "vis", "vis_right") if args.stereo else RIGS[args.rig]
    try:
        drops = [int(v) for v in args.drop.split(",") if v.strip()]
    except ValueError:
        raise TarmacError(f"--drop: expected frame numbers such as 5,12 (got {args.drop!r})") from None
    try:
        blurs = [int(v) for v in args.blur.split(",") if v.strip()]
    except ValueError:
        raise TarmacError(f"--blur: expected frame numbers such as 5,12 (got {args.blur!r})") from None
    gain = None
    if args.gain_jump:
        try:
            k, a = args.gain_jump.split(":")
            gain = (int(k), float(a))
        except ValueError:
            raise TarmacError(f"--gain-jump: expected K:A such as 40:0.6 (got {args.gain_jump!r})") from None
    sun = None
    if args.sun:
        try:
            e, a = (float(v) for v in args.sun.split(","))
        except ValueError:
            raise TarmacError(f"--sun: expected ELEV,AZ in degrees such as 15,180 (got {args.sun!r})") from None
        sun = (e, a)
    t0 = time.perf_counter()
    root = generate_sequence(args.out_dir, preset=args.preset, frames=args.frames, seed=args.seed,
                             progress=not args.no_progress, nuc_period=args.nuc_period, scale=args.scale,
                             start=args.start, force=args.force, cameras=cams, baseline=args.baseline,
                             drop_frames=drops, fps=args.fps,
                             blur_frames=blurs, blur_px=args.blur_px, gain_jump=gain, sun=sun,
                             ego_body=EGO_BODY if args.ego_shadow else None, workers=args.workers)
    dt = time.perf_counter() - t0
    rep = validate_sequence(root, decode="none")
    print(rep.describe())
    print(f"rendered {args.frames} frames in {dt:.1f} s ({args.frames / dt:.2f} frames/s)")
    return 0

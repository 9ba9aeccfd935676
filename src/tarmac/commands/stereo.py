"""``tarmac stereo``: disparity map of a stereo pair with the census core (§2.8, §4.6, §5.6).

Writes OUT.png, a 16-bit PNG of disparity × 16 (OpenCV's fixed-point convention; 0 =
invalid), and OUT_color.png beside it (turbo colour map over 0 … D px, invalid black).

Without calibration files the pair is taken as rectified. With ``--calib-left`` and
``--calib-right`` (written by ``tarmac calibrate --stereo``) each image is first undistorted
and rectified by the remap core — the PICASSO chain: remap L/R, then census — on the same
backend. Colour images are converted to grey (BT.601) before anything else.
"""

from __future__ import annotations

import time
from pathlib import Path

from tarmac.commands import add_command
from tarmac.stages import BACKENDS
from tarmac.models.census import AGGREGATIONS


def add_core_options(p) -> None:
    """Options that set a :class:`tarmac.models.census.StereoConfig` (shared with stereo-eval)."""
    p.add_argument("--disparities", "-D", type=int, default=64,
                   help="disparities searched, a multiple of 8 in 16 … 128 (default 64)")
    p.add_argument("--window", default="9x7",
                   help="census window: 9x7 (default; beats cv2.StereoBM at D = 64 and 128), 7x7 or 5x5")
    p.add_argument("--aggregation", choices=AGGREGATIONS, default="none",
                   help="cost aggregation: none (default, the thesis's core), box, sgm")
    p.add_argument("--box-radius", type=int, default=2, help="box aggregation radius b, box (2b+1)² (default 2)")
    p.add_argument("--paths", type=int, default=2, help="SGM paths 1 … 4 (default 2: left-right, top-bottom)")
    p.add_argument("--p1", type=int, default=4, help="SGM penalty of a 1-disparity step (default 4)")
    p.add_argument("--p2", type=int, default=24, help="SGM penalty of a larger step (default 24)")
    p.add_argument("--uniqueness", type=int, default=0,
                   help="uniqueness margin in percent, 0 = off (default 0)")
    p.add_argument("--lr-check", type=int, default=-1, metavar="MAXDIFF",
                   help="left-right check: largest accepted |dL - dR|, -1 = off (default -1)")
    p.add_argument("--no-subpixel", action="store_true", help="integer disparities (16 d)")
    p.add_argument("--no-median", action="store_true", help="no 3x3 median post-filter")


def config_from_args(args):
    from tarmac.errors import TarmacError
    from tarmac.models.census import StereoConfig, parse_window

    try:
        return StereoConfig(disparities=args.disparities, window=parse_window(args.window),
                            aggregation=args.aggregation, box_radius=args.box_radius, paths=args.paths,
                            p1=args.p1, p2=args.p2, uniqueness=args.uniqueness, lr_max=args.lr_check,
                            subpixel=not args.no_subpixel, median=not args.no_median)
    except ValueError as exc:
        raise TarmacError(str(exc)) from None


def register(sub):
    p = add_command(sub, "stereo", "disparity map (×16, 16-bit PNG) of a stereo pair with the census core, optionally rectifying first", __doc__)
    p.add_argument("left", metavar="LEFT", help="left image (8-bit grey or colour)")
    p.add_argument("right", metavar="RIGHT", help="right image, same size")
    p.add_argument("out", metavar="OUT.png", help="disparity ×16 as a 16-bit PNG (OUT_color.png is written beside it)")
    p.add_argument("--calib-left", metavar="L.yaml", help="left stereo calibration (rectify first)")
    p.add_argument("--calib-right", metavar="R.yaml", help="right stereo calibration (rectify first)")
    p.add_argument("--n-lines", type=int, default=256, help="N_LINES of the remap cores when rectifying (default 256)")
    p.add_argument("--backend", choices=BACKENDS, default="model",
                   help="model = golden models on the CPU (default); rtl = the Verilator-simulated cores")
    add_core_options(p)
    p.set_defaults(func=run)


def rectify_pair(left, right, cal_left_path, cal_right_path, backend: str, n_lines: int = 256):
    """Undistort + rectify a grey pair through the remap core (model or RTL); returns both."""
    from tarmac import stages
    from tarmac.calib.camfile import load_calibration
    from tarmac.calib.images import check_size
    from tarmac.calib.tables import undistort_table
    from tarmac.errors import TarmacError

    outs = []
    for img, path, name in ((left, cal_left_path, "left"), (right, cal_right_path, "right")):
        cal = load_calibration(path)
        if cal.R is None or cal.P is None:
            raise TarmacError(f"calibration file {path} has no rectification_matrix/projection_matrix "
                              "(make it with tarmac calibrate --stereo)")
        check_size(img, cal, f"{name} image", path)
        table, _stats = undistort_table(cal, rectify=True, n_lines=n_lines, allow_reach_fill=True)
        out, _info = stages.run("remap", {"frame": img, "table": table}, {"n_lines": n_lines, "fill": 0},
                                backend=backend)
        outs.append(out)
    return outs[0], outs[1]


def disparity(left, right, cfg, backend: str = "model"):
    """``(d16, seconds)``: disparity ×16 of a rectified grey pair on a backend, aligned with
    the left image, and the time of the run itself (compiled kernels loaded first)."""
    from dataclasses import asdict

    from tarmac import stages
    from tarmac.errors import TarmacError
    from tarmac.sim.census_rtl import rtl_supports

    if backend == "rtl" and rtl_supports(cfg):
        raise TarmacError(f"--backend rtl: {rtl_supports(cfg)}")
    settings = {k: v for k, v in asdict(cfg).items() if not k.startswith("_")}
    inputs = {"left": left, "right": right}
    stages.warm_up("census", inputs, settings, backend)
    t0 = time.perf_counter()
    d16, _info = stages.run("census", inputs, settings, backend=backend)
    return d16, time.perf_counter() - t0


def run(args) -> int:
    import cv2
    import numpy as np

    from tarmac.images import read_image, write_image
    from tarmac.errors import TarmacError
    from tarmac.models.census import check_pair, colorize

    cfg = config_from_args(args)
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise TarmacError(f"{out} must be a .png file (16-bit disparity ×16)")
    if (args.calib_left is None) != (args.calib_right is None):
        raise TarmacError("give both --calib-left and --calib-right, or neither (the pair is then taken as rectified)")
    left, right = read_image(args.left), read_image(args.right)
    try:
        left, right = check_pair(left, right)
    except ValueError as exc:
        raise TarmacError(f"{args.left}, {args.right}: {exc}") from None
    t0 = time.perf_counter()
    if args.calib_left:
        left, right = rectify_pair(left, right, args.calib_left, args.calib_right, args.backend, args.n_lines)
        print(f"rectified both images ({args.backend}) in {time.perf_counter() - t0:.2f} s")
    d16, dt = disparity(left, right, cfg, args.backend)
    color = out.with_name(out.stem + "_color.png")
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), d16.astype(np.uint16)):
        raise TarmacError(f"cannot write {out}")
    write_image(color, colorize(d16, cfg.disparities))
    valid = float((d16 > 0).mean()) * 100
    print(f"{cfg.label()} ({args.backend}) {left.shape[1]}x{left.shape[0]}: {dt * 1e3:.0f} ms, "
          f"{valid:.1f} % valid -> {out}, {color}")
    return 0

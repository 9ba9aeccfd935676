"""``tarmac rectify``: rectify a stereo pair with the remap core (§4.6).

Takes the two files written by ``tarmac calibrate --stereo`` (each with its camera's
rectification R and projection P). After rectification, a scene point appears on the
same row in both outputs. ``--compare`` writes the rectified pair side by side with
horizontal lines every 32 rows, to check by eye.
"""

from __future__ import annotations

import time

import numpy as np

from tarmac.commands import add_command
from tarmac.commands.table import add_remap_io_options, checked_fill


def register(sub):
    p = add_command(sub, "rectify", "rectify a stereo pair (golden model or RTL) from two stereo calibration files", __doc__)
    p.add_argument("--calib-left", required=True, metavar="L.yaml", help="left camera file (with R and P)")
    p.add_argument("--calib-right", required=True, metavar="R.yaml", help="right camera file (with R and P)")
    p.add_argument("left", metavar="LEFT", help="left image")
    p.add_argument("right", metavar="RIGHT", help="right image")
    p.add_argument("out_left", metavar="OUT_L", help="rectified left image")
    p.add_argument("out_right", metavar="OUT_R", help="rectified right image")
    add_remap_io_options(p, "also write the rectified pair side by side with row lines")
    p.add_argument("--n-lines", type=int, default=256, help="N_LINES of the core (sets its reach; default 256)")
    p.add_argument("--allow-reach-fill", action="store_true",
                   help="write pixels beyond the core's reach as fill instead of failing")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac import stages
    from tarmac.calib.camfile import load_calibration
    from tarmac.calib.images import check_size, side_by_side
    from tarmac.calib.tables import undistort_table
    from tarmac.images import read_image, write_image
    from tarmac.commands.table import describe
    from tarmac.errors import TarmacError

    checked_fill(args.fill)
    outs = []
    for side, cal_path, in_path, out_path in (("left", args.calib_left, args.left, args.out_left),
                                              ("right", args.calib_right, args.right, args.out_right)):
        cal = load_calibration(cal_path)
        if cal.R is None or cal.P is None:
            raise TarmacError(f"calibration file {cal_path} has no rectification_matrix/projection_matrix "
                              "(make it with tarmac calibrate --stereo)")
        img = read_image(in_path)
        check_size(img, cal, in_path, cal_path)
        table, stats = undistort_table(cal, rectify=True, n_lines=args.n_lines,
                                       allow_reach_fill=args.allow_reach_fill)
        inputs = {"frame": img, "table": table}
        settings = {"n_lines": args.n_lines, "fill": args.fill}
        stages.warm_up("remap", inputs, settings, args.backend)
        t0 = time.perf_counter()
        out, _info = stages.run("remap", inputs, settings, backend=args.backend)
        dt = time.perf_counter() - t0
        write_image(out_path, out)
        print(f"{side} {in_path}: {describe(stats)}; {args.backend} {dt * 1e3:.1f} ms -> {out_path}")
        outs.append(out)
    if args.compare:
        if outs[0].shape[:2] != outs[1].shape[:2]:
            raise TarmacError("--compare needs both images of the same size")
        pic = side_by_side(outs, ["left rectified", "right rectified"])
        pic[np.arange(16, pic.shape[0], 32)] = (0, 255, 0)
        write_image(args.compare, pic)
        print(f"wrote {args.compare}")
    return 0

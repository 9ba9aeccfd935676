"""``tarmac calibrate``: chessboard calibration of one camera or a stereo pair.

One camera::

    tarmac calibrate left*.jpg --board 9x6 --square 25 -o cam.yaml

Stereo pair (left and right lists in the same order, one pair per index)::

    tarmac calibrate --stereo --left left*.jpg --right right*.jpg --board 9x6 --square 25 -o stereo

writes ``stereo_left.yaml`` and ``stereo_right.yaml`` (a ``.yaml`` suffix on ``-o`` is
dropped first). Each file holds its camera's intrinsics plus the rectification R and
projection P (for ``tarmac rectify`` / ``tarmac table --rectify``); the left file also
holds the stereo extrinsics ``stereo_R``, ``stereo_T`` (mm), E, F and Q. A pair whose
reprojection error is far above the others' is dropped, and listed in the output.
"""

from __future__ import annotations

from pathlib import Path

from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "calibrate", "calibrate a camera (or a stereo pair) from chessboard images; write OpenCV YAML", __doc__)
    p.add_argument("images", nargs="*", metavar="IMAGES", help="chessboard images of one camera")
    p.add_argument("--board", required=True, metavar="COLSxROWS", help="inner corners of the board, e.g. 9x6")
    p.add_argument("--square", required=True, type=float, metavar="MM", help="square side in millimetres")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="calibration file (.yaml); with --stereo the prefix of OUT_left.yaml / OUT_right.yaml")
    p.add_argument("--stereo", action="store_true", help="calibrate a stereo pair from --left and --right")
    p.add_argument("--left", nargs="+", default=[], metavar="L", help="left images (with --stereo)")
    p.add_argument("--right", nargs="+", default=[], metavar="R", help="right images, same order (with --stereo)")
    p.add_argument("--alpha", type=float, default=0.0,
                   help="stereo rectification scaling: 0 = only valid pixels (default), 1 = all source pixels")
    p.add_argument("--model", default="plumb_bob", choices=("plumb_bob", "rational", "fisheye"),
                   help="lens model: plumb_bob (k1 k2 p1 p2 k3, default), rational (8 coefficients) "
                        "or fisheye (cv2.fisheye, k1..k4, for wide-angle lenses); one camera only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _print_report(rep, label=""):
    for name in rep.names:
        if name in rep.per_image_rms:
            print(f"  {name}: {rep.per_image_rms[name]:.3f} px")
    if rep.not_found:
        print(f"  board not found in {len(rep.not_found)} image(s): {', '.join(rep.not_found)}")
    print(f"{label}RMS reprojection error {rep.rms:.4f} px over {rep.n_used} of {len(rep.names)} images")


def _print_cal(cal):
    K, d = cal.camera_matrix, cal.dist_coeffs
    print(f"  fx {K[0, 0]:.3f}  fy {K[1, 1]:.3f}  cx {K[0, 2]:.3f}  cy {K[1, 2]:.3f}  ({cal.model} model)")
    names = {"fisheye": ("k1", "k2", "k3", "k4"),
             "rational": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")}.get(
                 cal.model, ("k1", "k2", "p1", "p2", "k3"))
    print("  " + "  ".join(f"{n} {v:.6f}" for n, v in zip(names, d)))


def run(args) -> int:
    from tarmac.calib.calibrate import (
        OUTLIER_VIEW_FACTOR,
        OUTLIER_VIEW_MIN_PX,
        calibrate_camera,
        calibrate_stereo,
        parse_board,
        read_gray_images,
    )
    from tarmac.calib.camfile import save_calibration

    board = parse_board(args.board)
    if not args.square > 0:
        raise TarmacError(f"--square must be positive (got {args.square})")
    progress = not args.no_progress
    if args.stereo:
        if args.images:
            raise TarmacError("with --stereo give the images with --left and --right, not as plain arguments")
        if not args.left or not args.right:
            raise TarmacError("--stereo needs --left and --right image lists")
        if args.model != "plumb_bob":
            raise TarmacError(f"--stereo calibrates the plumb_bob model only (got --model {args.model})")
        left, ln = read_gray_images(args.left)
        right, rn = read_gray_images(args.right)
        cal_l, cal_r, rep = calibrate_stereo(left, right, board, args.square, left_names=ln, right_names=rn,
                                             alpha=args.alpha, progress=progress)
        out = Path(args.output)
        stem = out.with_suffix("") if out.suffix.lower() in (".yaml", ".yml") else out
        pl = stem.parent / f"{stem.name}_left.yaml"
        pr = stem.parent / f"{stem.name}_right.yaml"
        save_calibration(pl, cal_l)
        save_calibration(pr, cal_r)
        print("left camera:")
        _print_cal(cal_l)
        _print_report(rep["left"], "left: ")
        print("right camera:")
        _print_cal(cal_r)
        _print_report(rep["right"], "right: ")
        for ln_, rn_, el, er in rep["dropped"]:
            print(f"  dropped pair {ln_} / {rn_}: RMS {el:.3f} / {er:.3f} px in the first fit "
                  f"(over {OUTLIER_VIEW_FACTOR:g}x the median view and {OUTLIER_VIEW_MIN_PX:g} px)")
        print(f"stereo: {len(rep['pairs'])} pairs, RMS {rep['stereo_rms']:.4f} px, baseline {rep['baseline_mm']:.2f} mm"
              + (f", {len(rep['dropped'])} pair(s) dropped as outliers" if rep["dropped"] else ""))
        print(f"wrote {pl} and {pr}")
        return 0
    if args.left or args.right:
        raise TarmacError("--left/--right are for --stereo; for one camera give the images as plain arguments")
    if not args.images:
        raise TarmacError("no images given")
    images, names = read_gray_images(args.images)
    cal, rep = calibrate_camera(images, board, args.square, names=names, progress=progress, model=args.model)
    save_calibration(args.output, cal)
    _print_cal(cal)
    _print_report(rep)
    print(f"wrote {args.output}")
    return 0

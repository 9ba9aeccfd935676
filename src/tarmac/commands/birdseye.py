"""``tarmac birdseye``: bird's-eye views of a sequence's camera through the remap core.

    tarmac birdseye SEQ_DIR OUT_DIR [--camera vis|ir] [--range-m XMIN XMAX YMIN YMAX]
                    [--resolution-m R] [--backend model|rtl]

One coefficient table does the lens correction and the ground homography (the camera's
calibration and ``T_vehicle_camera`` from the sequence; ground = the vehicle's z = 0 plane):
the view covers ``XMIN…XMAX`` m ahead and ``YMIN…YMAX`` m to the left of the vehicle origin,
one pixel ``R`` m square, far at the top. LWIR frames are stretched to 8 bits first (0.5–99.5
percentiles, as ``tarmac show``). Writes ``OUT_DIR/NNNNNN.png`` per frame.

Single-image form: ``tarmac birdseye IMAGE OUT.png --calib CAM.yaml --extrinsics EXTR.yaml
[--camera NAME]`` takes the calibration from ``CAM.yaml`` (``tarmac calibrate``'s file) and
``T_vehicle_NAME`` from ``EXTR.yaml`` (a sequence's ``extrinsics.yaml`` layout).
"""

from __future__ import annotations

from tarmac.commands import add_command



def register(sub):
    p = add_command(sub, "birdseye", "bird's-eye views of a sequence (lens + ground homography in one remap table)", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR", help="a sequence, or one image with --calib and --extrinsics")
    p.add_argument("out_dir", metavar="OUT_DIR", help="output folder (single image: the output PNG)")
    p.add_argument("--calib", metavar="CAM.yaml", help="single image: its camera calibration")
    p.add_argument("--extrinsics", metavar="EXTR.yaml",
                   help="single image: FileStorage YAML with T_vehicle_<camera> (4x4, camera -> vehicle)")
    p.add_argument("--camera", choices=("vis", "ir", "vis_right"), default="vis")
    p.add_argument("--range-m", type=float, nargs=4, default=(5.0, 30.0, -8.0, 8.0),
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX"), help="ground rectangle in metres (default 5 30 -8 8)")
    p.add_argument("--resolution-m", type=float, default=0.1, metavar="R", help="metres per pixel (default 0.1)")
    p.add_argument("--n-lines", type=int, default=256, help="the remap core's cache (default 256)")
    p.add_argument("--backend", choices=("model", "rtl"), default="model")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np
    from tqdm import tqdm

    from tarmac.errors import TarmacError
    from tarmac.geometry.birdseye import birdseye_table, render_birdseye
    from tarmac.geometry.homography import BirdsEye
    from tarmac.images import write_image
    from tarmac.scene.sequence import load_sequence
    from tarmac.scene.sheet import stretch_to_uint8

    from pathlib import Path

    x0, x1, y0, y1 = args.range_m
    view = BirdsEye((x0, x1), (y0, y1), args.resolution_m)
    if Path(args.seq_dir).is_file() or args.calib or args.extrinsics:
        return _single_image(args, view)
    seq = load_sequence(args.seq_dir)
    if args.camera not in seq.calib:
        raise TarmacError(f"{args.seq_dir}: no {args.camera}/ camera (has {', '.join(seq.calib)})")
    cal = seq.calib[args.camera]
    bt = birdseye_table(view, cal.camera_matrix, cal.dist_coeffs, seq.T_vehicle_camera[args.camera],
                        cal.image_size, args.n_lines)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for i in tqdm(range(len(seq)), desc="tarmac birdseye", unit="frame", disable=args.no_progress):
        img = seq.image(args.camera, i)
        img = stretch_to_uint8(img) if img.dtype != np.uint8 else img
        if img.ndim == 3:
            img = img[..., ::-1]  # sequences store BGR; images are written as RGB
        write_image(out / f"{i:06d}.png", render_birdseye(np.ascontiguousarray(img), bt, backend=args.backend,
                                                          n_lines=args.n_lines))
    print(f"{len(seq)} bird's-eye views {view.width}x{view.height} ({x0:g}..{x1:g} m ahead, {y0:g}..{y1:g} m left, "
          f"{args.resolution_m:g} m/px; view {bt.offset} rows down in a {bt.frame[0]}x{bt.frame[1]} frame) -> {out}")
    return 0


def _single_image(args, view) -> int:
    from pathlib import Path

    import numpy as np

    from tarmac.calib.camfile import load_calibration
    from tarmac.errors import TarmacError
    from tarmac.geometry.birdseye import birdseye_table, render_birdseye
    from tarmac.images import read_image, write_image
    from tarmac.scene.sequence.files import load_extrinsics

    if not (args.calib and args.extrinsics):
        raise TarmacError("birdseye of one image needs --calib CAM.yaml and --extrinsics EXTR.yaml")
    src = Path(args.seq_dir)
    if not src.is_file():
        raise TarmacError(f"{src}: no such image")
    cal = load_calibration(args.calib)
    ext = Path(args.extrinsics)
    T = load_extrinsics(ext, ext.parent, [args.camera])[args.camera]
    img = read_image(src)
    if (img.shape[1], img.shape[0]) != tuple(cal.image_size):
        raise TarmacError(f"{src}: image is {img.shape[1]}x{img.shape[0]}, the calibration {args.calib} is for "
                          f"{cal.image_size[0]}x{cal.image_size[1]}")
    bt = birdseye_table(view, cal.camera_matrix, cal.dist_coeffs, T, cal.image_size, args.n_lines)
    out = Path(args.out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_image(out, render_birdseye(np.ascontiguousarray(img), bt, backend=args.backend, n_lines=args.n_lines))
    print(f"bird's-eye view {view.width}x{view.height} of {src} -> {out}")
    return 0

"""``tarmac undistort``: correct the lens distortion of an image with the remap core.

The table is made from the calibration file (as ``tarmac table``) and applied by the
bit-exact golden model (``--backend model``, default, on the CPU) or by the simulated
RTL core (``--backend rtl``, Verilator). Grayscale images take the mono8 path, colour
images the RGB888 path. The image must have the calibration's size.
"""

from __future__ import annotations

import time

from tarmac.commands import add_command
from tarmac.commands.table import add_remap_io_options, add_table_options, checked_fill, describe


def register(sub):
    p = add_command(sub, "undistort", "undistort an image (golden model or RTL) from a calibration file", __doc__)
    p.add_argument("--calib", required=True, metavar="CAM.yaml", help="calibration file (OpenCV YAML)")
    p.add_argument("input", metavar="IN", help="input image (8-bit grayscale or colour)")
    p.add_argument("output", metavar="OUT", help="output image")
    add_remap_io_options(p, "also write a before/after side-by-side picture")
    add_table_options(p, rectify_option=False)
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac import stages
    from tarmac.calib.camfile import load_calibration
    from tarmac.calib.images import check_size, side_by_side
    from tarmac.calib.tables import undistort_table
    from tarmac.images import read_image, write_image

    checked_fill(args.fill)
    cal = load_calibration(args.calib)
    img = read_image(args.input)
    check_size(img, cal, args.input, args.calib)
    table, stats = undistort_table(cal, new_camera=args.new_camera, alpha=args.alpha, n_lines=args.n_lines,
                                   allow_reach_fill=args.allow_reach_fill)
    inputs, settings = {"frame": img, "table": table}, {"n_lines": args.n_lines, "fill": args.fill}
    stages.warm_up("remap", inputs, settings, args.backend)
    t0 = time.perf_counter()
    out, info = stages.run("remap", inputs, settings, backend=args.backend)
    dt = time.perf_counter() - t0
    write_image(args.output, out)
    kind = "RGB888" if img.ndim == 3 else "mono8"
    print(f"{args.input} {img.shape[1]}x{img.shape[0]} {kind}: {describe(stats)}")
    print(f"remapped by the {args.backend} in {dt * 1e3:.1f} ms -> {args.output}")
    if args.compare:
        write_image(args.compare, side_by_side([img, out], ["input", "undistorted"]))
        print(f"wrote {args.compare}")
    return 0

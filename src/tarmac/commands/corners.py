"""``tarmac corners IN OUT.png``: Harris points, the best per tile (thesis §4.7.3, Fig. 5.28).

The image (colour is first turned grey with the Sobel core's BT.601 weights) goes through the
Harris golden model (``--backend model``, default) or the simulated RTL core (``--backend
rtl``, Verilator); the best point of every tile is drawn as a square on the input and, with
``--json``, written as a list of ``{"x", "y", "response", "tile"}`` objects (pixel
coordinates of the input, the response in the core's fixed-point units, the tile index
``ty * tiles_x + tx``), plus ``"descriptor"`` (hex, most significant digit first; null
for a point too close to the border) with ``--brief 128|256``.
"""

from __future__ import annotations

import json

from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "corners", "Harris points, best per tile (model or RTL), drawn and as JSON", __doc__)
    p.add_argument("input", metavar="IN", help="8-bit grey or colour image")
    p.add_argument("output", metavar="OUT.png", help="the input with the points drawn as squares")
    p.add_argument("--json", metavar="points.json", help="also write the points as JSON")
    p.add_argument("--tile", type=int, default=128, help="tile side, a power of two 4 ... 1024 (default 128)")
    p.add_argument("--threshold", type=int, default=None,
                   help="drop points whose response is below this value (default: keep every tile's point)")
    p.add_argument("--nms", action="store_true",
                   help="only 3x3 local maxima compete in a tile (the core's NMS = 1)")
    p.add_argument("--k", type=int, default=1,
                   help="K best points per tile: 1 (default, Algorithm 1) or a power of two up to 16")
    p.add_argument("--brief", type=int, choices=(128, 256), default=None,
                   help="add a BRIEF descriptor of this many bits to each point")
    p.add_argument("--backend", choices=("model", "rtl"), default="model",
                   help="model = golden model on the CPU (default); rtl = the Verilator-simulated core")
    p.set_defaults(func=run)


def grey_of(img):
    from tarmac.models.sobel import grey

    return grey(img) if img.ndim == 3 else img


def draw_points(img, points, size: int = 7):
    import cv2
    import numpy as np

    out = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB) if img.ndim == 2 else img.copy()
    h = size // 2
    for p in points:
        cv2.rectangle(out, (p["x"] - h, p["y"] - h), (p["x"] + h, p["y"] + h), (255, 40, 40), 1)
    return np.ascontiguousarray(out)


def run(args) -> int:
    from tarmac.images import read_image, write_image
    from tarmac.models import brief, harris as hm

    t = args.tile
    if t < 4 or t > 1024 or t & (t - 1):
        raise TarmacError(f"--tile must be a power of two from 4 to 1024 (got {t})")
    img = read_image(args.input)
    grey = grey_of(img)
    h, w = grey.shape
    if h < 5 or w < 5:
        raise TarmacError(f"image {args.input} is {w}x{h}: the 5x5 detector needs at least 5x5")
    if args.backend == "rtl" and (w > 2048 or h > 2048):
        raise TarmacError(f"image {args.input} is {w}x{h}: the RTL backend takes up to 2048x2048")
    thr = hm.INT32_MIN if args.threshold is None else args.threshold
    if not hm.INT32_MIN <= thr < 2**31:  # the core's cfg_threshold is 32 bits signed
        raise TarmacError(f"--threshold must fit 32 bits signed (got {thr})")
    if args.k < 1 or args.k > 16 or args.k & (args.k - 1):
        raise TarmacError(f"--k must be 1, 2, 4, 8 or 16 (got {args.k})")
    from tarmac import stages

    tp, info = stages.run("harris", {"image": grey},
                          {"tile_log2": t.bit_length() - 1, "threshold": args.threshold, "nms": args.nms,
                           "k": args.k, "brief": args.brief}, backend=args.backend)
    points = tp.points()
    if args.brief:
        # the descriptors of the valid entries, in the order points() lists them
        entries = [e for e in tp.in_frame() if tp.valid[e]]
        for p, e in zip(points, entries):
            p["descriptor"] = brief.to_hex(info["descriptors"][e]) if info["described"][e] else None
    drawn = draw_points(img, points)
    text = json.dumps(points, indent=1) + "\n" if args.json else None
    write_image(args.output, drawn)
    if text is not None:
        with open(args.json, "w") as f:
            f.write(text)
    print(f"{args.input} {w}x{h}: {len(points)} points in {tp.grid[0] * tp.grid[1]} tiles of "
          f"{t}x{t} ({args.backend}) -> {args.output}" + (f", {args.json}" if args.json else ""))
    return 0

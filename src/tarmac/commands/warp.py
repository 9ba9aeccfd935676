"""``tarmac warp``: apply a homography (perspective transform) to an image with the warp core.

H.txt is a 3×3 text matrix with ``cv2.warpPerspective``'s meaning: it maps source pixel
coordinates to output coordinates. The output has the input's size unless ``--size`` says
otherwise. The warp runs on the bit-exact golden model (``--backend model``, default, on the
CPU) or on the simulated RTL core (``--backend rtl``, Verilator). Grayscale images take the
mono8 path, colour images the RGB888 path. Pixels with no source (outside the image, behind
the camera, or more than the line cache's reach above or below the output row) get ``--fill``.
"""

from __future__ import annotations

import argparse
import re
import time

from tarmac.commands import add_command

BACKENDS = ("model", "rtl")


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected WxH (e.g. 640x480), got {text!r}")
    return int(m.group(1)), int(m.group(2))


def register(sub):
    p = add_command(sub, "warp", "warp an image by a homography (golden model or RTL)", __doc__)
    p.add_argument("--homography", required=True, metavar="H.txt",
                   help="3x3 text matrix, source -> output pixel coordinates (cv2.warpPerspective's H)")
    p.add_argument("input", metavar="IN", help="input image (8-bit grayscale or colour)")
    p.add_argument("output", metavar="OUT", help="output image")
    p.add_argument("--size", type=_size, metavar="WxH", help="output size (default: the input's)")
    p.add_argument("--backend", choices=BACKENDS, default="model",
                   help="model = golden model on the CPU (default); rtl = the Verilator-simulated core")
    p.add_argument("--n-lines", type=int, default=256, metavar="N",
                   help="line cache of the core (power of two, 8 … 512; default 256: reach ±127 rows)")
    p.add_argument("--fill", type=int, default=0, help="value of pixels with no source (0 … 255, default 0)")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac import stages
    from tarmac.images import read_image, write_image
    from tarmac.errors import TarmacError
    from tarmac.geometry.homography import load_homography
    from tarmac.models.warp import quantize

    if not 0 <= args.fill <= 255:
        raise TarmacError(f"--fill must be 0 … 255 (got {args.fill})")
    n = args.n_lines
    if n < 8 or n > 512 or n & (n - 1):
        raise TarmacError(f"--n-lines must be a power of two within 8 … 512 (got {n})")
    H = load_homography(args.homography)
    img = read_image(args.input)
    src = (img.shape[1], img.shape[0])
    size = args.size or src
    coefs = quantize(H, size, src)
    inputs, settings = {"frame": img, "homography": coefs}, {"n_lines": n, "fill": args.fill}
    if args.backend == "model":
        stages.warm_up("warp", inputs, settings)
    t0 = time.perf_counter()
    out, info = stages.run("warp", inputs, settings, backend=args.backend)
    dt = time.perf_counter() - t0
    reach = info["reach_pixels"] if "reach_pixels" in info else ("some" if info["reach_error"] else "none")
    write_image(args.output, out)
    kind = "RGB888" if img.ndim == 3 else "mono8"
    print(f"{args.input} {src[0]}x{src[1]} {kind} -> {size[0]}x{size[1]}; "
          f"pixels beyond the {n}-line cache: {reach}")
    print(f"warped by the {args.backend} in {dt * 1e3:.1f} ms -> {args.output}")
    return 0

"""``tarmac contours IN OUT``: Sobel contours (thesis §4.8, Fig. 5.29/5.30).

The Sobel core's golden model (``--backend model``, default) or its simulated RTL
(``--backend rtl``) computes the contour byte of every pixel: ``min(|Gx| + |Gy|, 255)`` of
the BT.601 grey level, or with ``--threshold T`` (1 ... 255) 255 where that magnitude is >= T
and 0 elsewhere. OUT is the contour byte as a grey image (0 on the 1-pixel border);
``--overlay PNG`` draws the contours in red over the input; ``--words OUT.npy`` saves the
core's 32-bit output words (contour << 24 | B << 16 | G << 8 | R).
"""

from __future__ import annotations


from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "contours", "Sobel contours (model or RTL) as a grey image", __doc__)
    p.add_argument("input", metavar="IN", help="8-bit grey or colour image")
    p.add_argument("output", metavar="OUT", help="contour byte image")
    p.add_argument("--threshold", type=int, default=0, help="0 (default): magnitude; 1 ... 255: binary contours")
    p.add_argument("--overlay", metavar="PNG", help="also draw the contours over the input")
    p.add_argument("--words", metavar="OUT.npy", help="also save the 32-bit output words")
    p.add_argument("--backend", choices=("model", "rtl"), default="model",
                   help="model = golden model on the CPU (default); rtl = the Verilator-simulated core")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from tarmac.images import read_image, write_image

    if not 0 <= args.threshold <= 255:
        raise TarmacError(f"--threshold must be 0 ... 255 (got {args.threshold})")
    img = read_image(args.input)
    rgb = np.repeat(img[..., None], 3, axis=2) if img.ndim == 2 else img
    h, w = rgb.shape[:2]
    if h < 3 or w < 3:
        raise TarmacError(f"image {args.input} is {w}x{h}: the 3x3 operator needs at least 3x3")
    if args.backend == "rtl" and (w > 2048 or h > 2048):
        raise TarmacError(f"image {args.input} is {w}x{h}: the RTL backend takes up to 2048x2048")
    from tarmac import stages

    words, _ = stages.run("sobel", {"rgb": rgb}, {"threshold": args.threshold}, backend=args.backend)
    contour = (words >> 24).astype(np.uint8)
    overlay = None
    if args.overlay:
        overlay = rgb.copy()
        on = contour >= (args.threshold if args.threshold else 64)
        overlay[on] = (255, 0, 0)
    write_image(args.output, contour)
    if overlay is not None:
        write_image(args.overlay, overlay)
    if args.words:
        np.save(args.words, words)
    print(f"{args.input} {w}x{h}: {int((contour > 0).sum())} contour pixels ({args.backend}) -> {args.output}")
    return 0

"""``tarmac fuse IR VIS OUT``: fuse an aligned infrared / visible pair into one RGB image."""

from __future__ import annotations

from pathlib import Path

from tarmac.errors import TarmacError


def register(sub):
    from tarmac.models.fusion import MODES

    p = sub.add_parser(
        "fuse",
        help="fuse an aligned IR + visible pair (modes ycbcr, hsv, inlay, max) into one RGB image",
        description="IR: 8-bit grey (the CLAHE output); VIS: grey or colour, same size. The "
                    "inlay mode uses the IR statistics of the previous frame; for one pair it "
                    "takes the pair's own, as a frame shown twice would.",
    )
    p.add_argument("ir", metavar="IR", help="8-bit infrared image")
    p.add_argument("vis", metavar="VIS", help="8-bit visible image (grey or colour), same size")
    p.add_argument("output", metavar="OUT", help="fused RGB image")
    p.add_argument("--mode", choices=list(MODES), default="max", help="fusion mode (default max)")
    p.add_argument("--weight", type=int, default=128,
                   help="IR share 0..256 (ycbcr, hsv) or inlay strength (default 128)")
    p.add_argument("--k4", type=int, default=6,
                   help="inlay threshold in quarter sigmas above the mean, 0..15 (default 6 = 1.5 sigma)")
    p.add_argument("--backend", choices=("model",), default="model",
                   help="golden model (the RTL backend comes with the fusion core)")
    p.set_defaults(func=run)


def load_pair(ir_path, vis_path):
    """IR as H×W uint8 (a grey image stored as colour is converted), visible as H×W×3 RGB."""
    import cv2

    from tarmac.images import read_image

    ir = read_image(ir_path)
    if ir.ndim == 3:
        if not (ir[..., 0] == ir[..., 1]).all() or not (ir[..., 1] == ir[..., 2]).all():
            raise TarmacError(f"IR image {ir_path} is in colour; expected a grey infrared image")
        ir = ir[..., 0].copy()
    vis = read_image(vis_path)
    if vis.ndim == 2:
        vis = cv2.cvtColor(vis, cv2.COLOR_GRAY2RGB)
    if vis.shape[:2] != ir.shape:
        raise TarmacError(f"IR {ir_path} is {ir.shape[1]}x{ir.shape[0]} but visible {vis_path} is "
                          f"{vis.shape[1]}x{vis.shape[0]}: give an aligned pair of one size")
    return ir, vis


def run(args) -> int:
    from tarmac.images import write_image
    from tarmac.models.fusion import FusionSettings, fuse_frame, ir_stats

    settings = FusionSettings(args.mode, args.weight, args.k4)
    ir, vis = load_pair(args.ir, args.vis)
    out = fuse_frame(ir, vis, settings, ir_stats(ir))
    write_image(args.output, out)
    print(f"fused {ir.shape[1]}x{ir.shape[0]} ({args.mode}) -> {Path(args.output)}")
    return 0

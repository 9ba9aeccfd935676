"""``tarmac enhance``: 16-bit thermal frames to 8 bits with the pre-histogram + CLAHE core.

One frame (``IN16 OUT8``) or every 16-bit PNG/TIFF of a folder in name order
(``--sequence IN_DIR OUT_DIR``, 8-bit outputs under the same file names). The core applies
the LUTs built from frame N to frame N+1, and measures the pre-histogram scope on a frame
for the next one's histograms, so in a sequence the first frame comes out linearly mapped
(``min(p >> 6, 1023) >> 2``), the second with LUTs built at the reset scope, and from the
third on the core is in its steady state. A single frame is therefore sent three times
and the third output written. Clip limit from eq. 2.16: ``--clip`` α (0…100) and ``--smax``.
"""

from __future__ import annotations

import time
from pathlib import Path

from tarmac.commands import add_command

SUFFIXES = (".png", ".tif", ".tiff")


def register(sub):
    from tarmac.models.clahe import DEFAULT_ALPHA, DEFAULT_FLAT_BINS, DEFAULT_SMAX

    p = add_command(sub, "enhance", "16-bit thermal frames -> 8-bit CLAHE (golden model or RTL)", __doc__)
    p.add_argument("input", metavar="IN", help="16-bit grayscale PNG/TIFF, or a folder with --sequence")
    p.add_argument("output", metavar="OUT", help="8-bit output image, or a folder with --sequence")
    p.add_argument("--sequence", action="store_true", help="IN and OUT are folders: every frame in name order")
    p.add_argument("--clip", type=float, default=DEFAULT_ALPHA, metavar="ALPHA",
                   help=f"clip factor alpha of eq. 2.16, 0..100 (default {DEFAULT_ALPHA:g})")
    p.add_argument("--smax", type=float, default=DEFAULT_SMAX,
                   help=f"maximum slope Smax of eq. 2.16, >= 1 (default {DEFAULT_SMAX:g})")
    p.add_argument("--tile", type=int, default=256, metavar="N",
                   help="tile size N x N, a power of two 2..256 (default 256, thesis §4.2.2.2)")
    p.add_argument("--smooth", type=int, default=0, metavar="K",
                   help="LUT temporal smoothing: blend 2^-K of the new LUT into the old, 0..7 (default 0 = off)")
    p.add_argument("--flat-bins", type=int, default=DEFAULT_FLAT_BINS, metavar="B",
                   help=f"keep the previous LUTs after a frame with fewer than B significant bins "
                        f"(NUC shutter frame; default {DEFAULT_FLAT_BINS}, 0 = off)")
    p.add_argument("--backend", choices=("model", "rtl"), default="model",
                   help="model = golden model on the CPU (default); rtl = the Verilator-simulated core")
    p.set_defaults(func=run)


def read_frame16(path: Path):
    """Read a 16-bit single-channel PNG/TIFF (``tarmac.images.read_mono16``); TarmacError otherwise."""
    from tarmac.errors import TarmacError
    from tarmac.images import read_mono16

    if path.suffix.lower() not in SUFFIXES:
        raise TarmacError(f"{path}: expected a 16-bit PNG or TIFF (got '{path.suffix}')")
    return read_mono16(path)


def _list_inputs(folder: Path) -> list[Path]:
    from tarmac.errors import TarmacError

    if not folder.is_dir():
        raise TarmacError(f"{folder} is not a folder (--sequence takes IN_DIR OUT_DIR)")
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES)
    if not files:
        raise TarmacError(f"{folder}: no PNG or TIFF frames")
    return files


def run(args) -> int:
    import cv2
    from tqdm import tqdm

    from tarmac import stages
    from tarmac.errors import TarmacError
    from tarmac.models.clahe import ClaheModel, check_tile, clip_factor

    try:
        clip = clip_factor(args.clip, args.smax)
        check_tile(args.tile, args.tile)
    except ValueError as exc:
        raise TarmacError(str(exc)) from None
    if not 0 <= args.smooth <= 7:
        raise TarmacError(f"--smooth must be 0..7, got {args.smooth}")
    if not 0 <= args.flat_bins <= 2047:
        raise TarmacError(f"--flat-bins must be 0..2047, got {args.flat_bins}")

    src, dst = Path(args.input), Path(args.output)
    if args.sequence:
        paths = _list_inputs(src)
        outs = [dst / p.name for p in paths]
        repeat = 1
    else:
        if src.is_dir():
            raise TarmacError(f"{src} is a folder: use --sequence IN_DIR OUT_DIR")
        paths, outs, repeat = [src], [dst], 3
    # Read and check every input before anything is written.
    frames = [read_frame16(p) for p in tqdm(paths, desc="read", unit="frame", disable=len(paths) < 2, leave=False)]
    shapes = {f.shape for f in frames}
    if len(shapes) > 1 and args.backend == "rtl":
        raise TarmacError(f"frames of different sizes {sorted(shapes)}: the RTL backend runs one size")
    max_w = max(f.shape[1] for f in frames)
    max_h = max(f.shape[0] for f in frames)
    seq = [f for f in frames for _ in range(repeat)]
    settings = {"clip": clip, "smooth": args.smooth, "flat_bins": args.flat_bins, "tile": args.tile}
    t0 = time.perf_counter()
    if args.backend == "model" and len(seq) > 1 and repeat == 1:
        # frame by frame for the progress bar; the same model the stage runs
        m = ClaheModel(args.tile, args.tile, max_w, max_h)
        results = [m.frame(f, clip=clip, smooth=args.smooth, flat_bins=args.flat_bins)
                   for f in tqdm(seq, desc="enhance", unit="frame")]
        flags = m.flags
    else:
        results, info = stages.run("clahe", {"frames": seq}, settings, backend=args.backend)
        flags = info["flags"]
    dt = time.perf_counter() - t0
    results = results[repeat - 1::repeat]
    if args.sequence:
        dst.mkdir(parents=True, exist_ok=True)
    for out_path, img in zip(outs, results):
        if out_path.suffix.lower() not in (".png", ".tif", ".tiff", ".bmp", ".pgm"):
            raise TarmacError(f"{out_path}: unknown output image extension")
        if not cv2.imwrite(str(out_path), img):
            raise TarmacError(f"cannot write {out_path}")
    what = f"{len(paths)} frames" if args.sequence else f"{paths[0]} {frames[0].shape[1]}x{frames[0].shape[0]}"
    notes = []
    if flags & 4:
        notes.append("flat (NUC) frames kept the previous LUTs")
    print(f"{what}: clip factor {clip / 256:.2f} (alpha {args.clip:g}, Smax {args.smax:g}), tile {args.tile}, "
          f"{args.backend} {dt:.2f} s -> {dst}" + (f" [{'; '.join(notes)}]" if notes else ""))
    return 0

"""``tarmac show``: check a sequence folder and picture it.

    tarmac show SEQ_DIR [-o sheet.png] [--gif anim.gif] [--frames 0:300:30] [--height 240]

Validates the folder (every file; a clear message names the first problem), prints what it
holds, and writes a contact sheet PNG: one row per frame with IR (percentile stretch), visible,
ground truth (ground green, obstacles red, projected landmarks cyan) and depth. ``--gif`` also
writes a looping animation, one row per frame. Real sequences without ground truth are shown
with the truth columns marked absent.
"""

from __future__ import annotations

from pathlib import Path

import cv2

from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "show", "validate a sequence folder and write a contact sheet / GIF of IR, visible and truth", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR", help="sequence folder (see docs/scene.md)")
    p.add_argument("-o", "--output", metavar="PNG", help="contact sheet (default: SEQ_DIR_sheet.png next to the folder)")
    p.add_argument("--gif", metavar="GIF", help="also write an animation of the selected frames")
    p.add_argument("--frames", metavar="LIST", help="frames: 0,10,20 or start:stop[:step] (default: 4 spread "
                                                    "over the sequence for the sheet, up to 60 for the GIF)")
    p.add_argument("--height", type=int, default=240, help="tile height in pixels (default 240)")
    p.add_argument("--fps", type=float, default=10.0, help="GIF frame rate (default 10)")
    p.add_argument("--quick", action="store_true", help="check frames from their headers only (do not decode all)")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.scene.sequence import load_sequence
    from tarmac.scene.sheet import contact_sheet, frame_row, parse_frames, write_gif

    if not 32 <= args.height <= 2000:
        raise TarmacError(f"--height must be in 32..2000 (got {args.height})")
    if not args.fps > 0:
        raise TarmacError(f"--fps must be positive (got {args.fps})")
    seq_dir = Path(args.seq_dir)
    seq = load_sequence(seq_dir, decode="first" if args.quick else "all", progress=True)
    print(seq.report.describe())
    out = Path(args.output) if args.output else seq_dir.resolve().with_name(seq_dir.resolve().name + "_sheet.png")
    if out.suffix.lower() != ".png":
        raise TarmacError(f"-o: the contact sheet is a PNG (got {out.name})")
    frames = parse_frames(args.frames, len(seq), 4)
    sheet = contact_sheet(seq, frames, args.height)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), sheet):
        raise TarmacError(f"could not write {out}")
    print(f"wrote {out} ({sheet.shape[1]}x{sheet.shape[0]}, frames {', '.join(map(str, frames))})")
    if args.gif:
        gif = Path(args.gif)
        if gif.suffix.lower() != ".gif":
            raise TarmacError(f"--gif: expected a .gif file name (got {gif.name})")
        gframes = frames if args.frames is not None else parse_frames(None, len(seq), 60)
        gif.parent.mkdir(parents=True, exist_ok=True)
        write_gif(gif, [frame_row(seq, i, args.height) for i in gframes], fps=args.fps)
        print(f"wrote {gif} ({len(gframes)} frames)")
    return 0

"""``tarmac stereo-eval``: accuracy of the census core on the Middlebury pairs, beside OpenCV.

Prints the bad-pixel table (error > 1 px or invalid, non-occluded pixels, border excluded;
see :mod:`tarmac.stereo_eval`) for every setting we ship, with ``cv2.StereoBM`` and
``cv2.StereoSGBM`` run on the same grey images in the same run. ``--markdown`` writes it to
a file as well.
"""

from __future__ import annotations

from pathlib import Path

from tarmac.commands import add_command


def register(sub):
    p = add_command(sub, "stereo-eval", "bad-pixel table of the census core on the Middlebury pairs, next to StereoBM/SGBM", __doc__)
    p.add_argument("--data", default=None,
                   help="folder of the Middlebury pairs (default ../shared/data/stereo_middlebury)")
    p.add_argument("--disparities", "-D", type=int, nargs="+", default=[64, 128], help="D values (default 64 128)")
    p.add_argument("--markdown", metavar="FILE.md", help="also write the table to this file")
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from tarmac import paths
    from tarmac.errors import TarmacError
    from tarmac.stereo_eval import PAIRS, evaluate, format_table, scale_for, table_settings

    if args.data:
        root = Path(args.data)
    else:
        try:
            root = paths.shared_data_dir() / "stereo_middlebury"
        except paths.DataNotFound as exc:
            raise TarmacError(str(exc)) from None
    if not root.is_dir():
        raise TarmacError(f"no Middlebury folder at {root} (give --data)")
    for D in args.disparities:
        if D % 8 or not 16 <= D <= 128:
            raise TarmacError(f"disparities must be multiples of 8 in 16 … 128 (got {D})")
    total = sum((len(table_settings(D)) + 2) * len(PAIRS) for D in args.disparities)
    with tqdm(total=total, desc="stereo-eval", unit="run", leave=False) as bar:
        rows, _ = evaluate(root, args.disparities, progress=bar.update)
    scales = {D: {p.name: scale_for(p, D) for p in PAIRS} for D in args.disparities}
    text = format_table(rows, scales)
    print(text)
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(text + "\n", encoding="utf-8")
        print(f"wrote {args.markdown}")
    return 0

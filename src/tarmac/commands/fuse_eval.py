"""``tarmac fuse-eval DIR...``: objective fusion metrics of every mode on folders of pairs."""

from __future__ import annotations

from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "fuse-eval",
        help="fusion metrics (EN, SD, SF, MI, Qabf, SSIM) of every mode and reference on IR/visible pairs",
        description="Each DIR holds ir/ and vis/ with aligned pairs of one name. Prints a Markdown "
                    "table per DIR: every Tarmac fusion mode (bit-exact model, default settings), "
                    "the average and per-pixel maximum, and a Laplacian-pyramid reference.",
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", help="folder with ir/ and vis/ subfolders")
    p.add_argument("-o", "--output", metavar="MD", type=Path, help="also write the tables to this file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.eval.fusion import evaluate_pairs, markdown_table, pair_folder
    from tarmac.images import read_image

    def load(ir_path, vis_path):
        import cv2

        ir = read_image(ir_path)
        if ir.ndim == 3:  # some sets store grey IR as 3 channels
            ir = cv2.cvtColor(ir, cv2.COLOR_RGB2GRAY)
        vis = read_image(vis_path)
        if vis.ndim == 2:
            vis = cv2.cvtColor(vis, cv2.COLOR_GRAY2RGB)
        return ir, vis

    tables = []
    for d in args.dirs:
        pairs = [(name, *load(a, b)) for name, a, b in pair_folder(d)]
        res = evaluate_pairs(pairs, progress=not args.no_progress)
        tables.append(markdown_table(res, f"{d} ({len(pairs)} pairs)"))
    text = "\n\n".join(tables)
    print(text)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text + "\n")
    return 0

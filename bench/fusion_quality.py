"""Fusion quality: the metrics table on the real pairs, and pictures of every mode.

Writes bench/results/fusion_quality.md and docs/cores/img/fusion_<pair>.png.
Run: python bench/fusion_quality.py   (about a minute)
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from tarmac.eval.fusion import TABLE_METHODS, evaluate_pairs, fuse_with, markdown_table, pair_folder
from tarmac.paths import REPO_ROOT, shared_data
from tarmac.commands.fuse import load_pair

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_line  # noqa: E402

SETS = ["ir_vis_tno", "ir_vis_roadscene"]
#: Pairs drawn for the datasheet: a night road scene and a TNO surveillance scene.
PICTURES = [("ir_vis_roadscene", "FLIR_08865"), ("ir_vis_roadscene", "FLIR_00006"), ("ir_vis_tno", "01")]


def sheet(ir, vis, title_px: int = 22) -> np.ndarray:
    tiles = [("IR", cv2.cvtColor(ir, cv2.COLOR_GRAY2RGB)), ("visible", vis)]
    for m in TABLE_METHODS:
        f = fuse_with(m, ir, vis)
        f = cv2.cvtColor(np.clip(np.rint(f), 0, 255).astype(np.uint8), cv2.COLOR_GRAY2RGB) if f.ndim == 2 else f
        tiles.append((m, f))
    out = []
    for name, t in tiles:
        t = t.copy()
        cv2.putText(t, name, (6, title_px), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(t, name, (6, title_px), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 0), 1, cv2.LINE_AA)
        out.append(t)
    rows = [np.hstack(out[i:i + 3]) for i in range(0, 9, 3)]
    return np.vstack(rows)


def synthetic_pair(preset: str, tmp: Path):
    """One registered (IR 8-bit, visible RGB) pair of a rendered airport frame, full size."""
    from tarmac.commands.fuse import ir_to_8bit
    from tarmac.geometry.registration import pad_to, registration_for_sequence
    from tarmac.models.remap import remap_model
    from tarmac.scene.generate import generate_sequence
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(generate_sequence(tmp / preset, preset=preset, frames=1, start=12.0,
                                          progress=False))
    reg = registration_for_sequence(seq)
    ir8, _ = ir_to_8bit(seq.ir(0))
    ir = remap_model(pad_to(ir8, reg.out_size), reg.ir_table)
    vis = remap_model(pad_to(np.ascontiguousarray(seq.vis(0)[..., ::-1]), reg.out_size), reg.vis_table)
    return ir, vis


def main() -> int:
    lines = ["# Fusion quality (bench/fusion_quality.py)", "", machine_line(), "",
             "Mean over the pairs; Tarmac modes through the bit-exact model at their default "
             "settings (weight 128, k 1.5 sigma); references in float on the grey sources. "
             "Bold: best per column.", ""]
    for s in SETS:
        folder = shared_data(s)
        pairs = [(n, *load_pair(a, b)) for n, a, b in pair_folder(folder)]
        lines += [markdown_table(evaluate_pairs(pairs), f"{s} ({len(pairs)} pairs)"), ""]
    out = REPO_ROOT / "bench" / "results" / "fusion_quality.md"
    out.write_text("\n".join(lines))
    print("\n".join(lines))
    for s, name in PICTURES:
        folder = shared_data(s)
        match = [(a, b) for n, a, b in pair_folder(folder) if n == name]
        ir, vis = load_pair(*match[0])
        scale = 240 / ir.shape[0]
        ir = cv2.resize(ir, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        vis = cv2.resize(vis, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        pic = REPO_ROOT / "docs" / "cores" / "img" / f"fusion_{s.split('_')[-1]}_{name}.jpg"
        cv2.imwrite(str(pic), cv2.cvtColor(sheet(ir, vis, 18), cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 88])
        print(f"wrote {pic}")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for preset in ("night", "fog"):
            ir, vis = synthetic_pair(preset, Path(tmp))
            ir = cv2.resize(ir, (320, 240), interpolation=cv2.INTER_AREA)
            vis = cv2.resize(vis, (320, 240), interpolation=cv2.INTER_AREA)
            pic = REPO_ROOT / "docs" / "cores" / "img" / f"fusion_scene_{preset}.jpg"
            cv2.imwrite(str(pic), cv2.cvtColor(sheet(ir, vis, 18), cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 88])
            print(f"wrote {pic}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

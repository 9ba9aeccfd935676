"""tarmac fuse / fuse-eval on real pairs: outputs, the table, and clear errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.cli import main
from tarmac.models.fusion import FusionSettings, fuse_frame, ir_stats


def test_fuse_writes_the_models_image(shared_data, tmp_path, capsys):
    ir_p, vis_p = shared_data("ir_vis_roadscene/ir/FLIR_00006.jpg"), shared_data("ir_vis_roadscene/vis/FLIR_00006.jpg")
    out = tmp_path / "f.png"
    assert main(["fuse", str(ir_p), str(vis_p), str(out), "--mode", "ycbcr", "--weight", "200"]) == 0
    got = cv2.cvtColor(cv2.imread(str(out)), cv2.COLOR_BGR2RGB)
    ir = cv2.imread(str(ir_p), cv2.IMREAD_GRAYSCALE)
    vis = cv2.cvtColor(cv2.imread(str(vis_p)), cv2.COLOR_BGR2RGB)
    assert np.array_equal(got, fuse_frame(ir, vis, FusionSettings("ycbcr", 200), ir_stats(ir)))


def test_fuse_errors_write_nothing(shared_data, tmp_path, capsys):
    ir_p = shared_data("ir_vis_tno/ir/01.png")
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 12, 3), np.uint8))
    out = tmp_path / "o.png"
    assert main(["fuse", str(ir_p), str(small), str(out)]) == 2
    assert "aligned pair of one size" in capsys.readouterr().err
    colour = tmp_path / "colour.png"
    cv2.imwrite(str(colour), np.dstack([np.zeros((10, 12), np.uint8), np.full((10, 12), 9, np.uint8),
                                        np.zeros((10, 12), np.uint8)]))
    assert main(["fuse", str(colour), str(small), str(out)]) == 2
    assert "in colour" in capsys.readouterr().err
    deep = tmp_path / "deep.png"
    cv2.imwrite(str(deep), np.zeros((10, 12), np.uint16))
    assert main(["fuse", str(deep), str(small), str(out)]) == 2
    assert "8-bit" in capsys.readouterr().err
    assert main(["fuse", str(small), str(small), str(out), "--weight", "999"]) == 2
    assert "0..256" in capsys.readouterr().err
    assert not out.exists()


def test_fuse_eval_table(shared_data, tmp_path, capsys):
    folder = tmp_path / "pairs"
    for sub in ("ir", "vis"):
        (folder / sub).mkdir(parents=True)
    for name in ("01", "02"):
        for sub in ("ir", "vis"):
            img = cv2.imread(str(shared_data(f"ir_vis_tno/{sub}/{name}.png")))
            cv2.imwrite(str(folder / sub / f"{name}.png"), cv2.resize(img, (160, 120)))
    md = tmp_path / "t.md"
    assert main(["fuse-eval", str(folder), "-o", str(md), "--no-progress"]) == 0
    text = md.read_text()
    assert "(2 pairs)" in text and "| pyramid |" in text and "| max |" in text and "Qabf" in text


def test_fuse_eval_needs_pairs(tmp_path, capsys):
    (tmp_path / "ir").mkdir()
    assert main(["fuse-eval", str(tmp_path), "--no-progress"]) == 2
    assert "no vis/ folder" in capsys.readouterr().err

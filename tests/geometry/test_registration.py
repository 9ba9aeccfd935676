"""IR -> visible registration by the ground plane, on synthetic scenes with exact geometry."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tarmac.cli import main
from tarmac.errors import TarmacError
from tarmac.geometry.registration import (ghost_offset, ground_error, pad_to,
                                          registration_for_sequence)
from tarmac.models.remap import remap_model
from tarmac.scene.generate import generate_sequence
from tarmac.scene.sequence import load_sequence


@pytest.fixture(scope="module")
def night_seq(tmp_path_factory):
    out = tmp_path_factory.mktemp("seq") / "night"
    generate_sequence(out, preset="night", frames=2, scale=0.25, start=12.0, progress=False)
    return load_sequence(out)


def _ground_mask(seq, reg, i=0):
    g = seq.truth(i, "vis").ground.astype(np.uint8) * 255
    return remap_model(pad_to(g, reg.out_size), reg.vis_table, n_lines=reg.n_lines) == 255


def test_ground_pixels_register_to_a_fraction_of_a_pixel(night_seq):
    reg = registration_for_sequence(night_seq)
    assert reg.out_size == (256, 192)  # the larger frame (IR), visible view scaled to it
    e = ground_error(reg, night_seq.calib["ir"], night_seq.T_vehicle_camera["ir"],
                     night_seq.T_vehicle_camera["vis"], _ground_mask(night_seq, reg))
    assert e.size > 5000
    assert e.max() < 0.05, f"ground registration error up to {e.max():.3f} IR px"


def test_ghosts_grow_with_height_and_shrink_with_distance(night_seq):
    reg = registration_for_sequence(night_seq)
    args = (night_seq.calib["ir"], night_seq.T_vehicle_camera["ir"], night_seq.calib["vis"],
            night_seq.T_vehicle_camera["vis"])
    g = ghost_offset(reg, *args, heights=[0.0, 0.5, 1.0, 2.0], distances=[10.0, 20.0, 40.0])
    assert np.allclose(g[0], 0.0, atol=1e-6)  # on the ground: no ghost
    assert (np.diff(g, axis=0) > 0).all()  # higher: larger ghost
    assert (np.diff(g[1:], axis=1) < 0).all()  # further: smaller ghost
    # Doubling the height doubles the ghost (the offset is linear in h at a given distance).
    assert np.allclose(g[3] / g[2], 2.0, rtol=0.05)


def test_fuse_sequence_command(night_seq, tmp_path, capsys):
    out = tmp_path / "fused"
    assert main(["fuse", "--sequence", str(night_seq.path), str(out), "--mode", "max",
                 "--no-progress"]) == 0
    rep = json.loads((out / "fusion.json").read_text())
    assert rep["frames"] == 2 and rep["output_grid"]["size"] == [256, 192]
    assert all(f["max_px"] < 0.05 for f in rep["ground_registration_error_ir_px"])
    assert sorted(p.name for p in out.glob("*.png")) == ["000000.png", "000001.png"]
    # Refused: a non-empty output folder, and OUT with --sequence.
    assert main(["fuse", "--sequence", str(night_seq.path), str(out), "--no-progress"]) == 2
    assert "not empty" in capsys.readouterr().err
    assert main(["fuse", "--sequence", str(night_seq.path), str(tmp_path / "x"), "extra.png"]) == 2


def test_pad_refuses_a_larger_frame():
    with pytest.raises(TarmacError, match="larger than the registration grid"):
        pad_to(np.zeros((10, 12), np.uint8), (8, 8))

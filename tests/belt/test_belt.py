"""tarmac belt: the fetcher table, the frame change and the command on a small belt sequence."""

import json

import numpy as np
import pytest

from tarmac.errors import TarmacError


def test_table_sources(belt_seq):
    from tarmac.belt import build_table
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(belt_seq)
    spec = seq.occupancy_spec
    t2 = build_table(seq.calib, seq.T_vehicle_camera, spec, seq.cameras)
    t1 = build_table(seq.calib, seq.T_vehicle_camera, spec, seq.cameras, sources=1)
    assert np.array_equal(t1.words[..., 0], t2.words[..., 0]) and not t1.words[..., 1].any()
    n = t2.sources()
    assert (n == 2).sum() > 1000 and (n == 1).sum() > 1000
    prim = t2.camera_of(0)
    # ahead of the vehicle the front camera is the primary source, behind it the rear one, etc.
    x, y = spec.centres()
    for k, sel in enumerate([(x > 6) & (np.abs(y) < 1), (x < -6) & (np.abs(y) < 1),
                             (y > 5) & (np.abs(x) < 1), (y < -5) & (np.abs(x) < 1)]):
        assert np.all(prim[sel & t2.coverage] == k) and (sel & t2.coverage).sum() > 50
    # a secondary source is never the primary's camera
    both = n == 2
    assert np.all(t2.camera_of(1)[both] != prim[both])


def test_rigid_map_moves_the_grid():
    from tarmac.belt.pipeline import planar, pose4, rigid_map
    from tarmac.models import belt as bm
    from tarmac.scene.occupancy import GridSpec

    spec = GridSpec(0.1, 50, 40, 2.5, 2.0)
    src = np.zeros(spec.shape, np.int8)
    src[10, 20] = 100  # a cell 1.05 m ahead, 0.05 m right
    T_old, T_new = pose4(3.0, 1.0, 0.2), pose4(3.0, 1.0, 0.2) @ pose4(0.5, 0.0, 0.0)  # moved 0.5 m forward
    q = bm.quantize_rigid(rigid_map(spec, spec, np.linalg.inv(planar(T_old)) @ planar(T_new)))
    out = bm.rigid_fetch(src, q, spec.shape)
    assert list(zip(*np.nonzero(out))) == [(15, 20)]  # now 5 cells nearer


def test_belt_command_truth_detector(belt_seq, tmp_path):
    from tarmac.cli import main

    out = tmp_path / "out"
    assert main(["belt", str(belt_seq), str(out), "--detector", "truth", "--no-progress"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["frames"] == 4 and len(m["per_frame"]) == 4
    hit, n = m["footprints_hit_within_1m"]
    assert n >= 4 and hit == n  # perfect pixel labels mark every footprint the table covers
    for f in m["per_frame"]:
        # every footprint cell the table covers is classified obstacle (its pixel sees the obstacle)
        assert f["measure"]["recall"] > 0.9
    g = np.load(out / "grid" / "000003.npy")
    assert g.dtype == np.int8 and g.shape == (300, 300)
    assert (out / "grid" / "000003.png").is_file() and (out / "picture" / "000000.png").is_file()
    assert (out / "belt.gif").stat().st_size > 1000
    # accumulation: a cell seen free in every frame is more certain than after one frame
    m0 = np.load(out / "measure" / "000000.npy")
    assert g.min() < m0.min() and g.max() > m0.max()


def test_belt_command_world_frame(belt_seq, tmp_path):
    from tarmac.cli import main

    out = tmp_path / "w"
    assert main(["belt", str(belt_seq), str(out), "--detector", "truth", "--frame", "world", "--pose", "truth",
                 "--world-cells", "400", "--no-gif", "--no-progress"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["world_grid"]["rows"] == 400 and m["final_accumulated"]["recall"] > 0.9
    assert np.load(out / "grid" / "000003.npy").shape == (400, 400)


def test_belt_command_errors(belt_seq, tmp_path):
    from tarmac.belt import BeltSettings, run_belt

    with pytest.raises(TarmacError, match="backend"):
        run_belt(belt_seq, tmp_path / "r", BeltSettings(detector="truth", backend="fpga"), progress=False)
    with pytest.raises(TarmacError, match="texture"):
        run_belt(belt_seq, tmp_path / "t", BeltSettings(detector="texture", model_path=str(tmp_path / "no.json")),
                 progress=False)


def test_belt_ipm_detector_runs(belt_seq, tmp_path):
    from tarmac.belt import BeltSettings, run_belt

    r = run_belt(belt_seq, tmp_path / "i", BeltSettings(detector="ipm", ipm_step=2, gif=False), progress=False)
    # the first two frames have no earlier view: no measurement at all
    assert not np.load(tmp_path / "i" / "measure" / "000001.npy").any()
    assert len(r.frames) == 4


@pytest.mark.rtl
def test_belt_backend_rtl_equals_model(belt_seq, tmp_path):
    """--backend rtl: the fetch/combine and the accumulation through the simulated
    tarmac_belt_fetch and tarmac_belt_accum, same measurements and grids."""
    from tarmac.belt import BeltSettings, run_belt

    for b in ("model", "rtl"):
        run_belt(belt_seq, tmp_path / b, BeltSettings(detector="truth", backend=b, frames=(0, 2), gif=False),
                 progress=False)
    for i in range(2):
        for d in ("measure", "grid"):
            assert np.array_equal(np.load(tmp_path / "model" / d / f"{i:06d}.npy"),
                                  np.load(tmp_path / "rtl" / d / f"{i:06d}.npy"))
    assert np.load(tmp_path / "model" / "measure" / "000001.npy").any()


def test_belt_texture_detector_default_stumps_and_training_cameras(belt_seq, tmp_path):
    """No --model: the belt's stumps (texture_belt.json) classify every belt camera (a real mask, same as
    the model function); train-ground's samples come from the four belt cameras."""
    from tarmac.belt import BeltSettings, run_belt
    from tarmac.eval import texture as tx
    from tarmac.models import texture as tm
    from tarmac.scene.sequence import load_sequence

    r = run_belt(belt_seq, tmp_path / "x", BeltSettings(detector="texture", gif=False), progress=False)
    assert len(r.frames) == 4
    seq = load_sequence(belt_seq)
    assert tx.colour_cameras(seq) == [c for c in seq.cameras if c.startswith("belt_")] and len(seq.cameras) == 4
    frames = list(tx.iter_frames([belt_seq], None))
    assert len(frames) == 4 * len(seq)
    _, _, rgb, lab = frames[0]
    assert rgb.shape[:2] == lab.shape and (lab == 1).any() and (lab == 0).any()
    mask = tm.classify(rgb)
    assert mask.shape == lab.shape and set(np.unique(mask)) <= {0, 1}


def test_train_ground_cells_weighting_and_bias(belt_seq, tmp_path):
    """--weight cells (the default on belt sequences): samples only from pixels the grid's table
    reads, the counts are the table's; the chosen bias is folded into stump 0 exactly."""
    pytest.importorskip("sklearn")
    from tarmac.belt import build_table
    from tarmac.cli import main
    from tarmac.eval import texture as tx
    from tarmac.models import texture as tm
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(belt_seq)
    cnt = tx.cell_counts(seq)
    cams = [c for c in seq.cameras if c.startswith("belt_")]
    t = build_table(seq.calib, seq.T_vehicle_camera, seq.occupancy_spec, cams)
    assert sum(int(c.sum()) for c in cnt.values()) == int(t.sources().sum())
    assert all(cnt[c].max() > 0 for c in cams)
    smp = tx.collect([belt_seq], 2000, 0, "cells")
    assert smp.mass.shape == (1, 2) and smp.mass[0, 0] > 50 * smp.mass[0, 1] > 0 and (smp.group == 0).all()
    rgb, _ = tx.frame_labels(seq, 0, cams[0])
    f, full = tm.centred_features(rgb)
    assert ((cnt[cams[0]] > 0) & full).sum() < full.sum()  # the grid leaves pixels out
    m = tm.Model([0, 3, 5], [5000, 1500, 9000], [3000, -2000, 1000], [-1000, 2500, -4000], {})
    b = tx.choose_bias(m, smp)
    mb = tx.with_bias(m, b)
    sc = tm.score(smp.x, m)
    assert np.array_equal(tm.score(smp.x, mb) > 0, sc > b) and mb.meta["bias"] == b
    out = tmp_path / "m.json"
    assert main(["train-ground", str(belt_seq), "-o", str(out), "--stumps", "4", "--per-frame", "2000"]) == 0
    mm = tm.load_model(out)
    assert mm.meta["weight"] == "cells" and not mm.meta["colour_norm"]
    assert main(["train-ground", str(belt_seq), "-o", str(out), "--bias", "x"]) != 0
    # --colour-norm: samples of the normalised frames, recorded in the model; the belt's texture
    # detector then classifies normalise_colour(frame)
    sn = tx.collect([belt_seq], 2000, 0, "cells", colour_norm=True)
    fn, _ = tm.centred_features(tm.normalise_colour(rgb))
    rows = {tuple(r) for r in fn.reshape(-1, fn.shape[-1]).tolist()}
    assert len(sn.y) == len(smp.y) and all(tuple(r) in rows for r in sn.x[:50].tolist())
    assert main(["train-ground", str(belt_seq), "-o", str(out), "--stumps", "4", "--per-frame", "2000",
                 "--colour-norm"]) == 0
    mn = tm.load_model(out)
    assert mn.meta["colour_norm"] is True
    from tarmac.belt.detect import TextureDetector

    bgr = np.ascontiguousarray(rgb[..., ::-1])
    det = TextureDetector(seq, out)
    assert np.array_equal(det(0, cams[0], bgr), tm.classify(tm.normalise_colour(rgb), mn))

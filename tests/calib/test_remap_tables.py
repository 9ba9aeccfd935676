"""Tables from calibrations: word layout, files, reach handling (no real data needed)."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.calib.camfile import CameraCalibration
from tarmac.calib.tables import (
    load_table,
    read_hex,
    save_table,
    undistort_maps,
    undistort_table,
    write_hex,
)
from tarmac import stages
from tarmac.errors import TarmacError
from tarmac.models.remap import FILL_WORD, unpack_words


def small_camera(k1=-0.3, size=(160, 120)):
    w, h = size
    K = [[150.0, 0, w / 2 - 0.3], [0, 150.0, h / 2 + 0.7], [0, 0, 1]]
    return CameraCalibration(K, [k1, 0.08, 0.001, -0.0005, 0.0], size)


def test_table_words_encode_the_float_maps():
    cal = small_camera()
    table, stats = undistort_table(cal)
    assert table.dtype == np.uint32 and table.shape == (120, 160)
    mx, my = undistort_maps(cal)
    x0, dy, fx, fy = unpack_words(table)
    keep = table != FILL_WORD
    rows = np.arange(120)[:, None]
    # Each kept word's point is the float source point rounded to 1/64 px.
    xs = x0 + fx / 64.0
    ys = rows + dy + fy / 64.0
    assert np.abs(xs - mx)[keep].max() <= 1 / 128 + 1e-6
    assert np.abs(ys - my)[keep].max() <= 1 / 128 + 1e-6
    # Fill exactly where the float point is outside the frame.
    outside = (mx < 0) | (my < 0) | (mx > 159) | (my > 119)
    np.testing.assert_array_equal(~keep, outside)
    assert stats["filled"] == outside.sum() and stats["fill_fraction"] == pytest.approx(outside.mean())
    assert stats["dy_min"] == dy[keep].min() and stats["dy_max"] == dy[keep].max()


def test_optimal_camera_changes_fill():
    cal = small_camera(k1=-0.4)
    _, same = undistort_table(cal)
    _, opt0 = undistort_table(cal, new_camera="optimal", alpha=0.0)
    _, opt1 = undistort_table(cal, new_camera="optimal", alpha=1.0)
    # alpha 0 crops to valid pixels only, alpha 1 keeps every source pixel (more fill).
    assert opt0["filled"] <= same["filled"] < opt1["filled"]
    assert opt0["filled"] < 0.002 * opt0["pixels"]
    with pytest.raises(TarmacError, match="alpha"):
        undistort_table(cal, new_camera="optimal", alpha=2.0)


def test_reach_error_and_allowed_fill():
    cal = small_camera(k1=-0.3)
    _, stats = undistort_table(cal)
    worst = max(-stats["dy_min"], stats["dy_max"])
    assert worst > 6  # the test needs a table that an 8-line core (reach −3 … +2) cannot do
    with pytest.raises(TarmacError, match=r"beyond the reach of a 8-line core .*--allow-reach-fill"):
        undistort_table(cal, n_lines=8)
    table, st8 = undistort_table(cal, n_lines=8, allow_reach_fill=True)
    assert st8["beyond_reach"] > 0 and st8["filled"] == stats["filled"] + st8["beyond_reach"]
    _, dy, _, _ = unpack_words(table)
    assert dy.min() >= -3 and dy.max() <= 2
    img = np.full((120, 160), 200, np.uint8)
    out, info = stages.run("remap", {"frame": img, "table": table}, {"n_lines": 8, "fill": 0})
    assert not info["reach_error"] and (out == 0).sum() == st8["filled"]


def test_rectify_needs_r_and_p():
    with pytest.raises(TarmacError, match="rectification_matrix"):
        undistort_table(small_camera(), rectify=True)


def test_npy_and_hex_round_trip(tmp_path):
    table, _ = undistort_table(small_camera())
    save_table(tmp_path / "t.npy", table)
    np.testing.assert_array_equal(load_table(tmp_path / "t.npy"), table)
    write_hex(tmp_path / "t.hex", table)
    lines = (tmp_path / "t.hex").read_text().splitlines()
    assert len(lines) == table.size
    assert all(len(s) == 8 for s in lines)
    assert int(lines[0], 16) == table[0, 0] and int(lines[161], 16) == table[1, 1]  # raster order
    np.testing.assert_array_equal(read_hex(tmp_path / "t.hex", table.shape), table)
    with pytest.raises(TarmacError, match="has 19200 words, expected 19320"):
        read_hex(tmp_path / "t.hex", (120, 161))


def test_load_table_rejects_wrong_files(tmp_path):
    np.save(tmp_path / "f.npy", np.zeros((3, 3), np.float32))
    with pytest.raises(TarmacError, match="uint32"):
        load_table(tmp_path / "f.npy")
    (tmp_path / "g.npy").write_text("not numpy")
    with pytest.raises(TarmacError, match="not a NumPy"):
        load_table(tmp_path / "g.npy")
    with pytest.raises(TarmacError, match="does not exist"):
        load_table(tmp_path / "missing.npy")


def test_too_wide_for_the_word():
    cal = CameraCalibration([[1000, 0, 1024], [0, 1000, 8], [0, 0, 1]], [0, 0, 0, 0, 0], (2048, 16))
    with pytest.raises(TarmacError, match="2047"):
        undistort_table(cal)


def test_sinusoid_warp_table():
    from tarmac.calib.tables import sinusoid_maps
    from tarmac.models.remap import encode_maps, remap_model

    mx, my = sinusoid_maps(160, 64, amplitude=5.0, period=37.3)
    table, stats = encode_maps(mx, my)
    assert stats["dy_min"] == -5 and stats["dy_max"] == 5
    _, _, fx, fy = unpack_words(table)
    assert len(np.unique(fy[table != FILL_WORD])) > 48  # (nearly) every fractional phase occurs
    # A horizontal ramp I = x seen through the warp: rows are all alike, so the value is
    # (64·(64·x0 + fx) + 2048) >> 12 = x0 + (fx >= 32) wherever x0 < W − 1.
    img = np.tile(np.arange(160, dtype=np.uint8), (64, 1))
    out = remap_model(img, table)
    x0, _, fx, _ = unpack_words(table)
    ok = (table != FILL_WORD) & (x0 < 159)
    assert ok.mean() > 0.9
    np.testing.assert_array_equal(out[ok], (x0 + (fx >= 32))[ok])


def test_table_beyond_the_word_is_an_error(monkeypatch):
    import tarmac.calib.tables as tables

    h, w = 600, 4
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    map_y = yy.copy()
    map_y[0, 0] = 300.0
    monkeypatch.setattr(tables, "undistort_maps", lambda cal, **kw: (xx, map_y))
    cal = CameraCalibration(np.eye(3), np.zeros(5), (w, h))
    with pytest.raises(TarmacError, match="cannot encode"):
        tables.undistort_table(cal, n_lines=1024)
    table, stats = tables.undistort_table(cal, n_lines=1024, allow_reach_fill=True)
    assert table[0, 0] == FILL_WORD and stats["filled"] == 1

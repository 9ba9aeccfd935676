"""Sequence folder format without the renderer: write -> load round trip, validator messages,
and a real recording (EuRoC) laid out the same way."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError
from tarmac.scene.imu import simulate_imu, simulate_odometry
from tarmac.scene.sequence import (Landmarks, load_sequence, matrix_from_quat, quat_from_matrix,
                                   validate_sequence, write_sequence)
from tarmac.scene.trajectory import taxi_trajectory

N = 4
IR_SIZE = (40, 30)
VIS_SIZE = (48, 36)


def _calib(size, f):
    w, h = size
    return CameraCalibration(np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]]),
                             [-0.1, 0.01, 0.001, -0.002, 0.0], size)


def _extr(tx):
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # OpenCV camera looking along vehicle +x
    T[:3, 3] = [1.5, tx, 1.6]
    return T


def _make(root, **kw):
    rng = np.random.default_rng(0)
    tr = taxi_trajectory(N, seed=0, t0=10.0)
    ir = [rng.integers(0, 65535, IR_SIZE[::-1], dtype=np.uint16) for _ in range(N)]
    vis = [rng.integers(0, 255, VIS_SIZE[::-1] + (3,), dtype=np.uint8) for _ in range(N)]

    def truth(size):
        out = []
        for _ in range(N):
            d = rng.uniform(1, 100, size[::-1]).astype(np.float32)
            d[:3] = 0.0
            out.append(dict(obstacle=rng.random(size[::-1]) > 0.8, ground=rng.random(size[::-1]) > 0.5,
                            object_id=rng.integers(0, 9, size[::-1]).astype(np.uint16), depth=d))
        return out

    args = dict(
        calib={"ir": _calib(IR_SIZE, 30.0), "vis": _calib(VIS_SIZE, 35.0)},
        T_vehicle_camera={"ir": _extr(-0.4), "vis": _extr(0.0)},
        images={"ir": ir, "vis": vis}, truth={"ir": truth(IR_SIZE), "vis": truth(VIS_SIZE)},
        times=tr.times, poses=tr.poses,
        imu=simulate_imu(tr.profile, tr.times[0], tr.times[-1]),
        odometry=simulate_odometry(tr.profile, tr.times),
        landmarks=Landmarks(np.array([3, 7, 100000]), ["light_edge", "light_centreline", "corner_x"],
                            np.array([[10.0, 9.0, 0.3], [20.0, 0.0, 0.05], [30.5, -1.0, 0.0]])),
        meta={"preset": "test", "seed": 0, "fps": 30.0},
    )
    args.update(kw)
    write_sequence(root, **args)
    return args


@pytest.fixture
def seq_dir(tmp_path):
    root = tmp_path / "seq"
    args = _make(root)
    return root, args


def test_round_trip(seq_dir):
    root, args = seq_dir
    rep = validate_sequence(root)
    assert rep.frames == N and rep.cameras == ("ir", "vis") and rep.decoded
    assert rep.image_size == {"ir": IR_SIZE, "vis": VIS_SIZE}
    assert "meta.yaml" in rep.present and rep.absent == []
    seq = load_sequence(root)
    assert len(seq) == N
    for i in range(N):
        assert np.array_equal(seq.ir(i), args["images"]["ir"][i]) and seq.ir(i).dtype == np.uint16
        assert np.array_equal(seq.vis(i), args["images"]["vis"][i])
        for cam in ("ir", "vis"):
            t, ref = seq.truth(i, cam), args["truth"][cam][i]
            assert np.array_equal(t.obstacle, ref["obstacle"]) and np.array_equal(t.ground, ref["ground"])
            assert np.array_equal(t.object_id, ref["object_id"]) and np.array_equal(t.depth, ref["depth"])
            assert t.depth.dtype == np.float32
    # floats are written with repr(): times and translations read back exactly
    assert np.array_equal(seq.times, args["times"])
    assert np.array_equal(seq.poses[:, :3, 3], args["poses"][:, :3, 3])
    assert np.abs(seq.poses - args["poses"]).max() < 1e-15
    for cam in ("ir", "vis"):
        assert np.allclose(seq.T_vehicle_camera[cam], args["T_vehicle_camera"][cam], atol=1e-15)
        assert np.allclose(seq.calib[cam].camera_matrix, args["calib"][cam].camera_matrix)
        assert np.allclose(seq.calib[cam].dist_coeffs, args["calib"][cam].dist_coeffs)
    assert np.array_equal(seq.imu.t, args["imu"].t) and np.array_equal(seq.imu.accel, args["imu"].accel)
    assert np.array_equal(seq.odometry.x, args["odometry"].x)
    assert list(seq.landmarks.ids) == [3, 7, 100000] and seq.landmarks.kinds[1] == "light_centreline"
    assert np.array_equal(seq.landmarks.xyz, args["landmarks"].xyz)
    assert seq.meta["preset"] == "test" and seq.meta["frames"] == N
    with pytest.raises(TarmacError, match="out of range"):
        seq.ir(N)


def test_quaternions():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1
    R = matrix_from_quat(q)
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(quat_from_matrix(R), q, atol=1e-12)
    # TUM order (qx, qy, qz, qw): a yaw of 90 deg is (0, 0, sin 45, cos 45)
    Rz = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert np.allclose(quat_from_matrix(Rz), [0, 0, np.sqrt(0.5), np.sqrt(0.5)])


def test_real_layout_without_synthetic_files(seq_dir):
    root, _ = seq_dir
    for name in ("meta.yaml", "imu.csv", "odometry.csv", "landmarks.csv", "groundtruth.csv"):
        (root / name).unlink()
    shutil.rmtree(root / "truth")
    shutil.rmtree(root / "vis")
    (root / "calib" / "vis.yaml").unlink()
    rep = validate_sequence(root)
    assert rep.cameras == ("ir",) and rep.frames == N
    assert set(rep.absent) >= {"meta.yaml", "groundtruth.csv", "truth/ir/"}
    seq = load_sequence(root)
    assert seq.poses is None and seq.times is None and seq.imu is None and seq.landmarks is None
    with pytest.raises(TarmacError, match="no ground truth"):
        seq.truth(0, "ir")
    with pytest.raises(TarmacError, match="no vis/ camera"):
        seq.vis(0)


def _expect(root, pattern, decode="all"):
    with pytest.raises(TarmacError, match=pattern):
        validate_sequence(root, decode=decode)


def test_missing_folder_and_files(tmp_path, seq_dir):
    root, _ = seq_dir
    _expect(tmp_path / "nope", "does not exist")
    empty = tmp_path / "empty"
    empty.mkdir()
    _expect(empty, "no camera folder")
    (root / "calib" / "ir.yaml").unlink()
    _expect(root, r"calib/ir\.yaml is missing")


def test_deleted_frame(seq_dir):
    root, _ = seq_dir
    (root / "vis" / "000002.png").unlink()
    _expect(root, r"numbering gap: vis/000002\.png missing")


def test_last_frame_deleted_is_a_count_mismatch(seq_dir):
    root, _ = seq_dir
    (root / "ir" / f"{N - 1:06d}.png").unlink()
    _expect(root, "frame count mismatch between cameras: ir/ has 3, vis/ has 4")


def test_truncated_png(seq_dir):
    root, _ = seq_dir
    p = root / "ir" / "000001.png"
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    _expect(root, r"ir/000001\.png: truncated PNG", decode="none")


def test_corrupt_png_is_caught_by_decoding(seq_dir):
    root, _ = seq_dir
    p = root / "vis" / "000003.png"
    data = bytearray(p.read_bytes())
    data[60] ^= 0xFF  # inside the compressed data: header and IEND intact
    p.write_bytes(bytes(data))
    validate_sequence(root, decode="none")
    _expect(root, r"vis/000003\.png: corrupt PNG")


def test_wrong_dtype_and_size(seq_dir):
    import cv2

    root, _ = seq_dir
    cv2.imwrite(str(root / "ir" / "000000.png"), np.zeros(IR_SIZE[::-1], np.uint8))
    _expect(root, r"ir/000000\.png: expected a 16-bit single-channel PNG, found bit depth 8")
    cv2.imwrite(str(root / "ir" / "000000.png"), np.zeros((30, 41), np.uint16))
    _expect(root, r"ir/000000\.png: image is 41x30, the calibration says 40x30")


def test_size_mismatch_with_calibration(seq_dir):
    root, args = seq_dir
    from tarmac.calib.camfile import save_calibration

    save_calibration(root / "calib" / "vis.yaml", _calib((64, 48), 35.0))
    _expect(root, r"vis/000000\.png: image is 48x36, the calibration says 64x48")


def test_broken_yaml(seq_dir):
    root, _ = seq_dir
    p = root / "calib" / "vis.yaml"
    p.write_text(p.read_text().replace("camera_matrix", "camera_matrxi"))
    _expect(root, r"calib/vis\.yaml: node 'camera_matrix' is missing")
    p.write_text("%YAML:1.0\n---\ncamera_matrix: [1, 2\n")
    _expect(root, r"calib/vis\.yaml")
    (root / "extrinsics.yaml").write_text("%YAML:1.0\n---\nT_vehicle_ir: !!opencv-matrix\n   rows: 4\n   cols: 4\n"
                                          "   dt: d\n   data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n")
    save_p = root / "calib" / "vis.yaml"
    from tarmac.calib.camfile import save_calibration

    save_calibration(save_p, _calib(VIS_SIZE, 35.0))
    _expect(root, r"extrinsics\.yaml: node 'T_vehicle_vis' is missing")


def test_csv_missing_column_and_bad_rows(seq_dir):
    root, _ = seq_dir
    imu = root / "imu.csv"
    lines = imu.read_text().splitlines()
    good = "\n".join(lines) + "\n"
    imu.write_text("\n".join(",".join(l.split(",")[:6]) for l in lines) + "\n")  # drop az
    _expect(root, r"imu\.csv: column\(s\) az missing from the header")
    rows = good.splitlines()
    rows[3], rows[4] = rows[4], rows[3]
    imu.write_text("\n".join(rows) + "\n")
    _expect(root, r"imu\.csv line 5: time .* does not increase")
    gt = root / "groundtruth.csv"
    g = gt.read_text().splitlines()
    gt.write_text("\n".join(g[:-1]) + "\n")
    imu.write_text(good)
    _expect(root, r"groundtruth\.csv has 3 poses but the sequence has 4 frames")
    g[2] = " ".join(g[2].split()[:7])
    gt.write_text("\n".join(g) + "\n")
    _expect(root, r"groundtruth\.csv line 3: 7 values, expected 8 \(t x y z qx qy qz qw\)")
    g[2] = g[1].replace(g[1].split()[0], "abc", 1)
    gt.write_text("\n".join(g) + "\n")
    _expect(root, r"groundtruth\.csv line 3: column 't' is not a number")


def test_truth_and_meta_checks(seq_dir):
    root, _ = seq_dir
    (root / "truth" / "vis" / "000001_depth.tiff").unlink()
    _expect(root, r"truth/vis/000001_depth\.tiff is missing")
    _make(root, force=True)
    p = root / "truth" / "ir" / "000002_depth.tiff"
    p.write_bytes(p.read_bytes()[:-10])
    _expect(root, r"truth/ir/000002_depth\.tiff: truncated TIFF", decode="none")
    _make(root, force=True)
    cv2.imwrite(str(p), np.zeros(IR_SIZE[::-1], np.uint16))
    _expect(root, r"truth/ir/000002_depth\.tiff: depth must be single-channel float32 30x40 .*found 1-channel uint16")
    _make(root, force=True)
    d = np.full(IR_SIZE[::-1], np.inf, np.float32)
    cv2.imwrite(str(p), d)
    _expect(root, r"truth/ir/000002_depth\.tiff: depth has negative or non-finite values")
    _make(root, force=True)
    m = root / "meta.yaml"
    m.write_text(m.read_text().replace(f"frames: {N}", "frames: 9"))
    _expect(root, "meta.yaml says 9 frames but the folders hold 4")
    (root / "ir" / ".000001.png.tmp").write_bytes(b"x")
    _expect(root, r"ir/\.000001\.png\.tmp: left-over temporary file")


def test_depth_as_npy_is_read_too(seq_dir):
    """Depth maps from other tools may come as float32 .npy instead of TIFF."""
    root, args = seq_dir
    for i in range(N):
        (root / "truth" / "vis" / f"{i:06d}_depth.tiff").unlink()
        np.save(root / "truth" / "vis" / f"{i:06d}_depth.npy", args["truth"]["vis"][i]["depth"])
    seq = load_sequence(root, decode="all")
    assert np.array_equal(seq.truth(2, "vis").depth, args["truth"]["vis"][2]["depth"])
    p = root / "truth" / "vis" / "000001_depth.npy"
    p.write_bytes(p.read_bytes()[:-10])
    _expect(root, r"truth/vis/000001_depth\.npy: truncated \.npy")


def test_writer_refuses_non_empty_dir(seq_dir):
    root, _ = seq_dir
    with pytest.raises(TarmacError, match="not empty .*--force"):
        _make(root)
    (root / "notes.txt").write_text("mine")
    with pytest.raises(TarmacError, match="not part of a sequence .*notes.txt"):
        _make(root, force=True)
    assert (root / "notes.txt").read_text() == "mine"
    validate_sequence(root)  # nothing was deleted
    (root / "notes.txt").unlink()
    _make(root, force=True, images={"ir": [np.zeros(IR_SIZE[::-1], np.uint16)] * 2,
                                    "vis": [np.zeros(VIS_SIZE[::-1] + (3,), np.uint8)] * 2},
          truth=None, times=None, poses=None)
    assert validate_sequence(root).frames == 2  # old frames 2, 3 and their truth are gone


def test_real_euroc_recording_loads(shared_data, tmp_path):
    """A real recording (EuRoC V1_01, 10 frames) laid out as a sequence loads and is checked."""
    from tarmac.scene.euroc import import_euroc

    src = shared_data("vo_euroc_v1_01_static")
    root = import_euroc(src, tmp_path / "euroc")
    rep = validate_sequence(root)
    assert rep.cameras == ("vis",) and rep.frames == 10 and rep.image_size == {"vis": (752, 480)}
    assert "groundtruth.csv" in rep.present and "imu.csv" in rep.present and "truth/vis/" in rep.absent
    seq = load_sequence(root)
    img = seq.vis(3)
    assert img.dtype == np.uint8 and img.shape == (480, 752)
    ref = cv2.imread(str(sorted((src / "mav0" / "cam0" / "data").glob("*.png"))[3]), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(img, ref)
    assert seq.calib["vis"].camera_matrix[0, 0] == pytest.approx(458.654)
    assert seq.calib["vis"].dist_coeffs[0] == pytest.approx(-0.28340811)
    assert seq.times[0] == pytest.approx(1403715273.262143, abs=1e-6)
    assert np.allclose(np.diff(seq.times), 0.05, atol=1e-6)  # 20 Hz
    # the MAV is static on the ground here: GT moves by millimetres, the IMU reads ~1 g
    assert np.ptp(seq.poses[:, :3, 3], axis=0).max() < 0.01
    assert np.linalg.norm(seq.imu.accel, axis=1).mean() == pytest.approx(9.81, abs=0.2)
    assert seq.T_vehicle_camera["vis"][0, 3] == pytest.approx(-0.0216401454975)


@pytest.mark.parametrize("shape", [(30, 40), (7, 5), (48, 33), (16, 16)])
def test_depth_tiff_encoder_reads_back_exactly(tmp_path, shape):
    """The writer's own TIFF encoder (deflate + floating-point predictor, 16-row strips; one strip
    for small maps): libtiff (cv2) decodes it to the same float32 values, sky (inf) and
    negatives to 0, and the header check reads its tags."""
    from tarmac.scene.sequence.files import read_depth, tiff_header
    from tarmac.scene.sequence.writer import _encode_depth

    rng = np.random.default_rng(shape[0])
    d = (rng.uniform(0.5, 300.0, shape) * (rng.random(shape) < 0.9)).astype(np.float32)
    d[0, :2] = [np.inf, -1.0]
    p = tmp_path / "d.tiff"
    p.write_bytes(_encode_depth(d))
    want = np.where(np.isfinite(d) & (d > 0), d, 0).astype(np.float32)
    back = read_depth(p)
    assert back.dtype == np.float32 and np.array_equal(back, want)
    assert tiff_header(p) == {"width": shape[1], "height": shape[0], "bits": 32, "format": 3, "channels": 1}
    from tarmac.scene.sequence import DEPTH_TIFF_PARAMS

    ok, ref = cv2.imencode(".tiff", want, DEPTH_TIFF_PARAMS)  # libtiff's encoding of the same map
    assert np.array_equal(cv2.imdecode(ref, cv2.IMREAD_UNCHANGED), back)


@pytest.mark.parametrize("backend", ["isal", "zlib"])
def test_frame_png_encoder_reads_back_exactly(monkeypatch, backend):
    """The writer's own PNG encoder (NumPy row filters + ISA-L deflate, or zlib without isal):
    every kind of frame file decodes to the same array, dtype and channel order through
    libpng (cv2) and Pillow, for every filter type, odd sizes and extreme values."""
    from PIL import Image
    import io

    from tarmac.scene.sequence import png
    from tarmac.scene.sequence.writer import PNG_FRAME_PARAMS, encode_frame_png

    if backend == "zlib":
        monkeypatch.setattr(png, "_isal", None)
    elif png._isal is None:
        pytest.skip("isal is not installed")
    assert png.deflate_backend() == backend
    rng = np.random.default_rng(7)
    cases = {
        "grey": rng.integers(0, 65536, (37, 53), dtype=np.uint16),
        "colour": rng.integers(0, 256, (29, 41, 3), dtype=np.uint8),
        "mask": (rng.random((31, 17)) < 0.3).astype(np.uint8) * 255,
        "labels": rng.integers(0, 65536, (9, 70), dtype=np.uint16),
    }
    cases["grey"][0, :3] = [0, 65535, 256]
    for kind, img in cases.items():
        variants = [encode_frame_png(img, kind)] + [png.png_bytes(img, f, lvl, bgr=img.ndim == 3)
                                                    for f in (png.FILTER_NONE, png.FILTER_SUB, png.FILTER_UP)
                                                    for lvl in (0, 3)]
        assert kind in PNG_FRAME_PARAMS
        for data in variants:
            back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
            assert back.dtype == img.dtype and np.array_equal(back, img), kind
            pil = np.asarray(Image.open(io.BytesIO(data)))  # RGB order for colour
            assert np.array_equal(pil[..., ::-1] if img.ndim == 3 else pil, img), kind

"""The HMI frame's result lines (docs/hmi.md) and the aircraft envelope."""

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.sart import hmi
from tarmac.sart.aircraft import AIRCRAFT, CLEAR, GEAR, WING, envelope_for


def _record(n_obst=3, seed=0):
    rng = np.random.default_rng(seed)
    obs = [{"id": int(rng.integers(1, 65535)), "source": "truth", "zone": int(rng.integers(0, 3)),
            "x_near": float(np.float32(rng.uniform(0, 200))), "x_far": float(np.float32(rng.uniform(0, 200))),
            "y_min": float(np.float32(rng.uniform(-30, 0))), "y_max": float(np.float32(rng.uniform(0, 30))),
            "bbox": [int(v) for v in rng.integers(0, 1152, 4)], "pixels": int(rng.integers(0, 2**32))}
           for _ in range(n_obst)]
    ldf = {"landmarks": 30, "matched": 27, "inliers": 25, "points": 19, "contour_px": 70000, "blobs": 3,
           "sigma": tuple(float(np.float32(v)) for v in (0.02, 0.03, 0.0025))}
    return {"frame": 123456, "time": 17.0333333333, "pose": (113.25, -0.5, 0.125), "pose_source": "slam",
            "zone": WING, "flags": hmi.FLAG_NUC | hmi.FLAG_WARNING | hmi.FLAG_SLAM_LOST, "frames_lost_before": 2,
            "ldf": ldf, "obstacles": obs}


def _frame_with(rec):
    img = np.random.default_rng(1).integers(0, 256, (hmi.HEIGHT, hmi.WIDTH, 3), dtype=np.uint8)
    hmi.write_results(img, rec)
    return img


@pytest.mark.parametrize("n_obst", [0, 1, 40, hmi.MAX_OBSTACLES])
def test_round_trip_through_png(tmp_path, n_obst):
    rec = _record(n_obst)
    img = _frame_with(rec)
    p = tmp_path / "f.png"
    cv2.imwrite(str(p), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    back = hmi.decode_results(cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB))
    assert back == {**rec, "pose": tuple(rec["pose"])}
    # the picture below the result lines is untouched
    assert np.array_equal(img[hmi.DATA_LINES:], _frame_with(_record(0))[hmi.DATA_LINES:])


def test_layout_offsets_are_the_documented_ones():
    rec = _record(1)
    b = hmi.encode_results(rec)
    assert b[:8] == b"TARMACHM"
    assert int.from_bytes(b[8:10], "little") == 2 and int.from_bytes(b[10:12], "little") == 64
    assert int.from_bytes(b[12:16], "little") == rec["frame"]
    assert np.frombuffer(b[16:48], "<f8").tolist() == [rec["time"], *rec["pose"]]
    assert b[48] == hmi.POSE_SOURCES["slam"] == 3 and b[49] == WING
    assert int.from_bytes(b[50:52], "little") == 1
    assert int.from_bytes(b[52:56], "little") == rec["flags"]
    assert int.from_bytes(b[56:58], "little") == 2
    assert len(b) == 64 + 28 + 32
    # the LDF block: landmarks, matched, inliers, points (u16), contour pixels (u32), blobs, 0 (u16), sigmas (f32)
    assert np.frombuffer(b[64:72], "<u2").tolist() == [30, 27, 25, 19]
    assert int.from_bytes(b[72:76], "little") == 70000
    assert np.frombuffer(b[76:80], "<u2").tolist() == [3, 0]
    assert np.frombuffer(b[80:92], "<f4").tolist() == list(rec["ldf"]["sigma"])
    assert int.from_bytes(b[92:94], "little") == rec["obstacles"][0]["id"]


def test_corruption_and_picture_form_are_refused():
    rec = _record(5)
    img = _frame_with(rec)
    bad = img.copy()
    bad[0, 40, 1] ^= 0x10  # one bit inside the obstacle records
    with pytest.raises(TarmacError, match="CRC"):
        hmi.decode_results(bad)
    with pytest.raises(TarmacError, match="magic"):
        hmi.decode_results(hmi.picture_form(img, rec))
    with pytest.raises(TarmacError, match="1152x864"):
        hmi.decode_results(img[:, :1024])
    with pytest.raises(TarmacError, match="do not fit"):
        hmi.encode_results(_record(hmi.MAX_OBSTACLES + 1))


def test_envelope_zones():
    env = envelope_for("A320", lookahead=40.0)
    assert (env.span, env.track) == AIRCRAFT["A320"] == (35.80, 7.59)
    assert env.zone_of_points(np.zeros((0, 3))) == CLEAR
    assert env.zone_of_points([[10.0, 3.7, 0.5]]) == GEAR  # inside the 3.795 m half-track
    assert env.zone_of_points([[10.0, 3.9, 0.5]]) == WING
    assert env.zone_of_points([[10.0, -17.8, 0.5]]) == WING
    assert env.zone_of_points([[10.0, 18.0, 0.5]]) == CLEAR  # past the wing tip
    assert env.zone_of_points([[41.0, 0.0, 0.5]]) == CLEAR  # beyond the lookahead
    assert env.zone_of_points([[-1.0, 0.0, 0.5]]) == CLEAR  # behind
    assert env.zone_of_points([[10.0, 0.0, 7.0]]) == CLEAR  # above the wing
    assert env.zone_of_points([[10.0, 18.0, 0.5], [10.0, 1.0, 0.5]]) == GEAR  # worst point wins
    with pytest.raises(TarmacError, match="unknown aircraft"):
        envelope_for("C172")

"""Lay out a real EuRoC MAV (ASL format) recording as a Tarmac sequence folder.

EuRoC has no LWIR camera: one of its grey global-shutter cameras becomes the ``vis/`` camera.
The EuRoC body frame (the IMU) plays the vehicle frame, so ``extrinsics.yaml`` holds the
sensor's ``T_BS`` (camera -> body), ``groundtruth.csv`` the Vicon pose of the body and
``imu.csv`` the body-frame IMU. The EuRoC body frame is not the vehicle convention of the
synthetic scenes (x forward, z up); real drives keep their own rig's frames, which is why the
format stores the extrinsics and not a fixed convention.

Frame PNGs are copied byte for byte; times become seconds (float64, ns / 1e9).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError
from tarmac.scene.imu import ImuData
from tarmac.scene.sequence import SequenceWriter, atomic_write_bytes, png_header

#: Largest gap (s) accepted between a frame time and its nearest ground-truth pose.
GT_MATCH_S = 1e-3


def _read_sensor_yaml(path: Path) -> dict:
    if not path.is_file():
        raise TarmacError(f"{path} is missing (EuRoC camera sensor file)")
    text = path.read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("%YAML")]  # PyYAML rejects "%YAML:1.0"
    try:
        return yaml.safe_load("\n".join(lines)) or {}
    except yaml.YAMLError as exc:
        raise TarmacError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None


def _csv_rows(path: Path, ncols: int) -> np.ndarray:
    if not path.is_file():
        raise TarmacError(f"{path} is missing")
    rows = []
    for n, ln in enumerate(path.read_text().splitlines(), 1):
        if not ln.strip() or ln.lstrip().startswith("#"):
            continue
        vals = ln.replace(",", " ").split()
        if len(vals) < ncols:
            raise TarmacError(f"{path} line {n}: {len(vals)} values, expected at least {ncols}")
        rows.append(vals[:ncols])
    return rows


def import_euroc(euroc_dir, out_dir, *, camera: str = "cam0", force: bool = False) -> Path:
    """Write ``out_dir`` (a Tarmac sequence) from the EuRoC folder ``euroc_dir`` (holding ``mav0/``).

    ``groundtruth.csv`` is written when ``groundtruth_tum_format.txt`` (next to ``mav0/``) has a
    pose within :data:`GT_MATCH_S` of every frame; ``imu.csv`` when ``mav0/imu0/data.csv`` exists.
    """
    root = Path(euroc_dir)
    mav = root / "mav0" if (root / "mav0").is_dir() else root
    cam_dir = mav / camera
    if not cam_dir.is_dir():
        raise TarmacError(f"{cam_dir} is missing (EuRoC camera folder)")
    sensor = _read_sensor_yaml(cam_dir / "sensor.yaml")
    try:
        fu, fv, cu, cv = (float(v) for v in sensor["intrinsics"])
        w, h = (int(v) for v in sensor["resolution"])
        dist = [float(v) for v in sensor["distortion_coefficients"]]
        T_bs = np.array(sensor["T_BS"]["data"], dtype=np.float64).reshape(4, 4)
    except (KeyError, TypeError, ValueError) as exc:
        raise TarmacError(f"{cam_dir / 'sensor.yaml'}: missing or malformed entry ({exc})") from None
    if sensor.get("distortion_model", "radial-tangential") != "radial-tangential":
        raise TarmacError(f"{cam_dir / 'sensor.yaml'}: only the radial-tangential model maps to OpenCV's")
    K = np.array([[fu, 0.0, cu], [0.0, fv, cv], [0.0, 0.0, 1.0]])
    cal = CameraCalibration(K, dist, (w, h))

    frames = _csv_rows(cam_dir / "data.csv", 2)
    if not frames:
        raise TarmacError(f"{cam_dir / 'data.csv'} lists no frames")
    t_ns = np.array([int(r[0]) for r in frames], dtype=np.int64)
    if np.any(np.diff(t_ns) <= 0):
        raise TarmacError(f"{cam_dir / 'data.csv'}: frame times do not increase")
    times = t_ns / 1e9

    writer = SequenceWriter(out_dir, {"vis": cal}, {"vis": T_bs}, force=force)
    for i, (_, name) in enumerate(frames):
        src = cam_dir / "data" / name
        if not src.is_file():
            raise TarmacError(f"{src} is missing (listed in data.csv)")
        fw, fh, depth, ctype = png_header(src)
        if (fw, fh) != (w, h) or depth != 8 or ctype != 0:
            raise TarmacError(f"{src}: expected an 8-bit grey {w}x{h} PNG")
        atomic_write_bytes(writer.root / "vis" / f"{i:06d}.png", src.read_bytes())

    gt_path = root / "groundtruth_tum_format.txt"
    if gt_path.is_file():
        gt = np.array(_csv_rows(gt_path, 8), dtype=np.float64)
        j = np.clip(np.searchsorted(gt[:, 0], times), 1, len(gt) - 1)
        j = np.where(np.abs(gt[j - 1, 0] - times) < np.abs(gt[j, 0] - times), j - 1, j)
        if np.all(np.abs(gt[j, 0] - times) <= GT_MATCH_S):
            from tarmac.scene.sequence import matrix_from_quat

            poses = np.zeros((len(times), 4, 4))
            poses[:, :3, :3] = matrix_from_quat(gt[j, 4:8])
            poses[:, :3, 3] = gt[j, 1:4]
            poses[:, 3, 3] = 1.0
            writer.write_groundtruth(times, poses)

    imu_path = mav / "imu0" / "data.csv"
    if imu_path.is_file():
        rows = _csv_rows(imu_path, 7)
        t = np.array([int(r[0]) for r in rows], dtype=np.int64) / 1e9
        vals = np.array([[float(v) for v in r[1:7]] for r in rows])
        writer.write_imu(ImuData(t=t, gyro=vals[:, 0:3], accel=vals[:, 3:6]))
    return writer.root

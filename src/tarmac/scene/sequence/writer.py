"""Writing sequence folders: atomic files, tables, :class:`SequenceWriter`."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import cv2
import numpy as np
import yaml

from tarmac import __version__
from tarmac.calib.camfile import save_calibration
from tarmac.errors import TarmacError
from tarmac.scene.sequence.format import (
    CAMERAS, OCCUPANCY_DIR, VIS_CAMERAS, FORMAT_NAME, FORMAT_VERSION, GT_COLUMNS, IMU_COLUMNS,
    LANDMARK_COLUMNS, Landmarks, ODOMETRY_COLUMNS, ODOMETRY_POSE_COLUMNS, OWNED_ENTRIES,
)
from tarmac.scene.sequence.png import FILTER_NONE, FILTER_SUB, FILTER_UP, png_bytes, zlib_stream
from tarmac.scene.sequence.quaternions import quat_from_matrix


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a hidden temporary file and a rename, so a reader never
    sees a half-written file (an interrupted run leaves only ``.NAME.tmp``)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def encode_png(img: np.ndarray, params=None) -> bytes:
    """PNG bytes of ``img`` (zlib level 3 unless ``params``: OpenCV ``IMWRITE_PNG_*`` flags)."""
    ok, buf = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 3] if params is None else params)
    if not ok:
        raise TarmacError("PNG encoding failed")
    return buf.tobytes()


#: PNG settings of the sequence writer's frame files (``kind -> (filter type, deflate level)``,
#: ``png.png_bytes``), chosen by measurement (``bench/results/scene.md``): camera frames are
#: noisy, so deflate's string matching finds little; ISA-L's level 2 on one fixed filter per
#: image (LWIR 16-bit: up, the rows are alike; visible: sub) is 3-4x faster than zlib's
#: Huffman-only coding through OpenCV at about the same size (LWIR +2 %, visible +20 %); masks
#: and ids are long runs (unfiltered, level 1). Lossless whatever the settings, read by any
#: PNG decoder.
PNG_FRAME_PARAMS = {
    "colour": (FILTER_SUB, 2),
    "grey": (FILTER_UP, 2),
    "mask": (FILTER_NONE, 1),
    "labels": (FILTER_NONE, 1),
}


def encode_frame_png(img: np.ndarray, kind: str) -> bytes:
    """PNG bytes of a frame file of ``kind`` (:data:`PNG_FRAME_PARAMS`); colour images are in
    OpenCV's BGR order (stored as PNG's RGB, as ``cv2.imwrite`` does)."""
    f, level = PNG_FRAME_PARAMS[kind]
    return png_bytes(img, f, level, bgr=np.ndim(img) == 3)


_POOL = None


def _encoder_pool():
    """Threads encoding one frame's files side by side (OpenCV's encoders release the GIL)."""
    global _POOL
    if _POOL is None:
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(max_workers=max(1, min(4, os.cpu_count() or 1)), thread_name_prefix="tarmac-png")
    return _POOL


def _mask_u8(mask) -> np.ndarray:
    """A truth mask as 8-bit 0 / 255 (without an int64 temporary: True -> 1 -> 255)."""
    m = np.asarray(mask)
    if m.dtype != np.bool_:
        m = m != 0
    return np.multiply(np.ascontiguousarray(m).view(np.uint8), np.uint8(255))


#: Rows per strip of the depth TIFFs (each strip deflated on its own, as TIFF readers expect).
DEPTH_ROWS_PER_STRIP = 16


#: Deflate level of the depth TIFFs' strips (``png.zlib_stream``: ISA-L 0-3).
DEPTH_DEFLATE_LEVEL = 2


def _encode_depth(depth, level: int = DEPTH_DEFLATE_LEVEL) -> bytes:
    """Depth map as a single-channel float32 TIFF, deflate with the floating-point predictor
    (TIFF Technical Note 3; what libtiff writes with ``DEPTH_TIFF_PARAMS``), encoded here with
    NumPy and ISA-L level 2 (``png.zlib_stream``) instead of through OpenCV/libtiff at zlib
    level 3: ~4x faster and ~15 % smaller on these maps (libtiff's fixed 2-row strips deflate
    worse than 16-row ones).

    Predictor: per row, the float32s' bytes split into four planes, most significant first,
    then each byte minus the one before it in the row (mod 256); libtiff, GDAL, tifffile and
    ``cv2.imread`` decode it (``tests/scene/test_sequence.py`` reads it back exactly)."""
    import struct

    d = np.asarray(depth, dtype=np.float32)
    d = np.where(np.isfinite(d) & (d > 0), d, np.float32(0.0)).astype("<f4")
    if d.ndim != 2:
        raise TarmacError(f"depth map must be 2-D (got shape {d.shape})")
    H, W = d.shape
    planes = d.view(np.uint8).reshape(H, W, 4)[:, :, ::-1].transpose(0, 2, 1).reshape(H, 4 * W)
    pred = np.empty_like(planes)
    pred[:, 0] = planes[:, 0]
    np.subtract(planes[:, 1:], planes[:, :-1], out=pred[:, 1:])
    rows = DEPTH_ROWS_PER_STRIP
    strips = []
    for r0 in range(0, H, rows):
        strips.append(zlib_stream(pred[r0:r0 + rows], level))
    n = len(strips)
    # little-endian TIFF: header, one directory (tags in ascending order), strip tables, strips
    short = [(256, W), (257, H), (258, 32), (259, 8), (262, 1), (277, 1), (278, rows), (284, 1), (317, 3), (339, 3)]
    n_tags = len(short) + 2
    table = 8 + 2 + 12 * n_tags + 4
    first = table + 8 * n
    offsets = np.cumsum([first] + [len(b) for b in strips[:-1]]).tolist()
    entries = [struct.pack("<HHIHH", tag, 3, 1, val, 0) for tag, val in short]
    entries.append(struct.pack("<HHII", 273, 4, n, table if n > 1 else offsets[0]))
    entries.append(struct.pack("<HHII", 279, 4, n, table + 4 * n if n > 1 else len(strips[0])))
    entries.sort(key=lambda e: struct.unpack("<H", e[:2])[0])
    head = (b"II*\x00" + struct.pack("<IH", 8, n_tags) + b"".join(entries) + struct.pack("<I", 0)
            + (struct.pack(f"<{n}I", *offsets) + struct.pack(f"<{n}I", *[len(b) for b in strips]) if n > 1 else b""))
    if n == 1:
        head += bytes(8 * n)  # (keep the layout: the strip starts at ``first``)
    return head + b"".join(strips)


def _fmt(x) -> str:
    """Shortest text that reads back to the same float64 (deterministic, exact)."""
    return repr(float(x))


def csv_bytes(header, columns, *, sep=",", comment=False) -> bytes:
    cols = [np.asarray(c) for c in columns]
    n = cols[0].shape[0]
    head = ("# " + " ".join(header)) if comment else sep.join(header)
    lines = [head]
    for i in range(n):
        lines.append(sep.join(c[i] if c.dtype.kind in "US" else _fmt(c[i]) for c in cols))
    return ("\n".join(lines) + "\n").encode()


def prepare_output_dir(out_dir, *, force: bool = False) -> Path:
    """Create ``out_dir``; refuse a non-empty one unless ``force``.  With ``force`` the folder may
    only hold the entries a sequence writer owns (:data:`OWNED_ENTRIES`; ``tarmac show``
    outputs are not among them): they are removed; anything else makes it refuse, before
    deleting anything."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise TarmacError(f"output {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise TarmacError(f"output folder {out} is not empty (use --force to overwrite a sequence there)")
        foreign = sorted(p.name for p in out.iterdir() if p.name not in OWNED_ENTRIES)
        if foreign:
            raise TarmacError(f"output folder {out} holds files that are not part of a sequence "
                              f"({', '.join(foreign[:5])}); refusing to overwrite it even with --force")
        for name in OWNED_ENTRIES:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out


class SequenceWriter:
    """Writes a sequence folder frame by frame (each file atomically).

    Parameters
    ----------
    out_dir : folder (see :func:`prepare_output_dir` for ``force``)
    calib : camera name ("ir"/"vis") -> CameraCalibration
    T_vehicle_camera : camera name -> 4x4
    """

    def __init__(self, out_dir, calib: dict, T_vehicle_camera: dict, *, force: bool = False):
        unknown = [c for c in calib if c not in CAMERAS]
        if unknown or not calib:
            raise TarmacError(f"cameras must be among {', '.join(CAMERAS)} (got {', '.join(calib) or 'none'})")
        self.root = prepare_output_dir(out_dir, force=force)
        self.cameras = tuple(c for c in CAMERAS if c in calib)
        self.calib = calib
        for cam in self.cameras:
            (self.root / cam).mkdir()
        (self.root / "calib").mkdir()
        for cam in self.cameras:
            tmp = self.root / "calib" / f".{cam}.tmp.yaml"
            save_calibration(tmp, calib[cam])
            os.replace(tmp, self.root / "calib" / f"{cam}.yaml")
        fs = cv2.FileStorage(".yaml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        for cam in self.cameras:
            fs.write(f"T_vehicle_{cam}", np.asarray(T_vehicle_camera[cam], dtype=np.float64).reshape(4, 4))
        atomic_write_bytes(self.root / "extrinsics.yaml", fs.releaseAndGetString().encode())

    def write_frame(self, i: int, images: dict, truth: dict | None = None) -> None:
        """Write frame ``i``: ``images[camera]`` (IR uint16 (H, W); visible uint8 (H, W, 3) BGR or
        (H, W)) and optionally ``truth[camera]`` = dict with any of ``obstacle``, ``ground`` (bool),
        ``object_id`` (uint16), ``depth`` (float32 m, 0 = no surface).

        The files are encoded side by side on a few threads (:meth:`encode_frame`), then written
        one by one (each camera's truth before its image), each through a temporary name and a
        rename (:meth:`write_encoded`)."""
        self.write_encoded(self.encode_frame(i, images, truth))

    def encode_frame(self, i: int, images: dict, truth: dict | None = None, *, parallel: bool = True) -> list:
        """Frame ``i``'s files as ``[(path, bytes), ...]`` in writing order (see :meth:`write_frame`),
        nothing written yet (the truth folders are created). ``parallel``: encode on a few
        threads, else one after the other in the calling thread (a worker process of
        ``generate_sequence``)."""
        jobs = []  # (path, function, argument): encoded in parallel, written in this order
        for cam in self.cameras:
            img = np.asarray(images[cam])
            w, h = self.calib[cam].image_size
            if img.shape[:2] != (h, w):
                raise TarmacError(f"{cam} frame {i}: image is {img.shape[1]}x{img.shape[0]}, calibration {w}x{h}")
            if cam == "ir" and (img.dtype != np.uint16 or img.ndim != 2):
                raise TarmacError(f"ir frame {i}: must be uint16 single-channel (got {img.dtype} {img.shape})")
            if cam in VIS_CAMERAS and img.dtype != np.uint8:
                raise TarmacError(f"vis frame {i}: must be uint8 (got {img.dtype})")
            if truth and cam in truth:
                jobs += self._truth_jobs(cam, i, truth[cam])
            jobs.append((self.root / cam / f"{i:06d}.png", encode_frame_png, (img, "colour" if img.ndim == 3 else "grey")))
        if parallel:
            pool = _encoder_pool()
            futures = [pool.submit(fn, *args) for _, fn, args in jobs]
            blobs = [f.result() for f in futures]
        else:
            blobs = [fn(*args) for _, fn, args in jobs]
        return [(path, data) for (path, _, _), data in zip(jobs, blobs)]

    @staticmethod
    def write_encoded(files) -> None:
        """Write ``[(path, bytes), ...]`` (from :meth:`encode_frame`) in order, each atomically."""
        for path, data in files:
            atomic_write_bytes(path, data)

    def write_ir_flat(self, frames) -> None:
        """The IR camera's flat-field frames ``[cold, hot]`` (uint16, the IR frame size) as
        ``calib/ir_flat_cold.png`` / ``calib/ir_flat_hot.png`` (``tarmac.scene.flat``)."""
        from tarmac.scene.flat import FLAT_FILES

        w, h = self.calib["ir"].image_size
        for name, img in zip(FLAT_FILES, frames):
            img = np.asarray(img)
            if img.shape != (h, w) or img.dtype != np.uint16:
                raise TarmacError(f"calib/{name}: must be uint16 {w}x{h} (got {img.dtype} {img.shape})")
            atomic_write_bytes(self.root / "calib" / name, encode_frame_png(img, "grey"))

    def write_occupancy_spec(self, spec, clearance_m: float) -> None:
        """``truth/occupancy/grid.yaml``: the grid of the occupancy truth (see ``tarmac.scene.occupancy``)."""
        from tarmac.scene.occupancy import write_grid_spec

        d = self.root / "truth" / OCCUPANCY_DIR
        d.mkdir(parents=True, exist_ok=True)
        write_grid_spec(d / "grid.yaml", spec, clearance_m)

    def write_occupancy(self, i: int, occupied) -> None:
        """``truth/occupancy/NNNNNN.png``: 8-bit, 255 where the cell is under an obstacle."""
        self.write_encoded(self.encode_occupancy(i, occupied))

    def encode_occupancy(self, i: int, occupied) -> list:
        """``[(path, bytes)]`` of :meth:`write_occupancy` (the folder is created)."""
        d = self.root / "truth" / OCCUPANCY_DIR
        d.mkdir(parents=True, exist_ok=True)
        return [(d / f"{i:06d}.png", encode_png(np.where(np.asarray(occupied, bool), 255, 0).astype(np.uint8)))]

    def _truth_jobs(self, cam, i, t):
        tdir = self.root / "truth" / cam
        tdir.mkdir(parents=True, exist_ok=True)
        jobs = []
        if t.get("obstacle") is not None:
            jobs.append((tdir / f"{i:06d}_obstacle.png", encode_frame_png, (_mask_u8(t["obstacle"]), "mask")))
        if t.get("ground") is not None:
            jobs.append((tdir / f"{i:06d}_ground.png", encode_frame_png, (_mask_u8(t["ground"]), "mask")))
        if t.get("object_id") is not None:
            jobs.append((tdir / f"{i:06d}_object.png", encode_frame_png,
                         (np.asarray(t["object_id"]).astype(np.uint16), "labels")))
        if t.get("depth") is not None:
            jobs.append((tdir / f"{i:06d}_depth.tiff", _encode_depth, (t["depth"],)))
        return jobs

    def write_groundtruth(self, times, poses) -> None:
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4)
        q = quat_from_matrix(poses[:, :3, :3])
        cols = [times, poses[:, 0, 3], poses[:, 1, 3], poses[:, 2, 3], q[:, 0], q[:, 1], q[:, 2], q[:, 3]]
        atomic_write_bytes(self.root / "groundtruth.csv", csv_bytes(GT_COLUMNS, cols, sep=" ", comment=True))

    def write_imu(self, imu) -> None:
        cols = [imu.t, *imu.gyro.T, *imu.accel.T]
        atomic_write_bytes(self.root / "imu.csv", csv_bytes(IMU_COLUMNS, cols))

    def write_odometry(self, odo) -> None:
        names, cols = list(ODOMETRY_COLUMNS), [odo.t, odo.speed, odo.yaw_rate]
        if odo.x is not None:
            names += list(ODOMETRY_POSE_COLUMNS)
            cols += [odo.x, odo.y, odo.yaw]
        atomic_write_bytes(self.root / "odometry.csv", csv_bytes(names, cols))

    def write_landmarks(self, landmarks: Landmarks) -> None:
        kinds = np.asarray(landmarks.kinds, dtype=str)
        if any(("," in k) or (" " in k) or not k for k in kinds):
            raise TarmacError("landmark kinds must be non-empty words without commas or spaces")
        ids = np.asarray(landmarks.ids).astype(np.int64).astype(str)
        cols = [ids, kinds, *np.asarray(landmarks.xyz, dtype=np.float64).T]
        atomic_write_bytes(self.root / "landmarks.csv", csv_bytes(LANDMARK_COLUMNS, cols))

    def write_meta(self, meta: dict) -> None:
        m = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "tarmac_version": __version__}
        m.update(meta)
        text = yaml.safe_dump(m, sort_keys=True, default_flow_style=False)
        atomic_write_bytes(self.root / "meta.yaml", text.encode())


def write_sequence(out_dir, *, calib: dict, T_vehicle_camera: dict, images: dict, truth: dict | None = None,
                   times=None, poses=None, imu=None, odometry=None, landmarks: Landmarks | None = None,
                   meta: dict | None = None, force: bool = False) -> Path:
    """Write a whole in-memory sequence.

    ``images[camera]`` is a list of frames; ``truth[camera]`` (optional) a list of per-frame dicts
    (see :meth:`SequenceWriter.write_frame`); ``times``/``poses`` give ``groundtruth.csv``.
    """
    w = SequenceWriter(out_dir, calib, T_vehicle_camera, force=force)
    counts = {c: len(images[c]) for c in w.cameras}
    if len(set(counts.values())) != 1:
        raise TarmacError("write_sequence: cameras have different frame counts: " + str(counts))
    n = counts[w.cameras[0]]
    for i in range(n):
        w.write_frame(i, {c: images[c][i] for c in w.cameras},
                      None if truth is None else {c: truth[c][i] for c in truth})
    if poses is not None:
        if times is None or len(times) != n or len(poses) != n:
            raise TarmacError("write_sequence: need one time and one pose per frame")
        w.write_groundtruth(times, poses)
    if imu is not None:
        w.write_imu(imu)
    if odometry is not None:
        w.write_odometry(odometry)
    if landmarks is not None:
        w.write_landmarks(landmarks)
    if meta is not None:
        w.write_meta(dict(meta, frames=n))
    return w.root

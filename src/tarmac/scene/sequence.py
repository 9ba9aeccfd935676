"""Sequence folders: the on-disk format of multispectral drives, its writer, validator and loader.

The format is described file by file in ``docs/scene.md`` (section *Sequence format*)::

    SEQ/
      ir/NNNNNN.png            16-bit single-channel LWIR frames, N = 0 .. n-1, no gaps
      vis/NNNNNN.png           8-bit visible frames (BGR colour or grey)
      calib/ir.yaml            OpenCV FileStorage camera file per camera folder present
      calib/vis.yaml
      extrinsics.yaml          T_vehicle_ir, T_vehicle_vis (4x4, camera -> vehicle), FileStorage
      groundtruth.csv          TUM: t x y z qx qy qz qw, vehicle in world, one row per frame
      odometry.csv             t,speed,yaw_rate[,x,y,yaw]
      imu.csv                  t,gx,gy,gz,ax,ay,az
      landmarks.csv            id,kind,x,y,z (world frame)
      truth/<cam>/NNNNNN_obstacle.png, _ground.png (uint8 0/255), _object.png (uint16 ids),
                 NNNNNN_depth.tiff (float32 metres along the optical axis, 0 = no surface;
                 deflate + floating-point predictor, exact; ``.npy`` also read)
      meta.yaml                generator settings (synthetic sequences)

At least one camera folder, its calibration and its extrinsics are required; everything else is
optional (a real drive has no ``truth/``), and :class:`SequenceReport` says what is present.
Every file present is checked: :func:`validate_sequence` raises :class:`~tarmac.errors.TarmacError`
naming the file and what is wrong with it.
"""

from __future__ import annotations

import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

from tarmac import __version__
from tarmac.calib.camfile import CameraCalibration, load_calibration, save_calibration
from tarmac.errors import TarmacError

FORMAT_NAME = "tarmac-sequence"
FORMAT_VERSION = 1
#: Camera folders the format knows, in the order they are listed.
CAMERAS = ("ir", "vis")
#: Per-frame truth files per camera: kind -> accepted extensions (the writer uses the first).
TRUTH_FILES = {
    "obstacle": (".png",),
    "ground": (".png",),
    "object": (".png",),
    "depth": (".tiff", ".npy"),
}
#: How depth TIFFs are written: deflate with the floating-point predictor (lossless, ~6x smaller
#: than raw float32 on these scenes; libtiff writes no time stamp, so files are reproducible).
DEPTH_TIFF_PARAMS = [cv2.IMWRITE_TIFF_COMPRESSION, cv2.IMWRITE_TIFF_COMPRESSION_ADOBE_DEFLATE,
                     cv2.IMWRITE_TIFF_PREDICTOR, cv2.IMWRITE_TIFF_PREDICTOR_FLOATINGPOINT,
                     cv2.IMWRITE_TIFF_COMPRESSION_LEVEL, 3]
GT_COLUMNS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
IMU_COLUMNS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
ODOMETRY_COLUMNS = ("t", "speed", "yaw_rate")
ODOMETRY_POSE_COLUMNS = ("x", "y", "yaw")
LANDMARK_COLUMNS = ("id", "kind", "x", "y", "z")
#: Everything a writer creates (and ``--force`` may remove) at the top of a sequence folder.
OWNED_ENTRIES = ("ir", "vis", "truth", "calib", "extrinsics.yaml", "groundtruth.csv", "odometry.csv",
                 "imu.csv", "landmarks.csv", "meta.yaml", "rig.yaml", "ir_poses.csv", "vis_poses.csv")

_FRAME_RE = re.compile(r"^(\d{6})\.png$")
_PNG_SIG = b"\x89PNG\r\n\x1a\n"
_PNG_IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"


# ---------------------------------------------------------------------------------------------
# rotations
# ---------------------------------------------------------------------------------------------
def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(qx, qy, qz, qw)`` (Hamilton, TUM order) of rotation matrices (..., 3, 3),
    with ``qw >= 0``."""
    R = np.asarray(R, dtype=np.float64)
    flat = R.reshape(-1, 3, 3)
    q = np.empty((flat.shape[0], 4))
    for i, m in enumerate(flat):
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            q[i] = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
        elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q[i] = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
        elif m[1, 1] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q[i] = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
        else:
            s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q[i] = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q.reshape(R.shape[:-2] + (4,))


def matrix_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions ``(qx, qy, qz, qw)`` (normalised first)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


# ---------------------------------------------------------------------------------------------
# small containers
# ---------------------------------------------------------------------------------------------
@dataclass
class Landmarks:
    """3-D points usable as landmarks (lights, markers, sign corners), world frame."""

    ids: np.ndarray  # (n,) int64
    kinds: list[str]
    xyz: np.ndarray  # (n, 3) m

    def __len__(self):
        return int(self.ids.size)


@dataclass
class FrameTruth:
    """Per-frame ground truth of one camera (any field may be None when its file is absent)."""

    obstacle: np.ndarray | None  # (H, W) bool
    ground: np.ndarray | None  # (H, W) bool
    depth: np.ndarray | None  # (H, W) float32 m along the optical axis, 0 = no surface
    object_id: np.ndarray | None  # (H, W) uint16, 0 = none


@dataclass
class SequenceReport:
    """What :func:`validate_sequence` found."""

    path: Path
    frames: int
    cameras: tuple[str, ...]
    image_size: dict  # camera -> (width, height)
    present: list[str] = field(default_factory=list)
    absent: list[str] = field(default_factory=list)
    decoded: bool = False

    def describe(self) -> str:
        sizes = ", ".join(f"{c} {w}x{h}" for c, (w, h) in self.image_size.items())
        lines = [f"{self.path}: {self.frames} frames, cameras: {sizes}",
                 "present: " + (", ".join(self.present) or "-"),
                 "absent (optional): " + (", ".join(self.absent) or "-"),
                 "frames " + ("decoded and checked" if self.decoded else "checked from their headers")]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# low-level readers with precise errors
# ---------------------------------------------------------------------------------------------
def _rel(root: Path, p: Path) -> str:
    try:
        return str(p.relative_to(root))
    except ValueError:
        return str(p)


def png_header(path: Path) -> tuple[int, int, int, int]:
    """``(width, height, bit_depth, colour_type)`` from a PNG's IHDR; checks that the file ends
    with the IEND chunk (a truncated file does not).  Raises TarmacError."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(33)
            if size >= 45:
                f.seek(size - 12)
                tail = f.read(12)
            else:
                tail = b""
    except OSError as exc:
        raise TarmacError(f"{path}: cannot be read ({exc.strerror})") from None
    if head[:8] != _PNG_SIG or head[12:16] != b"IHDR":
        raise TarmacError(f"{path}: not a PNG file ({size} bytes, bad signature)")
    if tail != _PNG_IEND:
        raise TarmacError(f"{path}: truncated PNG ({size} bytes, no IEND chunk at the end)")
    w = int.from_bytes(head[16:20], "big")
    h = int.from_bytes(head[20:24], "big")
    return w, h, head[24], head[25]


_PNG_KINDS = {
    # what: (allowed (bit depth, colour type) pairs, description)
    "ir": ({(16, 0)}, "16-bit single-channel"),
    "vis": ({(8, 0), (8, 2)}, "8-bit grey or colour"),
    "mask": ({(8, 0)}, "8-bit single-channel"),
    "object": ({(16, 0)}, "16-bit single-channel"),
}


def _check_png(path: Path, kind: str, size: tuple[int, int], root: Path, decode: bool):
    w, h, depth, ctype = png_header(path)
    allowed, desc = _PNG_KINDS[kind]
    if (depth, ctype) not in allowed:
        raise TarmacError(f"{_rel(root, path)}: expected a {desc} PNG, found bit depth {depth}, "
                          f"colour type {ctype}")
    if (w, h) != tuple(size):
        raise TarmacError(f"{_rel(root, path)}: image is {w}x{h}, the calibration says {size[0]}x{size[1]}")
    if decode:
        _decode_png(path, root)


def _decode_png(path: Path, root: Path) -> np.ndarray:
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise TarmacError(f"{_rel(root, path)}: cannot be read ({exc.strerror})") from None
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise TarmacError(f"{_rel(root, path)}: corrupt PNG (decoding failed)")
    return img


def _npy_header(path: Path, root: Path):
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(f)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(f)
            offset = f.tell()
    except (OSError, ValueError) as exc:
        raise TarmacError(f"{_rel(root, path)}: not a NumPy .npy file ({exc})") from None
    expected = offset + int(np.prod(shape)) * dtype.itemsize
    if size != expected:
        raise TarmacError(f"{_rel(root, path)}: truncated .npy ({size} bytes, expected {expected})")
    return shape, dtype


_TIFF_TYPES = {3: ("H", 2), 4: ("I", 4)}  # SHORT, LONG


def tiff_header(path: Path, root: Path | None = None) -> dict:
    """Tags of a TIFF's first image (width, height, bits, sample format, samples per pixel) from
    its header; checks that every strip/tile the file points to lies inside it (a truncated file
    fails).  Raises TarmacError."""
    import struct

    name = _rel(root, path) if root is not None else str(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TarmacError(f"{name}: cannot be read ({exc.strerror})") from None
    if len(data) < 8 or data[:4] not in (b"II*\x00", b"MM\x00*"):
        raise TarmacError(f"{name}: not a TIFF file ({len(data)} bytes, bad signature)")
    e = "<" if data[:2] == b"II" else ">"
    ifd = struct.unpack(e + "I", data[4:8])[0]
    if ifd + 2 > len(data):
        raise TarmacError(f"{name}: truncated TIFF (directory beyond the end of the file)")
    n = struct.unpack(e + "H", data[ifd:ifd + 2])[0]
    if ifd + 2 + 12 * n > len(data):
        raise TarmacError(f"{name}: truncated TIFF (directory beyond the end of the file)")
    tags = {}
    for k in range(n):
        tag, typ, count, value = struct.unpack(e + "HHII", data[ifd + 2 + 12 * k: ifd + 14 + 12 * k])
        if typ not in _TIFF_TYPES:
            continue
        fmt, size = _TIFF_TYPES[typ]
        if count * size <= 4:
            raw = data[ifd + 10 + 12 * k: ifd + 10 + 12 * k + count * size]
        else:
            if value + count * size > len(data):
                raise TarmacError(f"{name}: truncated TIFF (tag {tag} data beyond the end of the file)")
            raw = data[value:value + count * size]
        tags[tag] = struct.unpack(e + fmt * count, raw)
    for off_tag, len_tag in ((273, 279), (324, 325)):  # strips, tiles
        if off_tag in tags and len_tag in tags:
            end = max(o + c for o, c in zip(tags[off_tag], tags[len_tag]))
            if end > len(data):
                raise TarmacError(f"{name}: truncated TIFF ({len(data)} bytes, image data runs to {end})")
    try:
        return {"width": tags[256][0], "height": tags[257][0], "bits": tags.get(258, (1,))[0],
                "format": tags.get(339, (1,))[0], "channels": tags.get(277, (1,))[0]}
    except KeyError:
        raise TarmacError(f"{name}: TIFF without image width/height tags") from None


def _check_depth(path: Path, size, root: Path, decode: bool):
    if path.suffix == ".npy":
        shape, dtype = _npy_header(path, root)
        ok = dtype == np.float32 and shape == (size[1], size[0])
        found = f"{dtype} {'x'.join(map(str, shape))}"
    else:
        t = tiff_header(path, root)
        ok = t["bits"] == 32 and t["format"] == 3 and t["channels"] == 1 and (t["width"], t["height"]) == tuple(size)
        kind = "float" if t["format"] == 3 else ("int" if t["format"] == 2 else "uint")
        found = f"{t['channels']}-channel {kind}{t['bits']} {t['height']}x{t['width']}"
    if not ok:
        raise TarmacError(f"{_rel(root, path)}: depth must be single-channel float32 {size[1]}x{size[0]} "
                          f"(rows x cols), found {found}")
    if decode:
        d = read_depth(path, root)
        if not np.all(np.isfinite(d)) or np.any(d < 0):
            raise TarmacError(f"{_rel(root, path)}: depth has negative or non-finite values")


def read_depth(path: Path, root: Path | None = None) -> np.ndarray:
    """Depth map (float32) from a ``.tiff`` or ``.npy`` truth file."""
    name = _rel(root, path) if root is not None else str(path)
    if path.suffix == ".npy":
        try:
            d = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise TarmacError(f"{name}: corrupt .npy ({exc})") from None
    else:
        d = cv2.imdecode(np.fromfile(path, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
        if d is None:
            raise TarmacError(f"{name}: corrupt TIFF (decoding failed)")
    if d.dtype != np.float32 or d.ndim != 2:
        raise TarmacError(f"{name}: depth must be single-channel float32 (found {d.dtype} {d.shape})")
    return d


def _truth_file(tdir: Path, i: int, kind: str) -> Path | None:
    for ext in TRUTH_FILES[kind]:
        p = tdir / f"{i:06d}_{kind}{ext}"
        if p.is_file():
            return p
    return None


def _split(line: str) -> list[str]:
    line = line.strip()
    return [c.strip() for c in line.split(",")] if "," in line else line.split()


def _read_table(path: Path, root: Path, required, optional=(), *, text_columns=(), header=True):
    """Read a CSV (comma or whitespace separated, ``#`` comments) with named columns.

    Returns ``dict column -> array`` (float64, or list of str for ``text_columns``).  With
    ``header=False`` (TUM) the columns are ``required`` in order and a ``#`` header is optional.
    """
    name = _rel(root, path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise TarmacError(f"{name}: cannot be read ({exc})") from None
    lines = [(n + 1, ln) for n, ln in enumerate(text.splitlines()) if ln.strip()]
    if header:
        if not lines:
            raise TarmacError(f"{name}: empty file (expected a header: {','.join(required)})")
        cols = [c.lstrip("#").strip() for c in _split(lines[0][1].lstrip("#"))]
        body = [(n, ln) for n, ln in lines[1:] if not ln.lstrip().startswith("#")]
        missing = [c for c in required if c not in cols]
        if missing:
            raise TarmacError(f"{name}: column(s) {', '.join(missing)} missing from the header "
                              f"(found: {', '.join(cols)}; expected: {', '.join(required)})")
        unknown = [c for c in cols if c not in required and c not in optional]
        if unknown:
            raise TarmacError(f"{name}: unknown column(s) {', '.join(unknown)} "
                              f"(known: {', '.join(tuple(required) + tuple(optional))})")
        if len(set(cols)) != len(cols):
            raise TarmacError(f"{name}: duplicate column names in the header")
    else:
        cols = list(required)
        body = [(n, ln) for n, ln in lines if not ln.lstrip().startswith("#")]
    rows = []
    for n, ln in body:
        vals = _split(ln)
        if len(vals) != len(cols):
            raise TarmacError(f"{name} line {n}: {len(vals)} values, expected {len(cols)} "
                              f"({' '.join(cols)})")
        rows.append((n, vals))
    out = {}
    for j, c in enumerate(cols):
        if c in text_columns:
            out[c] = [v[j] for _, v in rows]
            continue
        col = np.empty(len(rows))
        for i, (n, v) in enumerate(rows):
            try:
                col[i] = float(v[j])
            except ValueError:
                raise TarmacError(f"{name} line {n}: column '{c}' is not a number ({v[j]!r})") from None
            if not np.isfinite(col[i]):
                raise TarmacError(f"{name} line {n}: column '{c}' is not finite ({v[j]!r})")
        out[c] = col
    if "t" in out and out["t"].size > 1:
        d = np.diff(out["t"])
        if np.any(d <= 0):
            i = int(np.nonzero(d <= 0)[0][0])
            raise TarmacError(f"{name} line {body[i + 1][0]}: time {out['t'][i + 1]!r} does not increase "
                              f"(previous {out['t'][i]!r})")
    out["_rows"] = len(rows)
    return out


def _frame_indices(folder: Path, root: Path) -> list[int]:
    idx = []
    for p in folder.iterdir():
        if p.name.endswith(".tmp"):
            raise TarmacError(f"{_rel(root, p)}: left-over temporary file (an interrupted write?)")
        m = _FRAME_RE.match(p.name)
        if m:
            idx.append(int(m.group(1)))
    idx.sort()
    return idx


def _check_numbering(cam: str, idx: list[int], root: Path):
    if not idx:
        raise TarmacError(f"{cam}/ holds no frames (expected {cam}/000000.png, {cam}/000001.png, ...)")
    expected = set(range(idx[-1] + 1))
    gaps = sorted(expected - set(idx))
    if gaps:
        shown = ", ".join(f"{cam}/{g:06d}.png" for g in gaps[:5]) + (" ..." if len(gaps) > 5 else "")
        raise TarmacError(f"frame numbering gap: {shown} missing ({len(gaps)} of {idx[-1] + 1}; "
                          f"frames must run from 000000 without gaps)")


def _load_extrinsics(path: Path, root: Path, cameras) -> dict:
    name = _rel(root, path)
    if not path.is_file():
        raise TarmacError(f"{name} is missing (camera-to-vehicle transforms T_vehicle_<camera>)")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise TarmacError(f"{name}: not OpenCV FileStorage YAML ({exc.msg.strip()})") from None
    if not fs.isOpened():
        raise TarmacError(f"{name}: could not be opened as OpenCV FileStorage")
    out = {}
    try:
        for cam in cameras:
            node = fs.getNode(f"T_vehicle_{cam}")
            if node.empty():
                raise TarmacError(f"{name}: node 'T_vehicle_{cam}' is missing")
            m = node.mat()
            if m is None or m.size != 16:
                raise TarmacError(f"{name}: node 'T_vehicle_{cam}' must be a 4x4 matrix")
            T = np.asarray(m, dtype=np.float64).reshape(4, 4)
            R = T[:3, :3]
            if (not np.all(np.isfinite(T)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-6
                    or abs(np.linalg.det(R) - 1) > 1e-6 or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9):
                raise TarmacError(f"{name}: 'T_vehicle_{cam}' is not a rigid transform "
                                  f"(rotation block not orthonormal or last row not 0 0 0 1)")
            out[cam] = T
    finally:
        fs.release()
    return out


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------
def _scan(path, decode: str, progress: bool = False):
    """Validate the folder; returns (report, parsed parts) for the loader."""
    from tqdm import tqdm

    def frames_of(desc):
        return tqdm(range(n), desc=desc, unit="frame", disable=not progress or n < 2, leave=False)

    root = Path(path)
    if not root.exists():
        raise TarmacError(f"sequence folder {root} does not exist")
    if not root.is_dir():
        raise TarmacError(f"{root} is not a folder (a sequence is a folder holding ir/ and/or vis/)")
    cameras = tuple(c for c in CAMERAS if (root / c).is_dir())
    if not cameras:
        raise TarmacError(f"{root}: no camera folder (expected ir/ and/or vis/ with NNNNNN.png frames)")
    present, absent = [], []
    calib, sizes, frames = {}, {}, {}
    for cam in cameras:
        frames[cam] = _frame_indices(root / cam, root)
        _check_numbering(cam, frames[cam], root)
        cpath = root / "calib" / f"{cam}.yaml"
        if not cpath.is_file():
            raise TarmacError(f"calib/{cam}.yaml is missing (one OpenCV FileStorage camera file per camera folder)")
        calib[cam] = load_calibration(cpath)
        sizes[cam] = calib[cam].image_size
        present += [f"{cam}/", f"calib/{cam}.yaml"]
    counts = {cam: len(f) for cam, f in frames.items()}
    if len(set(counts.values())) != 1:
        raise TarmacError("frame count mismatch between cameras: "
                          + ", ".join(f"{c}/ has {n}" for c, n in counts.items()))
    n = counts[cameras[0]]
    extr = _load_extrinsics(root / "extrinsics.yaml", root, cameras)
    present.append("extrinsics.yaml")

    # Frames: header checks of every file; decoding of all (decode="all") or the first ("first").
    for cam in cameras:
        for i in frames_of(f"checking {cam}/"):
            full = decode == "all" or (decode == "first" and i == 0)
            _check_png(root / cam / f"{i:06d}.png", cam, sizes[cam], root, full)

    parts = {"calib": calib, "extrinsics": extr, "cameras": cameras, "frames": n}

    gt_path = root / "groundtruth.csv"
    if gt_path.is_file():
        gt = _read_table(gt_path, root, GT_COLUMNS, header=False)
        if gt["_rows"] != n:
            hint = ""
            if gt["_rows"] > n and (root / "meta.yaml").is_file():
                hint = "; an interrupted 'tarmac scene'? run it again with --force"
            raise TarmacError(f"groundtruth.csv has {gt['_rows']} poses but the sequence has {n} frames "
                              f"(one TUM row per frame){hint}")
        q = np.column_stack([gt[c] for c in ("qx", "qy", "qz", "qw")])
        bad = np.nonzero(np.abs(np.linalg.norm(q, axis=1) - 1.0) > 1e-3)[0]
        if bad.size:
            raise TarmacError(f"groundtruth.csv pose {bad[0]}: quaternion norm is {np.linalg.norm(q[bad[0]]):.6f}, not 1")
        parts["groundtruth"] = gt
        present.append("groundtruth.csv")
    else:
        absent.append("groundtruth.csv")

    for fname, req, opt, key in (("imu.csv", IMU_COLUMNS, (), "imu"),
                                 ("odometry.csv", ODOMETRY_COLUMNS, ODOMETRY_POSE_COLUMNS, "odometry")):
        p = root / fname
        if p.is_file():
            tab = _read_table(p, root, req, opt)
            if tab["_rows"] == 0:
                raise TarmacError(f"{fname}: no data rows")
            if key == "odometry":
                have = [c for c in ODOMETRY_POSE_COLUMNS if c in tab]
                if have and len(have) != 3:
                    raise TarmacError(f"odometry.csv: the pose columns x, y, yaw come together (found only {', '.join(have)})")
            parts[key] = tab
            present.append(fname)
        else:
            absent.append(fname)

    p = root / "landmarks.csv"
    if p.is_file():
        tab = _read_table(p, root, LANDMARK_COLUMNS, text_columns=("kind",))
        ids = tab["id"]
        if np.any(ids != np.round(ids)):
            raise TarmacError("landmarks.csv: ids must be integers")
        if np.unique(ids).size != ids.size:
            raise TarmacError("landmarks.csv: duplicate landmark ids")
        parts["landmarks"] = tab
        present.append("landmarks.csv")
    else:
        absent.append("landmarks.csv")

    truth_dir = root / "truth"
    for cam in cameras:
        tdir = truth_dir / cam
        if not tdir.is_dir():
            absent.append(f"truth/{cam}/")
            continue
        for p in tdir.iterdir():
            if p.name.endswith(".tmp"):
                raise TarmacError(f"{_rel(root, p)}: left-over temporary file (an interrupted write?)")
        kinds = [k for k in TRUTH_FILES if _truth_file(tdir, 0, k) is not None]
        if not kinds:
            raise TarmacError(f"truth/{cam}/ holds no truth files (expected 000000_obstacle.png, ...)")
        for i in frames_of(f"checking truth/{cam}/"):
            full = decode == "all" or (decode == "first" and i == 0)
            for k in kinds:
                f = _truth_file(tdir, i, k)
                if f is None:
                    missing = tdir / f"{i:06d}_{k}{_truth_file(tdir, 0, k).suffix}"
                    raise TarmacError(f"{_rel(root, missing)} is missing (truth/{cam}/ has {k} files for other frames)")
                if k == "depth":
                    _check_depth(f, sizes[cam], root, full)
                else:
                    _check_png(f, "object" if k == "object" else "mask", sizes[cam], root, full)
        present.append(f"truth/{cam}/ ({', '.join(kinds)})")

    p = root / "meta.yaml"
    meta = {}
    if p.is_file():
        try:
            meta = yaml.safe_load(p.read_text()) or {}
        except yaml.YAMLError as exc:
            raise TarmacError(f"meta.yaml: not valid YAML ({str(exc).splitlines()[0]})") from None
        if not isinstance(meta, dict):
            raise TarmacError("meta.yaml: expected a mapping of settings")
        if "frames" in meta and meta["frames"] != n:
            raise TarmacError(f"meta.yaml says {meta['frames']} frames but the folders hold {n}")
        present.append("meta.yaml")
    else:
        absent.append("meta.yaml")
    parts["meta"] = meta

    report = SequenceReport(root, n, cameras, dict(sizes), present, absent, decoded=decode == "all")
    return report, parts


def validate_sequence(path, *, decode: str = "all", progress: bool = False) -> SequenceReport:
    """Check every file of a sequence folder; raise TarmacError naming the first problem.

    Parameters
    ----------
    decode : "all" | "first" | "none"
        Which frames are fully decoded. Every PNG is always checked from its header (size, bit
        depth, channels) and its end (IEND chunk, so truncation is caught), every depth TIFF from
        its tags and strip table (truncation caught) and every ``.npy`` from its header and
        length; decoding also catches corrupted data inside a file.
    progress : show tqdm bars (stderr) while the frames are checked
    """
    if decode not in ("all", "first", "none"):
        raise ValueError("decode must be 'all', 'first' or 'none'")
    return _scan(path, decode, progress)[0]


# ---------------------------------------------------------------------------------------------
# loader
# ---------------------------------------------------------------------------------------------
class Sequence:
    """A validated sequence folder; frames and truth are read on demand.

    Attributes
    ----------
    path, cameras, report
    times : (n,) frame times in s (from ``groundtruth.csv``; else ``i / meta fps``; else None)
    poses : (n, 4, 4) ``T_world_vehicle`` or None
    calib : camera -> :class:`CameraCalibration`
    T_vehicle_camera : camera -> 4x4 (camera -> vehicle)
    imu : :class:`~tarmac.scene.imu.ImuData` or None
    odometry : :class:`~tarmac.scene.imu.OdometryData` or None
    landmarks : :class:`Landmarks` or None
    meta : dict (empty for real sequences)
    """

    def __init__(self, path, *, decode: str = "first", progress: bool = False):
        from tarmac.scene.imu import ImuData, OdometryData

        self.report, parts = _scan(path, decode, progress)
        self.path = self.report.path
        self.cameras = parts["cameras"]
        self.calib = parts["calib"]
        self.T_vehicle_camera = parts["extrinsics"]
        self.meta = parts["meta"]
        self._n = parts["frames"]
        gt = parts.get("groundtruth")
        if gt is not None:
            q = np.column_stack([gt[c] for c in ("qx", "qy", "qz", "qw")])
            T = np.zeros((self._n, 4, 4))
            T[:, :3, :3] = matrix_from_quat(q)
            T[:, :3, 3] = np.column_stack([gt["x"], gt["y"], gt["z"]])
            T[:, 3, 3] = 1.0
            self.poses = T
            self.times = gt["t"]
        else:
            self.poses = None
            fps = self.meta.get("fps")
            self.times = np.arange(self._n) / float(fps) if fps else None
        imu = parts.get("imu")
        self.imu = None if imu is None else ImuData(
            t=imu["t"], gyro=np.column_stack([imu[c] for c in ("gx", "gy", "gz")]),
            accel=np.column_stack([imu[c] for c in ("ax", "ay", "az")]))
        od = parts.get("odometry")
        self.odometry = None if od is None else OdometryData(
            t=od["t"], speed=od["speed"], yaw_rate=od["yaw_rate"], x=od.get("x"), y=od.get("y"), yaw=od.get("yaw"))
        lm = parts.get("landmarks")
        self.landmarks = None if lm is None else Landmarks(
            ids=lm["id"].astype(np.int64), kinds=list(lm["kind"]),
            xyz=np.column_stack([lm["x"], lm["y"], lm["z"]]))

    def __len__(self):
        return self._n

    def _index(self, i) -> int:
        i = int(i)
        if not 0 <= i < self._n:
            raise TarmacError(f"{self.path}: frame {i} out of range (0 .. {self._n - 1})")
        return i

    def image(self, camera: str, i: int) -> np.ndarray:
        """Frame ``i`` of ``camera`` as stored: IR uint16 (H, W); visible uint8 (H, W, 3) BGR or (H, W)."""
        if camera not in self.cameras:
            raise TarmacError(f"{self.path}: no {camera}/ camera in this sequence (has: {', '.join(self.cameras)})")
        i = self._index(i)
        p = self.path / camera / f"{i:06d}.png"
        img = _decode_png(p, self.path)
        cal = self.calib[camera]
        if img.shape[1] != cal.width or img.shape[0] != cal.height:
            raise TarmacError(f"{camera}/{i:06d}.png: image is {img.shape[1]}x{img.shape[0]}, "
                              f"the calibration says {cal.width}x{cal.height}")
        return img

    def ir(self, i: int) -> np.ndarray:
        return self.image("ir", i)

    def vis(self, i: int) -> np.ndarray:
        return self.image("vis", i)

    def has_truth(self, camera: str = "vis") -> bool:
        return (self.path / "truth" / camera).is_dir()

    def truth(self, i: int, camera: str = "vis") -> FrameTruth:
        """Per-frame ground truth of ``camera``; raises TarmacError if the sequence has none."""
        i = self._index(i)
        tdir = self.path / "truth" / camera
        if not tdir.is_dir():
            raise TarmacError(f"{self.path}: no ground truth for camera {camera} (truth/{camera}/ absent)")

        def png(kind):
            p = tdir / f"{i:06d}_{kind}.png"
            return _decode_png(p, self.path) if p.is_file() else None

        obst, ground, obj = png("obstacle"), png("ground"), png("object")
        dp = _truth_file(tdir, i, "depth")
        depth = read_depth(dp, self.path) if dp is not None else None
        return FrameTruth(obstacle=None if obst is None else obst > 0,
                          ground=None if ground is None else ground > 0,
                          depth=depth, object_id=obj)

    def camera_pose(self, camera: str, i: int) -> np.ndarray:
        """``T_world_camera`` of frame ``i`` (needs ``groundtruth.csv``)."""
        if self.poses is None:
            raise TarmacError(f"{self.path}: no groundtruth.csv, camera poses unknown")
        return self.poses[self._index(i)] @ self.T_vehicle_camera[camera]


def load_sequence(path, *, decode: str = "first", progress: bool = False) -> Sequence:
    """Validate (every file's header and length; decode the first frame by default) and open a
    sequence folder.  Raises TarmacError with the file and the problem."""
    if decode not in ("all", "first", "none"):
        raise ValueError("decode must be 'all', 'first' or 'none'")
    return Sequence(path, decode=decode, progress=progress)


# ---------------------------------------------------------------------------------------------
# writer
# ---------------------------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a hidden temporary file and a rename, so a reader never
    sees a half-written file (an interrupted run leaves only ``.NAME.tmp``)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def encode_png(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise TarmacError("PNG encoding failed")
    return buf.tobytes()


def _fmt(x) -> str:
    """Shortest text that reads back to the same float64 (deterministic, exact)."""
    return repr(float(x))


def _csv(header, columns, *, sep=",", comment=False) -> bytes:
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
        ``object_id`` (uint16), ``depth`` (float32 m, 0 = no surface)."""
        for cam in self.cameras:
            img = np.asarray(images[cam])
            w, h = self.calib[cam].image_size
            if img.shape[:2] != (h, w):
                raise TarmacError(f"{cam} frame {i}: image is {img.shape[1]}x{img.shape[0]}, calibration {w}x{h}")
            if cam == "ir" and (img.dtype != np.uint16 or img.ndim != 2):
                raise TarmacError(f"ir frame {i}: must be uint16 single-channel (got {img.dtype} {img.shape})")
            if cam == "vis" and img.dtype != np.uint8:
                raise TarmacError(f"vis frame {i}: must be uint8 (got {img.dtype})")
            if truth and cam in truth:
                self._write_truth(cam, i, truth[cam])
            atomic_write_bytes(self.root / cam / f"{i:06d}.png", encode_png(img))

    def _write_truth(self, cam, i, t):
        tdir = self.root / "truth" / cam
        tdir.mkdir(parents=True, exist_ok=True)
        if t.get("obstacle") is not None:
            atomic_write_bytes(tdir / f"{i:06d}_obstacle.png", encode_png(np.where(t["obstacle"], 255, 0).astype(np.uint8)))
        if t.get("ground") is not None:
            atomic_write_bytes(tdir / f"{i:06d}_ground.png", encode_png(np.where(t["ground"], 255, 0).astype(np.uint8)))
        if t.get("object_id") is not None:
            atomic_write_bytes(tdir / f"{i:06d}_object.png", encode_png(np.asarray(t["object_id"]).astype(np.uint16)))
        if t.get("depth") is not None:
            d = np.asarray(t["depth"], dtype=np.float32)
            d = np.where(np.isfinite(d) & (d > 0), d, np.float32(0.0)).astype(np.float32)
            ok, buf = cv2.imencode(".tiff", d, DEPTH_TIFF_PARAMS)
            if not ok:
                raise TarmacError("TIFF encoding of the depth map failed")
            atomic_write_bytes(tdir / f"{i:06d}_depth.tiff", buf.tobytes())

    def write_groundtruth(self, times, poses) -> None:
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4)
        q = quat_from_matrix(poses[:, :3, :3])
        cols = [times, poses[:, 0, 3], poses[:, 1, 3], poses[:, 2, 3], q[:, 0], q[:, 1], q[:, 2], q[:, 3]]
        atomic_write_bytes(self.root / "groundtruth.csv", _csv(GT_COLUMNS, cols, sep=" ", comment=True))

    def write_imu(self, imu) -> None:
        cols = [imu.t, *imu.gyro.T, *imu.accel.T]
        atomic_write_bytes(self.root / "imu.csv", _csv(IMU_COLUMNS, cols))

    def write_odometry(self, odo) -> None:
        names, cols = list(ODOMETRY_COLUMNS), [odo.t, odo.speed, odo.yaw_rate]
        if odo.x is not None:
            names += list(ODOMETRY_POSE_COLUMNS)
            cols += [odo.x, odo.y, odo.yaw]
        atomic_write_bytes(self.root / "odometry.csv", _csv(names, cols))

    def write_landmarks(self, landmarks: Landmarks) -> None:
        kinds = np.asarray(landmarks.kinds, dtype=str)
        if any(("," in k) or (" " in k) or not k for k in kinds):
            raise TarmacError("landmark kinds must be non-empty words without commas or spaces")
        ids = np.asarray(landmarks.ids).astype(np.int64).astype(str)
        cols = [ids, kinds, *np.asarray(landmarks.xyz, dtype=np.float64).T]
        atomic_write_bytes(self.root / "landmarks.csv", _csv(LANDMARK_COLUMNS, cols))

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

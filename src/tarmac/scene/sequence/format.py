"""Names, file kinds, columns and result containers of the sequence format."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np


FORMAT_NAME = "tarmac-sequence"
FORMAT_VERSION = 1
#: Camera folders the format knows, in the order they are listed.
CAMERAS = ("ir", "vis", "vis_right",  # vis_right: optional second visible camera (stereo)
           "belt_front", "belt_rear", "belt_left", "belt_right")  # the camera belt (tarmac scene --rig belt)
#: The visible (8-bit) cameras among them.
VIS_CAMERAS = tuple(c for c in CAMERAS if c != "ir")
#: Folder of the per-frame ground-truth occupancy grids (``truth/occupancy/NNNNNN.png`` + ``grid.yaml``).
OCCUPANCY_DIR = "occupancy"
#: Per-frame truth files per camera: kind -> accepted extensions (the writer uses the first).
TRUTH_FILES = {
    "obstacle": (".png",),
    "ground": (".png",),
    "object": (".png",),
    "depth": (".tiff", ".npy"),
}
#: How depth TIFFs are stored: deflate with the floating-point predictor (lossless, ~6x smaller
#: than raw float32 on these scenes), as libtiff writes them with these OpenCV flags; the
#: sequence writer encodes the same layout itself (``writer._encode_depth``, faster), with no
#: time stamp, so files are reproducible.
DEPTH_TIFF_PARAMS = [cv2.IMWRITE_TIFF_COMPRESSION, cv2.IMWRITE_TIFF_COMPRESSION_ADOBE_DEFLATE,
                     cv2.IMWRITE_TIFF_PREDICTOR, cv2.IMWRITE_TIFF_PREDICTOR_FLOATINGPOINT,
                     cv2.IMWRITE_TIFF_COMPRESSION_LEVEL, 3]
GT_COLUMNS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
IMU_COLUMNS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
ODOMETRY_COLUMNS = ("t", "speed", "yaw_rate")
ODOMETRY_POSE_COLUMNS = ("x", "y", "yaw")
LANDMARK_COLUMNS = ("id", "kind", "x", "y", "z")
#: Everything a writer creates (and ``--force`` may remove) at the top of a sequence folder.
OWNED_ENTRIES = ("ir", "vis", "vis_right", "belt_front", "belt_rear", "belt_left", "belt_right", "truth", "calib", "extrinsics.yaml", "groundtruth.csv", "odometry.csv",
                 "imu.csv", "landmarks.csv", "meta.yaml", "rig.yaml", "ir_poses.csv", "vis_poses.csv")

FRAME_RE = re.compile(r"^(\d{6})\.png$")
PNG_SIG = b"\x89PNG\r\n\x1a\n"
PNG_IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"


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

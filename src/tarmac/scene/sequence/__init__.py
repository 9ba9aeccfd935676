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

from tarmac.scene.sequence.format import (
    CAMERAS, DEPTH_TIFF_PARAMS, FORMAT_NAME, FORMAT_VERSION, GT_COLUMNS, IMU_COLUMNS,
    LANDMARK_COLUMNS, ODOMETRY_COLUMNS, ODOMETRY_POSE_COLUMNS, OWNED_ENTRIES, TRUTH_FILES,
    FrameTruth, Landmarks, SequenceReport,
)
from tarmac.scene.sequence.quaternions import matrix_from_quat, quat_from_matrix
from tarmac.scene.sequence.files import png_header, read_depth, tiff_header
from tarmac.scene.sequence.validate import validate_sequence
from tarmac.scene.sequence.reader import Sequence, load_sequence
from tarmac.scene.sequence.writer import (
    SequenceWriter, atomic_write_bytes, csv_bytes, encode_png, prepare_output_dir, write_sequence,
)

# The public API; the modules' other functions are for each other.
__all__ = [
    "CAMERAS", "DEPTH_TIFF_PARAMS", "FORMAT_NAME", "FORMAT_VERSION", "FrameTruth",
    "GT_COLUMNS", "IMU_COLUMNS", "LANDMARK_COLUMNS", "Landmarks", "ODOMETRY_COLUMNS",
    "ODOMETRY_POSE_COLUMNS", "OWNED_ENTRIES", "Sequence", "SequenceReport", "TRUTH_FILES",
    "load_sequence", "matrix_from_quat", "png_header", "quat_from_matrix", "read_depth",
    "tiff_header", "validate_sequence",
    "SequenceWriter", "atomic_write_bytes", "csv_bytes", "encode_png", "prepare_output_dir",
    "write_sequence",
]

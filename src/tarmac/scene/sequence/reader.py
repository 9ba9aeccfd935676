"""Loading a validated sequence folder (:class:`Sequence`, :func:`load_sequence`)."""

from __future__ import annotations


import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.sequence.format import FrameTruth, Landmarks
from tarmac.scene.sequence.quaternions import matrix_from_quat
from tarmac.scene.sequence.files import decode_png, read_depth, truth_file
from tarmac.scene.sequence.validate import scan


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

        self.report, parts = scan(path, decode, progress)
        self.path = self.report.path
        self.cameras = parts["cameras"]
        self.calib = parts["calib"]
        self.T_vehicle_camera = parts["extrinsics"]
        self.meta = parts["meta"]
        #: :class:`~tarmac.scene.occupancy.GridSpec` of ``truth/occupancy/`` (None: no occupancy truth)
        self.occupancy_spec = parts.get("occupancy_spec")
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

    def image(self, camera: str, i: int, *, rgb: bool = False, out: np.ndarray | None = None) -> np.ndarray:
        """Frame ``i`` of ``camera`` as stored: IR uint16 (H, W); visible uint8 (H, W, 3) BGR or (H, W).
        ``rgb``: a colour frame in RGB order; ``out``: filled and returned when it has the
        frame's shape and dtype (``files.decode_png``), else a new array is returned."""
        if camera not in self.cameras:
            raise TarmacError(f"{self.path}: no {camera}/ camera in this sequence (has: {', '.join(self.cameras)})")
        i = self._index(i)
        p = self.path / camera / f"{i:06d}.png"
        img = decode_png(p, self.path, rgb=rgb, out=out)
        cal = self.calib[camera]
        if img.shape[1] != cal.width or img.shape[0] != cal.height:
            raise TarmacError(f"{camera}/{i:06d}.png: image is {img.shape[1]}x{img.shape[0]}, "
                              f"the calibration says {cal.width}x{cal.height}")
        return img

    def ir(self, i: int) -> np.ndarray:
        return self.image("ir", i)

    def vis(self, i: int) -> np.ndarray:
        return self.image("vis", i)

    def ir_flat(self):
        """The IR camera's flat-field frames ``(cold, hot)`` (uint16, ``calib/ir_flat_*.png``,
        ``tarmac.scene.flat``), or None when the sequence has none."""
        from tarmac.scene.flat import FLAT_FILES

        paths = [self.path / "calib" / n for n in FLAT_FILES]
        if "ir" not in self.cameras or not all(p.is_file() for p in paths):
            return None
        cal = self.calib["ir"]
        out = []
        for p in paths:
            img = decode_png(p, self.path)
            if img.shape != (cal.height, cal.width) or img.dtype != np.uint16:
                raise TarmacError(f"calib/{p.name}: must be uint16 {cal.width}x{cal.height} "
                                  f"(got {img.dtype} {img.shape[1::-1]})")
            out.append(img)
        return tuple(out)

    def vis_right(self, i: int) -> np.ndarray:
        """Frame ``i`` of the optional right visible camera (stereo sequences)."""
        return self.image("vis_right", i)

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
            return decode_png(p, self.path) if p.is_file() else None

        obst, ground, obj = png("obstacle"), png("ground"), png("object")
        dp = truth_file(tdir, i, "depth")
        depth = read_depth(dp, self.path) if dp is not None else None
        return FrameTruth(obstacle=None if obst is None else obst > 0,
                          ground=None if ground is None else ground > 0,
                          depth=depth, object_id=obj)

    def occupancy(self, i: int) -> np.ndarray:
        """Ground-truth occupancy grid of frame ``i`` (bool (rows, cols), vehicle frame,
        grid ``occupancy_spec``); raises TarmacError if the sequence has none."""
        i = self._index(i)
        if self.occupancy_spec is None:
            raise TarmacError(f"{self.path}: no occupancy truth (truth/occupancy/ absent)")
        return decode_png(self.path / "truth" / "occupancy" / f"{i:06d}.png", self.path) > 0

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

"""Validation of a whole sequence folder (:func:`validate_sequence`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from tarmac.calib.camfile import load_calibration
from tarmac.errors import TarmacError
from tarmac.scene.sequence.format import (
    CAMERAS, GT_COLUMNS, IMU_COLUMNS, OCCUPANCY_DIR, LANDMARK_COLUMNS, ODOMETRY_COLUMNS,
    ODOMETRY_POSE_COLUMNS, SequenceReport, TRUTH_FILES,
)
from tarmac.scene.sequence.files import (
    check_depth, check_numbering, check_png, frame_indices, load_extrinsics, read_table,
    rel, truth_file,
)


def scan(path, decode: str, progress: bool = False):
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
        frames[cam] = frame_indices(root / cam, root)
        check_numbering(cam, frames[cam], root)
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
    extr = load_extrinsics(root / "extrinsics.yaml", root, cameras)
    present.append("extrinsics.yaml")

    # Frames: header checks of every file; decoding of all (decode="all") or the first ("first").
    for cam in cameras:
        for i in frames_of(f"checking {cam}/"):
            full = decode == "all" or (decode == "first" and i == 0)
            check_png(root / cam / f"{i:06d}.png", cam, sizes[cam], root, full)

    parts = {"calib": calib, "extrinsics": extr, "cameras": cameras, "frames": n}

    gt_path = root / "groundtruth.csv"
    if gt_path.is_file():
        gt = read_table(gt_path, root, GT_COLUMNS, header=False)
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
            tab = read_table(p, root, req, opt)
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
        tab = read_table(p, root, LANDMARK_COLUMNS, text_columns=("kind",))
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
                raise TarmacError(f"{rel(root, p)}: left-over temporary file (an interrupted write?)")
        kinds = [k for k in TRUTH_FILES if truth_file(tdir, 0, k) is not None]
        if not kinds:
            raise TarmacError(f"truth/{cam}/ holds no truth files (expected 000000_obstacle.png, ...)")
        for i in frames_of(f"checking truth/{cam}/"):
            full = decode == "all" or (decode == "first" and i == 0)
            for k in kinds:
                f = truth_file(tdir, i, k)
                if f is None:
                    missing = tdir / f"{i:06d}_{k}{truth_file(tdir, 0, k).suffix}"
                    raise TarmacError(f"{rel(root, missing)} is missing (truth/{cam}/ has {k} files for other frames)")
                if k == "depth":
                    check_depth(f, sizes[cam], root, full)
                else:
                    check_png(f, "object" if k == "object" else "mask", sizes[cam], root, full)
        present.append(f"truth/{cam}/ ({', '.join(kinds)})")

    odir = truth_dir / OCCUPANCY_DIR
    if odir.is_dir():
        from tarmac.scene.occupancy import read_grid_spec

        spec = read_grid_spec(odir / "grid.yaml")
        for p in odir.iterdir():
            if p.name.endswith(".tmp"):
                raise TarmacError(f"{rel(root, p)}: left-over temporary file (an interrupted write?)")
        for i in frames_of("checking truth/occupancy/"):
            f = odir / f"{i:06d}.png"
            if not f.is_file():
                raise TarmacError(f"{rel(root, f)} is missing (one occupancy grid per frame)")
            check_png(f, "mask", (spec.cols, spec.rows), root, decode == "all" or (decode == "first" and i == 0))
        parts["occupancy_spec"] = spec
        present.append(f"truth/{OCCUPANCY_DIR}/ ({spec.rows}x{spec.cols} cells of {spec.resolution_m:g} m)")
    elif any(c.startswith("belt_") for c in cameras):  # only the belt's sequences are expected to have one
        absent.append(f"truth/{OCCUPANCY_DIR}/")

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
    return scan(path, decode, progress)[0]

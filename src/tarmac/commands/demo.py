"""``tarmac demo``: the main job on built-in data — distortion correction, before/after.

Two inputs, both corrected by the remap golden model (or the RTL with ``--backend rtl``):

* a synthetic airport frame from the built-in scene renderer, seen by the visible camera
  with its strong barrel distortion — needs no data at all, and its calibration is exact;
* the real chessboard image ``calib_chessboard_opencv_stereo/images/left01.jpg`` with
  OpenCV's published calibration, when the shared data folder is present.

For each, a side-by-side before/after PNG is written, with the straightness of the
chessboard rows (or of the rendered taxiway markings' projected lines) printed.
"""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.stages import BACKENDS


def register(sub):
    p = sub.add_parser(
        "demo",
        help="undistort a built-in synthetic airport frame and a real chessboard image; write before/after pictures",
        description=__doc__,
    )
    p.add_argument("out_dir", nargs="?", default="out/demo", help="folder for the pictures (default: out/demo)")
    p.add_argument("--backend", choices=BACKENDS, default="model",
                   help="model = bit-exact golden model on the CPU (default); rtl = the Verilator-built core")
    p.add_argument("--preset", default="fog", help="weather preset of the synthetic frame (default: fog)")
    p.set_defaults(func=run)


def _side_by_side(before: np.ndarray, after: np.ndarray, labels=("input", "corrected")) -> np.ndarray:
    def bgr(img):
        if img.ndim == 2:
            return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        return img
    a, b = bgr(before).copy(), bgr(after).copy()
    for img, text in ((a, labels[0]), (b, labels[1])):
        cv2.putText(img, text, (12, 32), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (0, 0, 0), 4, cv2.LINE_AA)
        cv2.putText(img, text, (12, 32), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (255, 255, 255), 2, cv2.LINE_AA)
    gap = np.full((a.shape[0], 8, 3), 255, np.uint8)
    return np.hstack([a, gap, b])


def _correct(image: np.ndarray, cal, backend: str) -> tuple[np.ndarray, float]:
    from tarmac import stages
    from tarmac.calib.tables import undistort_table

    table, _ = undistort_table(cal)
    inputs = {"frame": image, "table": table}
    stages.warm_up("remap", inputs, {}, backend)  # time the correction, not the kernel's loading
    t0 = time.perf_counter()
    out, _info = stages.run("remap", inputs, {}, backend=backend)
    return out, time.perf_counter() - t0


def _row_straightness(gray: np.ndarray, board=(9, 6)) -> float | None:
    """RMS distance (px) of chessboard corners from the best line through each board row."""
    found, corners = cv2.findChessboardCorners(gray, board)
    if not found:
        return None
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3))
    pts = corners.reshape(board[1], board[0], 2)
    res = []
    for row in pts:
        c = row - row.mean(axis=0)
        _, _, vt = np.linalg.svd(c)
        res.append(c @ vt[1])  # distance along the normal of the best-fit line
    return float(np.sqrt(np.mean(np.concatenate(res) ** 2)))


def run(args) -> int:
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []

    # 1. Built-in synthetic frame: the visible camera's 28 % barrel distortion, exact calibration.
    from tarmac.scene.cameras import default_vis_camera
    from tarmac.scene.render import render_frame
    from tarmac.scene.trajectory import taxi_trajectory
    from tarmac.scene.weather import PRESETS
    from tarmac.scene.world import build_airport

    if args.preset not in PRESETS:
        raise TarmacError(f"unknown preset {args.preset!r} (choose from {', '.join(sorted(PRESETS))})")
    cam = default_vis_camera()
    airport = build_airport(seed=0)
    traj = taxi_trajectory(90, seed=0)
    frame = render_frame(airport, traj.poses[60], cam, PRESETS[args.preset], frame_index=60,
                         rng=np.random.default_rng(0))
    vis_rgb = frame["image"]
    corrected, dt = _correct(vis_rgb, cam.calib, args.backend)
    path = out_dir / f"synthetic_{args.preset}_undistort.png"
    cv2.imwrite(str(path), cv2.cvtColor(_side_by_side(vis_rgb, corrected), cv2.COLOR_RGB2BGR))
    written.append(path)
    print(f"synthetic {args.preset} frame {vis_rgb.shape[1]}x{vis_rgb.shape[0]} RGB: corrected in {dt * 1e3:.1f} ms "
          f"({args.backend}) -> {path}")

    # 2. Real chessboard with OpenCV's published calibration, when the shared data is here.
    from tarmac.paths import DataNotFound, shared_data
    from tarmac.calib.camfile import load_calibration
    from tarmac.images import decode_image

    try:
        img_path = shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")
        cal_path = shared_data("calib_chessboard_opencv_stereo/published/left_intrinsics.yml")
    except DataNotFound as exc:
        print(f"real chessboard skipped: {exc}")
    else:
        gray = decode_image(img_path, cv2.IMREAD_GRAYSCALE)
        cal = load_calibration(cal_path)  # OpenCV's own sample file: same node names as ours
        corrected, dt = _correct(gray, cal, args.backend)
        path = out_dir / "chessboard_left01_undistort.png"
        cv2.imwrite(str(path), _side_by_side(gray, corrected))
        written.append(path)
        before, after = _row_straightness(gray), _row_straightness(corrected)
        fmt = lambda v: "board not found" if v is None else f"{v:.3f} px"
        print(f"chessboard left01 640x480: corrected in {dt * 1e3:.1f} ms ({args.backend}); "
              f"RMS distance of corners from straight rows: before {fmt(before)}, after {fmt(after)} -> {path}")
    print(f"wrote {len(written)} picture(s) to {out_dir}/")
    return 0


"""Generate synthetic airport sequences and calibration-rig image sets on disk.

Determinism: everything is a function of ``(preset, frames, seed, scale, start, fps)``. Each
frame's temporal noise comes from a generator seeded with ``(seed, frame, camera)``, so a frame
does not depend on which frames were rendered before it (nor on how many worker processes
render them); PNGs carry no time stamps (the writer's encoder writes no ancillary chunk), CSV
floats are written with ``repr`` (shortest exact form), YAML with sorted keys. Same arguments
(and the same deflate library, ``isal`` pinned) -> byte-identical files.

Crash safety: the tables (``groundtruth.csv``, IMU, odometry, landmarks, ``meta.yaml``) are
written first and every file goes through a temporary name and a rename, so an interrupted run
leaves whole frames only, and the validator reports the sequence as incomplete (fewer frames
than ``groundtruth.csv`` rows).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.imu import ImuNoise, OdometryNoise, simulate_imu, simulate_odometry
from tarmac.scene.sequence import Landmarks, SequenceWriter, atomic_write_bytes, encode_png, prepare_output_dir
from tarmac.scene.trajectory import taxi_trajectory

#: Name of each camera in the sequence -> its index in the noise seeds.
_CAMERA_INDEX = {"ir": 1, "vis": 2, "vis_right": 3, "belt_front": 4, "belt_rear": 5, "belt_left": 6, "belt_right": 7}
#: Camera sets of ``tarmac scene --rig``: the car's LWIR + visible pair, or the camera belt.
RIGS = {"car": ("ir", "vis"), "belt": ("belt_front", "belt_rear", "belt_left", "belt_right")}


def scene_cameras(scale: float = 1.0, cameras=("ir", "vis"), baseline: float | None = None) -> dict:
    """The rig's cameras (``tarmac.scene.cameras`` defaults), optionally on a smaller sensor.

    ``vis_right`` is the optional right visible camera, ``baseline`` m to the right of ``vis``.
    """
    from tarmac.scene.cameras import (
        BELT_CAMERAS, DEFAULT_VIS_BASELINE, default_belt_camera, default_ir_camera, default_vis_camera,
        default_vis_right_camera)

    if not (0.05 <= scale <= 1.0):
        raise TarmacError(f"scale must be in [0.05, 1] (got {scale})")
    b = DEFAULT_VIS_BASELINE if baseline is None else baseline
    make = {"ir": default_ir_camera, "vis": default_vis_camera, "vis_right": lambda: default_vis_right_camera(b),
            **{n: (lambda n=n: default_belt_camera(n)) for n in BELT_CAMERAS}}
    out = {}
    for name in cameras:
        if name not in make:
            raise TarmacError(f"unknown camera '{name}' (choose from {', '.join(make)})")
        cam = make[name]()
        out[name] = cam if scale == 1.0 else cam.scaled(scale)
    return out


def frame_rng(seed: int, frame: int, camera: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(frame), _CAMERA_INDEX[camera]]))


_RENDER_POOL = None
_HEAP = None


def steady_heap() -> bool:
    """Keep the renderer's large buffers on the heap (glibc ``mallopt``: ``M_MMAP_THRESHOLD``
    and ``M_TRIM_THRESHOLD`` at 1 GiB), once per process; True if set.

    A view allocates some 100 MB of full-frame arrays (hit buffers, normals, texture fields,
    noise); by default glibc maps each from the kernel and unmaps it when freed, so every
    frame pays the page faults of fresh zeroed pages again (a ray cast: 62-81 ms instead of
    21-25 ms). With the thresholds raised, freed buffers stay in the process and the next frame
    reuses warm pages; the process keeps its peak memory until it exits (full size: 677 MB
    peak RSS, 641 MB with glibc's defaults).
    Results are unchanged. ``TARMAC_STEADY_HEAP=0`` leaves glibc's defaults; no-op where the C
    library is not glibc."""
    global _HEAP
    if _HEAP is None:
        import ctypes
        import os

        _HEAP = False
        if os.environ.get("TARMAC_STEADY_HEAP", "1") != "0":
            try:
                libc = ctypes.CDLL("libc.so.6")
                _HEAP = bool(libc.mallopt(-3, 1 << 30)) and bool(libc.mallopt(-1, 1 << 30))  # M_MMAP_, M_TRIM_THRESHOLD
            except (OSError, AttributeError):
                _HEAP = False
    return _HEAP


def _render_pool():
    """Threads rendering a pose's cameras side by side (the renderer's Numba kernels and big NumPy
    operations release the GIL); each camera has its own noise generator, so the frames do
    not depend on the scheduling."""
    global _RENDER_POOL
    if _RENDER_POOL is None:
        import os
        from concurrent.futures import ThreadPoolExecutor

        _RENDER_POOL = ThreadPoolExecutor(max_workers=max(1, min(4, os.cpu_count() or 1)),
                                          thread_name_prefix="tarmac-render")
    return _RENDER_POOL


def render_views(airport, cams: dict, weather, T_world_vehicle, *, frame: int, seed: int, nuc_period: int = 0,
                 parallel: bool = True, ego_body=None):
    """Render every camera at one pose: ``(images, truth)`` as the sequence writer takes them
    (visible converted from the renderer's RGB to OpenCV's BGR). ``parallel``: the cameras
    are rendered on a few threads (same frames either way). Sets :func:`steady_heap` for the
    process on the first call."""
    from tarmac.scene.render import ground_maps, render_frame

    steady_heap()

    def one(name, cam):
        return render_frame(airport, T_world_vehicle, cam, weather, frame_index=frame,
                            rng=frame_rng(seed, frame, name), nuc_period=nuc_period, ego_body=ego_body)

    if parallel and len(cams) > 1:
        ground_maps(airport)  # the airport's static ground maps, built once before the threads share them
        futures = {name: _render_pool().submit(one, name, cam) for name, cam in cams.items()}
        outs = {name: f.result() for name, f in futures.items()}
    else:
        outs = {name: one(name, cam) for name, cam in cams.items()}
    images, truth = {}, {}
    for name, cam in cams.items():
        out = outs[name]
        img = out["image"]
        if cam.band == "vis":
            img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR) if img.ndim == 3 else img
        images[name] = img
        oid = np.asarray(out["object_id"])
        if oid.size and (oid.min() < 0 or oid.max() > 65535):
            raise TarmacError("object ids must fit in 16 bits for the truth PNGs")
        truth[name] = dict(obstacle=np.asarray(out["obstacle_mask"]) > 0, ground=np.asarray(out["ground_mask"]) > 0,
                           object_id=oid.astype(np.uint16), depth=out["depth"])
    return images, truth


def _plain(x):
    """Make numbers/tuples YAML-safe (plain Python types)."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    return x


def generate_sequence(out_dir, *, preset: str, frames: int, seed: int = 0, progress: bool = True,
                      nuc_period: int | None = None, scale: float = 1.0, start: float = 0.0,
                      fps: float = 30.0, imu_rate: float = 200.0, force: bool = False,
                      cameras=("ir", "vis"), baseline: float | None = None, drop_frames=(),
                      blur_frames=(), blur_px: int = 9, gain_jump: tuple | None = None,
                      occupancy=None, sun: tuple | None = None, ego_body=None, workers: int | None = None) -> Path:
    """Render a sequence of ``frames`` frames of the taxi route in weather ``preset`` into ``out_dir``.

    Parameters
    ----------
    preset : "clear" | "night" | "fog" | "night-fog" | "rain"
    seed : airport layout (obstacles, textures), speed profile, sensor noise, IMU/odometry noise
    nuc_period : LWIR NUC shutter frame every this many frames (None/0: never)
    scale : sensor size factor (1 = full size; smaller for quick tests), same lenses and mounts
    start : time (s) of the first frame along the route (0 = vehicle at rest at the origin)
    force : overwrite an existing sequence folder (see ``prepare_output_dir``)
    cameras : any of "ir", "vis", "vis_right" (the right visible camera, for stereo)
    baseline : distance (m) from "vis" to "vis_right" (default ``DEFAULT_VIS_BASELINE``)
    drop_frames : camera frame numbers (0-based, on the camera's own 1/fps clock) lost in
        transmission: they are not written, so the sequence's frame times jump there (a
        time-stamp gap, as a real recorder shows a dropped frame); ``frames`` frames are
        still written. The cameras' frame counters (NUC period, noise seeds) keep counting.
    blur_frames : camera frame numbers rendered with motion blur (a jolt of the mount during the
        exposure): every camera's image is averaged along a horizontal line of ``blur_px`` pixels
        (:func:`motion_blur`).
    gain_jump : ``(K, A)``: from camera frame K on, the thermal camera's automatic gain control
        has switched gain by the factor A about the frame mean (:func:`ir_gain_jump`), as when a
        hot object enters the view; the visible camera is unchanged.
    occupancy : a :class:`~tarmac.scene.occupancy.GridSpec` to write the ground-truth occupancy
        grid of every frame (``truth/occupancy/``); None: one by default when the camera belt
        is among the cameras, else none.
    sun : ``(elevation, azimuth)`` degrees replacing the preset's sun direction (default 40°,
        −135°; world azimuth from ``+x`` toward ``+y``; the route starts heading ``+x``).
    ego_body : ``(x0, x1, y0, y1, height)`` m, a box in the vehicle frame that casts the
        vehicle's own sun shadow (shadow only; see ``render_frame``); None: no ego vehicle.
    workers : processes rendering whole frames side by side (:func:`frame_workers`; None: one
        per core, at most 2, for full-size sequences). The files are the same whatever the number.
    """
    from tqdm import tqdm

    from tarmac.scene.weather import get_weather
    from tarmac.scene.world import build_airport

    weather = get_weather(preset) if sun is None else get_weather(
        preset, sun_elevation_deg=float(sun[0]), sun_azimuth_deg=float(sun[1]))
    if ego_body is not None:
        from tarmac.scene.render import ego_corners

        ego_corners(ego_body, np.eye(4))  # checks the box
    frames = int(frames)
    nuc = int(nuc_period or 0)
    if nuc < 0:
        raise TarmacError(f"nuc period must be >= 0 (got {nuc_period})")
    cams = scene_cameras(scale, cameras, baseline)
    n_workers = frame_workers(workers, frames, cams)
    drops = sorted({int(k) for k in drop_frames})
    if drops and (drops[0] < 1 or drops[-1] >= frames + len(drops) - 1):
        raise TarmacError(f"dropped frames must lie strictly inside the sequence's camera frames "
                          f"1 .. {frames + len(drops) - 2} (got {drops})")
    counter = np.array([k for k in range(frames + len(drops)) if k not in set(drops)])
    blurs = sorted({int(k) for k in blur_frames})
    if int(blur_px) < 2 and blurs:
        raise TarmacError(f"motion blur length must be at least 2 px (got {blur_px})")
    if gain_jump is not None and not (len(gain_jump) == 2 and gain_jump[1] > 0):
        raise TarmacError(f"gain jump: expected (frame, factor > 0) (got {gain_jump})")
    traj = taxi_trajectory(frames, fps=fps, seed=seed, t0=start)  # (also checks fps and start)
    if drops:
        from tarmac.scene.trajectory import taxi_profile

        traj = taxi_profile(seed).sample(float(start) + counter / float(fps))
    airport = build_airport(seed)
    writer = SequenceWriter(out_dir, {n: c.calib for n, c in cams.items()},
                            {n: c.T_vehicle_camera for n, c in cams.items()}, force=force)
    imu_noise, odo_noise = ImuNoise(), OdometryNoise()
    imu = simulate_imu(traj.profile, traj.times[0], traj.times[-1], rate=imu_rate, noise=imu_noise, seed=seed)
    odo = simulate_odometry(traj.profile, traj.times, noise=odo_noise, seed=seed)
    lm = airport.landmarks()
    if "ir" in cams:
        from tarmac.scene.flat import FLAT_FRAMES, FLAT_TEMPS_K, flat_frames

        writer.write_ir_flat(flat_frames(cams["ir"], seed))
    writer.write_groundtruth(traj.times, traj.poses)
    writer.write_imu(imu)
    writer.write_odometry(odo)
    writer.write_landmarks(Landmarks(np.asarray(lm["id"]).astype(np.int64), [str(k) for k in lm["kind"]],
                                     np.column_stack([lm["x"], lm["y"], lm["z"]])))
    from tarmac.scene.occupancy import DEFAULT_CLEARANCE_M, GridSpec

    if occupancy is None and any(c.startswith("belt_") for c in cams):
        occupancy = GridSpec()
    if occupancy is not None:
        writer.write_occupancy_spec(occupancy, DEFAULT_CLEARANCE_M)
    writer.write_meta(_plain({
        "generator": "tarmac scene",
        "preset": preset, "seed": int(seed), "frames": frames, "fps": float(fps), "start_time": float(start),
        "scale": float(scale), "nuc_period": nuc, "dropped_frames": drops,
        **({"blurred_frames": blurs, "blur_px": int(blur_px)} if blurs else {}),
        **({"ir_gain_jump": {"frame": int(gain_jump[0]), "factor": float(gain_jump[1])}} if gain_jump else {}),
        "cameras": list(cams),
        **({"ir_flat_field": {"files": ["calib/ir_flat_cold.png", "calib/ir_flat_hot.png"],
                              "black_body_K": list(FLAT_TEMPS_K), "frames_averaged": FLAT_FRAMES}}
           if "ir" in cams else {}),
        **({"stereo_baseline_m": float(-cams["vis_right"].T_vehicle_camera[1, 3] + cams["vis"].T_vehicle_camera[1, 3])}
           if "vis_right" in cams and "vis" in cams else {}),
        "image_size": {n: list(c.calib.image_size) for n, c in cams.items()},
        "vis_channel_order": "BGR",
        "depth": "float32 metres along the camera z axis, 0 = no surface (sky)",
        "imu_rate": float(imu_rate), "imu_noise": imu_noise.as_dict(),
        "imu_initial_bias": {"gyro": imu.gyro_bias[0], "accel": imu.accel_bias[0]},
        "odometry_noise": odo_noise.as_dict(),
        "weather": {"visibility_m": getattr(weather, "visibility_m", None),
                    **({"sun_elevation_deg": weather.sun_elevation_deg, "sun_azimuth_deg": weather.sun_azimuth_deg}
                       if sun is not None else {})},
        **({"ego_body": {"box_m": [float(v) for v in ego_body],
                         "note": "x0 x1 y0 y1 height in the vehicle frame; casts the own sun shadow only"}}
           if ego_body is not None else {}),
        **({"occupancy_grid": occupancy.as_dict()} if occupancy is not None else {}),
    }))
    job = dict(airport=airport, cams=cams, weather=weather, poses=traj.poses, counter=counter, seed=seed, nuc=nuc,
               ego_body=ego_body, blurs=blurs, blur_px=int(blur_px), gain_jump=gain_jump, occupancy=occupancy,
               writer=writer)
    bar = dict(desc=f"tarmac scene {preset}", unit="frame", disable=not progress)
    if n_workers > 1:
        # worker processes (forked: they share the airport, cameras and caches built here), each
        # rendering and encoding whole frames on its own core; this process writes the files
        # of frame i, in order, as they arrive
        import multiprocessing

        global _JOB
        _JOB = job
        _warm_caches(airport, cams)  # (built once here, shared by the forked workers)
        others = {p.pid for p in multiprocessing.active_children()}
        pool = multiprocessing.get_context("fork").Pool(n_workers, initializer=_worker_init)
        try:
            started = {p.pid for p in multiprocessing.active_children()} - others  # (the pool's workers)
            results = pool.imap(_frame_files, range(frames))
            for _ in tqdm(range(frames), **bar):
                while True:
                    try:
                        files = results.next(timeout=1.0)
                        break
                    except multiprocessing.TimeoutError:
                        # a worker that died never returns its frame (the pool would replace it)
                        if not started <= {p.pid for p in multiprocessing.active_children()}:
                            raise TarmacError("a frame worker process died (out of memory?); the frames "
                                              "before it are written, rerun with --workers 1 to see the cause")
                writer.write_encoded(files)
        except BaseException:
            # an error, a dead worker or Ctrl-C (which only this process sees): stop the workers now
            pool.terminate()
            pool.join()
            raise
        finally:
            _JOB = None
        pool.close()
        pool.join()
        return writer.root
    # one process: the cameras of frame i + 1 render on threads while frame i is encoded and
    # written on a background thread (one write at a time, in order; every file still goes
    # through a temporary name and a rename)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="tarmac-write") as background:
        pending = None
        for i in tqdm(range(frames), **bar):
            images, truth, occ = _frame_views(job, i, parallel=True)
            if occ is not None:
                writer.write_occupancy(i, occ)
            if pending is not None:
                pending.result()
            pending = background.submit(writer.write_frame, i, images, truth)
        if pending is not None:
            pending.result()
    return writer.root


#: What the worker processes of ``generate_sequence`` render (set before they are forked).
_JOB = None
#: Frames per worker process below which ``generate_sequence`` keeps to one process.
MIN_FRAMES_PER_WORKER = 2


def frame_workers(workers, frames: int, cams: dict) -> int:
    """Worker processes of ``generate_sequence``: ``workers`` if given (1 = one process, the
    cameras on threads), else one per core (at most 2; what each process costs to start pays
    only on sequences of a few full frames per worker: 1 below ``MIN_FRAMES_PER_WORKER`` frames
    each or ~0.25 Mpixel a frame). Worker processes need ``fork`` (Linux, macOS)."""
    import multiprocessing
    import os

    if workers is not None:
        n = int(workers)
        if n < 1:
            raise TarmacError(f"workers must be >= 1 (got {workers})")
    else:
        pixels = sum(c.width * c.height for c in cams.values())
        n = min(2, os.cpu_count() or 1) if pixels >= 250_000 else 1
        n = max(1, min(n, frames // MIN_FRAMES_PER_WORKER))
    if n > 1 and "fork" not in multiprocessing.get_all_start_methods():
        n = 1
    return n


def _warm_caches(airport, cams: dict) -> None:
    """Build the renderer's per-airport and per-camera caches (ground maps; ray tables, their
    bounds and lengths; the LWIR fixed pattern) in this process."""
    from tarmac.scene.render import ground_maps, sensor_fpn
    from tarmac.scene.render.raycast import _ray_bounds
    from tarmac.scene.render.shading import _ray_len

    ground_maps(airport)
    for cam in cams.values():
        cam.rays()
        _ray_bounds(cam)
        _ray_len(cam)
        if cam.band != "vis":
            sensor_fpn(cam)


def _frame_views(job: dict, i: int, *, parallel: bool):
    """Frame i of a ``generate_sequence`` job: ``(images, truth, occupancy grid or None)``."""
    k = int(job["counter"][i])
    images, truth = render_views(job["airport"], job["cams"], job["weather"], job["poses"][i], frame=k,
                                 seed=job["seed"], nuc_period=job["nuc"], ego_body=job["ego_body"], parallel=parallel)
    if k in job["blurs"]:
        images = {n: motion_blur(im, job["blur_px"]) for n, im in images.items()}
    gj = job["gain_jump"]
    if gj is not None and k >= int(gj[0]) and "ir" in images:
        images["ir"] = ir_gain_jump(images["ir"], float(gj[1]))
    occ = None
    if job["occupancy"] is not None:
        from tarmac.scene.occupancy import DEFAULT_CLEARANCE_M, footprint_grid

        occ = footprint_grid(job["airport"], job["poses"][i], job["occupancy"], DEFAULT_CLEARANCE_M)
    return images, truth, occ


def _worker_init() -> None:
    """A worker process ignores Ctrl-C: the parent gets it and stops the workers."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _frame_files(i: int) -> list:
    """In a worker process: frame i rendered and encoded, ``[(path, bytes), ...]`` in writing order."""
    job = _JOB
    images, truth, occ = _frame_views(job, i, parallel=False)
    w = job["writer"]
    return (w.encode_occupancy(i, occ) if occ is not None else []) + w.encode_frame(i, images, truth, parallel=False)


def motion_blur(img: np.ndarray, length: int) -> np.ndarray:
    """Horizontal motion blur: the mean over ``length`` pixels along each row (a box PSF, the
    image of a point swept during the exposure), same dtype."""
    k = np.full((1, int(length)), 1.0 / int(length), np.float32)
    out = cv2.filter2D(img.astype(np.float32), -1, k, borderType=cv2.BORDER_REPLICATE)
    info = np.iinfo(img.dtype)
    return np.clip(np.rint(out), info.min, info.max).astype(img.dtype)


def ir_gain_jump(counts: np.ndarray, factor: float) -> np.ndarray:
    """LWIR counts after an AGC gain switch: ``mean + factor * (c - mean)``, clipped to 16 bits."""
    c = counts.astype(np.float64)
    m = c.mean()
    return np.clip(np.rint(m + factor * (c - m)), 0, 65535).astype(counts.dtype)


def rig_square_m(camera: str) -> float:
    """Default chessboard square (m): the renderer's printed board (vis) or heated PCB (ir)."""
    return 0.04 if camera == "vis" else 0.03


def generate_rig(out_dir, *, camera: str = "both", views: int = 12, seed: int = 0, board=(9, 6),
                 square_m: float | None = None, scale: float = 1.0, force: bool = False,
                 progress: bool = True) -> Path:
    """Render chessboard views for calibrating each camera.

    Writes ``<cam>/NNNNNN.png`` (8-bit grey: the visible image's luma, the LWIR counts through
    the renderer's percentile stretch, as a thermal camera exports calibration shots),
    ``calib/<cam>.yaml`` (the true calibration, for comparison), ``<cam>_poses.csv`` (true
    ``T_camera_board`` per view as TUM-like rows ``view x y z qx qy qz qw``, metres) and
    ``rig.yaml`` (board, square per camera).  ``square_m`` None: :func:`rig_square_m`.
    """
    import os

    import yaml

    from tarmac.calib.camfile import save_calibration
    from tarmac.scene.render import ir_to_uint8
    from tarmac.scene.rig import render_rig_views
    from tarmac.scene.sequence import csv_bytes, quat_from_matrix

    names = {"both": ("ir", "vis"), "ir": ("ir",), "vis": ("vis",)}.get(camera)
    if names is None:
        raise TarmacError(f"--camera must be ir, vis or both (got {camera})")
    if int(views) < 3:
        raise TarmacError(f"a calibration needs at least 3 views (got {views})")
    cams = scene_cameras(scale, names)
    squares = {n: float(square_m) if square_m is not None else rig_square_m(n) for n in names}
    if not all(q > 0 for q in squares.values()):
        raise TarmacError(f"square size must be positive (got {square_m})")
    root = prepare_output_dir(out_dir, force=force)
    (root / "calib").mkdir(exist_ok=True)
    for name, cam in cams.items():
        (root / name).mkdir(exist_ok=True)
        tmp = root / "calib" / f".{name}.tmp.yaml"
        save_calibration(tmp, cam.calib)
        os.replace(tmp, root / "calib" / f"{name}.yaml")
        rig_seed = int(seed) * 7 + _CAMERA_INDEX[name]
        if progress:
            print(f"rendering {views} chessboard views for the {name} camera ...", flush=True)
        views_out = render_rig_views(cam, board=tuple(board), square_m=squares[name], n_views=int(views), seed=rig_seed)
        rows_t, rows_T = [], []
        for k, (img, T_cb, _corners) in enumerate(views_out):
            if img.dtype == np.uint16:
                img = ir_to_uint8(img)
            elif img.ndim == 3:
                img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
            atomic_write_bytes(root / name / f"{k:06d}.png", encode_png(np.ascontiguousarray(img)))
            rows_t.append(float(k))
            rows_T.append(np.asarray(T_cb, dtype=np.float64))
        T = np.array(rows_T).reshape(-1, 4, 4)
        q = quat_from_matrix(T[:, :3, :3])
        cols = [np.array(rows_t), T[:, 0, 3], T[:, 1, 3], T[:, 2, 3], q[:, 0], q[:, 1], q[:, 2], q[:, 3]]
        atomic_write_bytes(root / f"{name}_poses.csv", csv_bytes(("view", "x", "y", "z", "qx", "qy", "qz", "qw"), cols,
                                                           sep=" ", comment=True))
    meta = {"generator": "tarmac scene --calibration-rig", "board": list(board),
            "square_mm": {n: q * 1000.0 for n, q in squares.items()}, "views": int(views), "seed": int(seed),
            "cameras": list(cams), "scale": float(scale)}
    atomic_write_bytes(root / "rig.yaml", yaml.safe_dump(meta, sort_keys=True).encode())
    return root

"""``tarmac belt``: a belt sequence through detector -> fetcher/combiner -> frame change ->
accumulation, with pictures, an animation and metrics (``docs/belt.md``)."""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.models import belt as bm
from tarmac.scene.occupancy import GridSpec


@dataclass(frozen=True)
class BeltSettings:
    detector: str = "texture"       # texture | ipm | truth
    frame: str = "robot"            # robot | world
    backend: str = "model"          # model | rtl
    pose: str = "odometry"          # odometry | truth
    model_path: str | None = None   # texture model
    sources: int = 2                # 1: the thesis's one-pixel table; 2: combine two cameras
    l_occ: int = bm.L_OCC           # evidence of an obstacle pixel (1/16 nat)
    l_free: int = bm.L_FREE         # evidence of a ground pixel
    max_range_m: float = 14.0
    world_cells: int = 600          # world grid: world_cells^2 cells of the robot grid's resolution
    ipm_step: int = 4
    ipm_thresh: int = 8
    ipm_range_m: float = 8.0
    frames: tuple = (0, None)
    gif: bool = True


def planar(T) -> np.ndarray:
    """3x3 planar rigid transform (x, y, yaw) of a 4x4 pose (flat ground)."""
    T = np.asarray(T, np.float64)
    yaw = np.arctan2(T[1, 0], T[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, T[0, 3]], [s, c, T[1, 3]], [0.0, 0.0, 1.0]])


def pose4(x, y, yaw) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def sequence_poses(seq, source: str) -> np.ndarray:
    """(n, 4, 4) ``T_world_vehicle`` from odometry (dead-reckoned x, y, yaw; integrated from
    speed and yaw rate when the file has no pose columns) or from the ground truth."""
    from tarmac.scene.imu import dead_reckon

    if source == "truth":
        if seq.poses is None:
            raise TarmacError(f"{seq.path}: --pose truth needs groundtruth.csv")
        return seq.poses
    od = seq.odometry
    if od is None:
        raise TarmacError(f"{seq.path}: no odometry.csv (use --pose truth)")
    if len(od.t) != len(seq):
        raise TarmacError(f"{seq.path}: odometry.csv has {len(od.t)} rows for {len(seq)} frames")
    if od.x is not None:
        x, y, yaw = od.x, od.y, od.yaw
    else:
        x, y, yaw = dead_reckon(od.t, od.speed, od.yaw_rate)
    return np.array([pose4(a, b, c) for a, b, c in zip(x, y, yaw)])


def world_spec(robot: GridSpec, first_pose, cells: int) -> GridSpec:
    """World grid (world x up, world y left) of ``cells`` x ``cells`` cells centred on the first pose."""
    half = cells * robot.resolution_m / 2
    return GridSpec(robot.resolution_m, cells, cells, float(first_pose[0, 3]) + half, float(first_pose[1, 3]) + half)


def rigid_map(dst: GridSpec, src: GridSpec, T_src_dst) -> np.ndarray:
    """Float 2x3 map: destination cell -> source cell, where ``T_src_dst`` (3x3 planar) maps
    destination metric coordinates into source metric coordinates."""
    M = np.linalg.inv(src.cell_to_metric()) @ T_src_dst @ dst.cell_to_metric()
    return M[:2]


@dataclass
class BeltRun:
    out_dir: Path
    settings: BeltSettings
    frames: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)


def _iou(pred, truth, where):
    p, t = pred & where, truth & where
    union = int((p | t).sum())
    inter = int((p & t).sum())
    return {"iou": inter / union if union else None, "precision": inter / int(p.sum()) if p.sum() else None,
            "recall": inter / int(t.sum()) if t.sum() else None, "cells_pred": int(p.sum()),
            "cells_truth": int(t.sum())}


def _near(pred, truth, cells: int) -> dict:
    """Object-level reading: predicted cells within ``cells`` of a footprint, and footprints
    (connected components of the truth) with a predicted cell within ``cells``."""
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * cells + 1, 2 * cells + 1))
    td = cv2.dilate(truth.astype(np.uint8), k) > 0
    pd = cv2.dilate(pred.astype(np.uint8), k) > 0
    n, lab = cv2.connectedComponents(truth.astype(np.uint8))
    hit = sum(bool(pd[lab == j].any()) for j in range(1, n))
    return {"pred_near_truth": float((pred & td).sum() / pred.sum()) if pred.any() else None,
            "footprints": int(n - 1), "footprints_hit": int(hit)}


def grid_picture(L: np.ndarray, truth=None, body=None) -> np.ndarray:
    """BGR picture of a log-odds grid: unknown grey, free light, occupied dark red; the truth
    footprint outlined in green, the vehicle body in cyan."""
    Lf = L.astype(np.float32) / bm.L_MAX
    img = np.full(L.shape + (3,), 128, np.float32)
    free = Lf < 0
    img[free] = (128 + 110 * (-Lf[free]))[:, None]
    occ = Lf > 0
    img[occ] = np.stack([(128 - 110 * Lf[occ])] * 2 + [128 + 100 * Lf[occ]], axis=1) * np.array([0.6, 0.6, 1.0])
    img = np.clip(img, 0, 255).astype(np.uint8)
    if truth is not None and truth.any():
        cnt, _ = cv2.findContours(truth.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(img, cnt, -1, (0, 220, 0), 1)
    if body is not None:
        cv2.polylines(img, [np.round(body).astype(np.int32)], True, (255, 255, 0), 1)
    return img


def body_outline(spec: GridSpec, T_grid_vehicle=None) -> np.ndarray:
    """Corners of the belt's vehicle body (cells (c, r)) in a grid, optionally moved by a pose."""
    from tarmac.scene.cameras import BELT_HALF_LENGTH as hl, BELT_HALF_WIDTH as hw

    P = np.array([[hl, hw, 1], [hl, -hw, 1], [-hl, -hw, 1], [-hl, hw, 1]], np.float64).T
    if T_grid_vehicle is not None:
        P = T_grid_vehicle @ P
    cr = np.linalg.inv(spec.cell_to_metric()) @ P
    return cr[:2].T


def mosaic(images: list, classified: list, height: int) -> np.ndarray:
    """2x2 mosaic (front, rear / left, right) of the camera images with obstacles tinted red."""
    tiles = []
    for img, cl in zip(images, classified):
        t = img.copy()
        if cl is not None:
            m = cl > 0
            t[m] = (0.45 * t[m] + np.array([0, 0, 140])).astype(np.uint8)
        tiles.append(t)
    while len(tiles) < 4:
        tiles.append(np.zeros_like(tiles[0]))
    top, bot = np.hstack(tiles[:2]), np.hstack(tiles[2:4])
    m = np.vstack([top, bot])
    return cv2.resize(m, (int(round(m.shape[1] * height / m.shape[0])), height), interpolation=cv2.INTER_AREA)


def _fetch(words, classified, l_occ: int, l_free: int, backend: str):
    """Stage 1 on the model or on the simulated ``tarmac_belt_fetch`` (the four classified
    images loaded into its block RAM, the table streamed through it)."""
    from tarmac import stages

    out, _ = stages.run("belt_fetch", {"table": words, "classified": classified},
                        {"l_occ": int(l_occ), "l_free": int(l_free)}, backend=backend)
    return out


def _accumulate(acc, m, backend: str):
    """Stage 3 on the model or on the simulated ``tarmac_belt_accum`` (the rigid fetch has no
    memory reader in RTL: it always runs on the model)."""
    from tarmac import stages

    out, _ = stages.run("belt_accum", {"grid": np.ascontiguousarray(acc, np.int8), "meas": np.ascontiguousarray(m, np.int8)},
                        {"l_max": bm.L_MAX}, backend=backend)
    return out


def run_belt(seq_dir, out_dir, settings: BeltSettings = BeltSettings(), *, progress: bool = True) -> BeltRun:
    from tqdm import tqdm

    from tarmac.belt.detect import make_detector
    from tarmac.belt.table import build_table
    from tarmac.scene.sequence import load_sequence

    s = settings
    if s.frame not in ("robot", "world"):
        raise TarmacError(f"--frame must be robot or world (got {s.frame})")
    if s.backend not in ("model", "rtl"):
        raise TarmacError(f"--backend must be model or rtl (got {s.backend})")
    seq = load_sequence(seq_dir)
    cams = tuple(c for c in seq.cameras if c.startswith("belt_"))
    if not cams:
        raise TarmacError(f"{seq.path}: not a camera-belt sequence (no belt_* camera; tarmac scene --rig belt)")
    spec = seq.occupancy_spec or GridSpec()
    have_truth = seq.occupancy_spec is not None
    poses = sequence_poses(seq, s.pose)
    true_poses = seq.poses
    det = make_detector(s.detector, seq, poses, model_path=s.model_path, ipm_step=s.ipm_step, ipm_thresh=s.ipm_thresh,
                         ipm_range_m=s.ipm_range_m)
    # the IPM detector calls everything beyond its range ground: the table must not read it
    reach = min(s.max_range_m, s.ipm_range_m) if s.detector == "ipm" else s.max_range_m
    table = build_table(seq.calib, seq.T_vehicle_camera, spec, cams, max_range_m=reach, sources=s.sources)
    a, b = s.frames
    b = len(seq) if b is None else min(int(b), len(seq))
    if not 0 <= a < b:
        raise TarmacError(f"--frames {a}:{b} selects no frame of the {len(seq)}")
    out = Path(out_dir)
    for d in ("grid", "measure", "picture"):
        (out / d).mkdir(parents=True, exist_ok=True)
    wspec = world_spec(spec, poses[a], s.world_cells)
    acc = np.zeros(wspec.shape if s.frame == "world" else spec.shape, np.int8)
    seen_truth_w = np.zeros(wspec.shape, bool)
    truth_w = np.zeros(wspec.shape, np.uint8)
    run = BeltRun(out, s)
    anim = []
    t_stage = {"detect": 0.0, "grid": 0.0}
    cov = table.coverage
    prev = None
    for i in tqdm(range(a, b), desc="tarmac belt", unit="frame", disable=not progress):
        images = [seq.image(c, i) for c in cams]
        t0 = time.perf_counter()
        classified = [det(i, c, img) for c, img in zip(cams, images)]
        t1 = time.perf_counter()
        m = _fetch(table.words, classified, s.l_occ, s.l_free, s.backend) if any(c is not None for c in classified) \
            else np.zeros(spec.shape, np.int8)
        if s.frame == "world":
            q = bm.quantize_rigid(rigid_map(wspec, spec, np.linalg.inv(planar(poses[i]))))
            acc = _accumulate(acc, bm.rigid_fetch(m, q, wspec.shape, 0), s.backend)
        else:
            if prev is not None:
                q = bm.quantize_rigid(rigid_map(spec, spec, np.linalg.inv(planar(poses[prev])) @ planar(poses[i])))
                acc = bm.rigid_fetch(acc, q, spec.shape, 0)
            acc = _accumulate(acc, m, s.backend)
        t2 = time.perf_counter()
        t_stage["detect"] += t1 - t0
        t_stage["grid"] += t2 - t1
        prev = i
        np.save(out / "measure" / f"{i:06d}.npy", m)
        np.save(out / "grid" / f"{i:06d}.npy", acc)
        row = {"frame": i}
        truth = seq.occupancy(i) if have_truth else None
        if s.frame == "world":
            body = body_outline(wspec, planar(poses[i]))
            tshow = None
            if truth is not None and true_poses is not None:
                qt = bm.quantize_rigid(rigid_map(wspec, spec, np.linalg.inv(planar(true_poses[i]))))
                truth_w |= bm.rigid_fetch(truth.astype(np.uint8), qt, wspec.shape, 0)
                seen_truth_w |= bm.rigid_fetch(cov.astype(np.uint8), qt, wspec.shape, 0) > 0
                tshow = truth_w > 0
        else:
            body = body_outline(spec)
            tshow = truth
        pic = grid_picture(acc, tshow, body)
        cv2.imwrite(str(out / "grid" / f"{i:06d}.png"), pic)
        if truth is not None:
            row["measure"] = _iou(m > 0, truth, cov)
            row["measure"].update(_near(m > 0, truth & cov, int(round(1.0 / spec.resolution_m))))
            if s.frame == "robot":
                row["accumulated"] = _iou(acc > 0, truth, acc != 0)
            else:
                row["accumulated"] = _iou(acc > 0, truth_w > 0, (acc != 0) & seen_truth_w)
        run.frames.append(row)
        H = 360
        g = cv2.resize(pic, (int(round(pic.shape[1] * H / pic.shape[0])), H), interpolation=cv2.INTER_NEAREST)
        panel = np.hstack([mosaic(images, classified, H), g])
        cv2.imwrite(str(out / "picture" / f"{i:06d}.png"), panel)
        if s.gif and len(anim) < 300:
            anim.append(cv2.resize(panel, (panel.shape[1] // 2, panel.shape[0] // 2), interpolation=cv2.INTER_AREA))
    n = b - a
    run.metrics = {"sequence": str(seq.path), "settings": {k: (list(v) if isinstance(v, tuple) else v)
                                                           for k, v in asdict(s).items()},
                   "frames": n, "grid": spec.as_dict(), "world_grid": wspec.as_dict() if s.frame == "world" else None,
                   "table_coverage_cells": int(cov.sum()), "table_two_source_cells": int((table.sources() == 2).sum()),
                   "seconds_per_frame": {k: v / n for k, v in t_stage.items()}, "per_frame": run.frames}
    if have_truth:
        last = run.frames[-1]
        run.metrics["final_accumulated"] = last["accumulated"]
        ious = [f["measure"]["iou"] for f in run.frames if f["measure"]["iou"] is not None]
        run.metrics["mean_measure_iou"] = float(np.mean(ious)) if ious else None
        near = [f["measure"]["pred_near_truth"] for f in run.frames if f["measure"]["pred_near_truth"] is not None]
        run.metrics["mean_pred_within_1m"] = float(np.mean(near)) if near else None
        run.metrics["footprints_hit_within_1m"] = [sum(f["measure"]["footprints_hit"] for f in run.frames),
                                                   sum(f["measure"]["footprints"] for f in run.frames)]
    (out / "metrics.json").write_text(json.dumps(run.metrics, indent=1))
    if anim:
        from tarmac.scene.sheet import write_gif

        write_gif(out / "belt.gif", anim, fps=10.0)
    return run

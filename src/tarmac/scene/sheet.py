"""Contact sheets and animations of a sequence: IR, visible and ground truth side by side.

One row per frame: LWIR (robust percentile stretch of the 16-bit counts to 8 bits), visible,
the truth overlay (visible image dimmed, ground tinted green, obstacles red, projected
landmarks as cyan crosses when ``groundtruth.csv`` and ``landmarks.csv`` exist) and the depth
map (inverse depth through the TURBO colour map, no surface black). Tiles are scaled to one
height and labelled with ``cv2.putText``. Animations are GIFs written by OpenCV's own encoder
(``cv2.imwriteanimation``, OpenCV >= 4.11), one row per animation frame.
"""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.sequence import Sequence


def stretch_to_uint8(img: np.ndarray, lo_pct: float = 0.5, hi_pct: float = 99.5) -> np.ndarray:
    """Map the ``[lo_pct, hi_pct]`` percentile range of ``img`` to 0..255 (robust to hot lamps
    and dead pixels)."""
    a = np.asarray(img, dtype=np.float64)
    lo, hi = np.percentile(a, [lo_pct, hi_pct])
    if hi <= lo:
        hi = lo + 1.0
    return np.clip(np.round((a - lo) * (255.0 / (hi - lo))), 0, 255).astype(np.uint8)


def _bgr(img: np.ndarray) -> np.ndarray:
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    return img


def _fit(img: np.ndarray, height: int) -> np.ndarray:
    h, w = img.shape[:2]
    width = max(1, int(round(w * height / h)))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA if height < h else cv2.INTER_LINEAR)


def _label(img: np.ndarray, text: str) -> np.ndarray:
    bar = np.zeros((22, img.shape[1], 3), np.uint8)
    cv2.putText(bar, text, (5, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([bar, img])


def _blank(height: int, width: int, text: str) -> np.ndarray:
    img = np.full((height, width, 3), 40, np.uint8)
    cv2.putText(img, text, (10, height // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (200, 200, 200), 1, cv2.LINE_AA)
    return img


def depth_colour(depth: np.ndarray) -> np.ndarray:
    """Inverse depth (near = warm) through TURBO; 0 (no surface) black."""
    d = np.asarray(depth, dtype=np.float64)
    valid = d > 0
    inv = np.zeros_like(d)
    inv[valid] = 1.0 / d[valid]
    if valid.any():
        hi = np.percentile(inv[valid], 99.0)
        lo = inv[valid].min()
        scaled = np.clip((inv - lo) / max(hi - lo, 1e-12), 0, 1)
    else:
        scaled = inv
    out = cv2.applyColorMap(np.round(scaled * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
    out[~valid] = 0
    return out


def truth_overlay(base_bgr: np.ndarray, truth) -> np.ndarray:
    g = cv2.cvtColor(base_bgr, cv2.COLOR_BGR2GRAY)
    out = cv2.cvtColor((g * 0.6).astype(np.uint8), cv2.COLOR_GRAY2BGR).astype(np.float64)
    if truth.ground is not None:
        out[truth.ground] = 0.6 * out[truth.ground] + 0.4 * np.array([40, 200, 40])
    if truth.obstacle is not None:
        out[truth.obstacle] = 0.35 * out[truth.obstacle] + 0.65 * np.array([40, 40, 255])
    return np.clip(out, 0, 255).astype(np.uint8)


def _draw_landmarks(img: np.ndarray, seq: Sequence, cam: str, i: int, shrink: float = 1.0) -> None:
    """Cyan crosses at the landmarks projected with the ground-truth pose; ``shrink`` is the
    factor the tile will be scaled by, so the crosses stay visible."""
    if seq.poses is None or seq.landmarks is None or len(seq.landmarks) == 0:
        return
    T_cw = np.linalg.inv(seq.poses[i] @ seq.T_vehicle_camera[cam])
    P = seq.landmarks.xyz
    z = P @ T_cw[2, :3] + T_cw[2, 3]
    front = z > 1.0
    if not front.any():
        return
    cal = seq.calib[cam]
    rvec, _ = cv2.Rodrigues(T_cw[:3, :3])
    uv, _ = cv2.projectPoints(P[front].reshape(-1, 1, 3), rvec, T_cw[:3, 3], cal.camera_matrix, cal.dist_coeffs)
    for u, v in uv.reshape(-1, 2):
        if 0 <= u < cal.width and 0 <= v < cal.height:
            cv2.drawMarker(img, (int(round(u)), int(round(v))), (255, 255, 0), cv2.MARKER_CROSS,
                           int(round(7 / shrink)), max(1, int(round(1 / shrink))))


def frame_row(seq: Sequence, i: int, tile_height: int = 240) -> np.ndarray:
    """One labelled row (IR | visible | truth | depth) for frame ``i``."""
    tiles = []
    t = f" t={seq.times[i]:.2f}s" if seq.times is not None else ""
    ir = seq.ir(i) if "ir" in seq.cameras else None
    vis = seq.vis(i) if "vis" in seq.cameras else None
    tiles.append(_label(_fit(_bgr(stretch_to_uint8(ir)), tile_height), f"IR #{i}{t}") if ir is not None
                 else _label(_blank(tile_height, tile_height * 4 // 3, "no IR"), "IR"))
    tiles.append(_label(_fit(_bgr(vis), tile_height), f"visible #{i}" + ("" if ir is not None else t)) if vis is not None
                 else _label(_blank(tile_height, tile_height * 4 // 3, "no visible"), "visible"))
    cam = "vis" if vis is not None and seq.has_truth("vis") else ("ir" if seq.has_truth("ir") else None)
    if cam is None:
        tiles.append(_label(_blank(tile_height, tile_height * 4 // 3, "no ground truth"), "truth"))
        tiles.append(_label(_blank(tile_height, tile_height * 4 // 3, "no depth"), "depth"))
    else:
        tr = seq.truth(i, cam)
        base = _bgr(vis) if cam == "vis" else _bgr(stretch_to_uint8(ir))
        ov = truth_overlay(base, tr)
        _draw_landmarks(ov, seq, cam, i, shrink=tile_height / ov.shape[0])
        tiles.append(_label(_fit(ov, tile_height), f"truth ({cam}): ground, obstacles, landmarks"))
        tiles.append(_label(_fit(depth_colour(tr.depth), tile_height), f"depth ({cam}), 1/z")
                     if tr.depth is not None else _label(_blank(tile_height, tile_height * 4 // 3, "no depth"), "depth"))
    gap = np.full((tiles[0].shape[0], 4, 3), 255, np.uint8)
    row = []
    for k, tile in enumerate(tiles):
        if k:
            row.append(gap)
        row.append(tile)
    return np.hstack(row)


def parse_frames(spec: str | None, n: int, default_count: int) -> list[int]:
    """Frame list from ``"0,5,9"`` or ``"start:stop[:step]"``; None -> ``default_count`` frames
    spread evenly over the sequence."""
    if spec is None:
        k = min(n, default_count)
        return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))
    try:
        if ":" in spec:
            parts = [int(p) if p else None for p in spec.split(":")]
            if len(parts) > 3:
                raise ValueError
            frames = list(range(n))[slice(*parts)]
        else:
            frames = [int(p) for p in spec.split(",") if p.strip()]
    except ValueError:
        raise TarmacError(f"--frames: expected a list like 0,10,20 or a range like 0:100:10 (got {spec!r})") from None
    bad = [f for f in frames if not 0 <= f < n]
    if bad:
        raise TarmacError(f"--frames: frame {bad[0]} out of range (the sequence has {n} frames)")
    if not frames:
        raise TarmacError(f"--frames {spec!r} selects no frame")
    return frames


def contact_sheet(seq: Sequence, frames: list[int], tile_height: int = 240) -> np.ndarray:
    rows = [frame_row(seq, i, tile_height) for i in frames]
    width = max(r.shape[1] for r in rows)
    out = []
    for k, r in enumerate(rows):
        if r.shape[1] < width:
            r = np.hstack([r, np.zeros((r.shape[0], width - r.shape[1], 3), np.uint8)])
        if k:
            out.append(np.full((4, width, 3), 255, np.uint8))
        out.append(r)
    return np.vstack(out)


def write_gif(path, rows: list[np.ndarray], fps: float = 10.0) -> None:
    """Animated GIF (looping) of BGR frames of equal size, through ``cv2.imwriteanimation``."""
    if not rows:
        raise TarmacError("no frames for the animation")
    anim = cv2.Animation()
    anim.frames = [np.ascontiguousarray(r) for r in rows]
    anim.durations = [int(round(1000.0 / fps))] * len(rows)
    anim.loop_count = 0
    if not cv2.imwriteanimation(str(path), anim):
        raise TarmacError(f"could not write the animation {path} (OpenCV built without GIF support?)")

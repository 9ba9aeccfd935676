"""The pilot's display frame (HMI) and its 30 result lines (thesis §5.10, Fig. 5.31, 5.33).

Like the SART DVI link, a display frame is a standard VESA 1152×864 RGB image; its first
:data:`DATA_LINES` lines carry the frame's results in the binary layout of ``docs/hmi.md``
(:func:`encode_results` / :func:`decode_results`), the rest is the picture. The *plain
picture form* (:func:`picture_form`) writes the same results as text over those lines, for
people and for lossy video.
"""

from __future__ import annotations

import struct
import zlib

import cv2
import numpy as np

from tarmac.errors import TarmacError

WIDTH, HEIGHT, DATA_LINES = 1152, 864, 30
CAPACITY = DATA_LINES * WIDTH * 3
MAGIC = b"TARMACHM"
VERSION = 1
#: Fixed part: magic, version, header size, frame, time, x, y, yaw, pose source, zone,
#: obstacle count, status flags, frames lost before, CRC-32.
_HEAD = struct.Struct("<8sHHIdddd BBH I H H I")
#: One obstacle: id, source, zone, x_near, x_far, y_min, y_max (m), bbox x0 y0 x1 y1 (display px), pixels.
_OBST = struct.Struct("<HBBffffHHHHI")
MAX_OBSTACLES = (CAPACITY - _HEAD.size) // _OBST.size

FLAG_NUC = 1 << 0  # IR NUC shutter frame: IR held from the last scene frame
FLAG_GAP = 1 << 1  # frames were dropped before this one (time-stamp gap)
FLAG_TRUTH_OBSTACLES = 1 << 2  # obstacles are ground truth (no detector stage)
FLAG_POSE_NOT_SLAM = 1 << 3  # pose from odometry / ground truth (no SLAM stage)
FLAG_WARNING = 1 << 4  # an obstacle is inside the aircraft's envelope
FLAG_IR_PLACEHOLDER = 1 << 5  # IR 16 -> 8 bit by the percentile-stretch placeholder
FLAG_CORE_ERROR = 1 << 6  # a core raised an error flag this frame
FLAG_NAMES = {FLAG_NUC: "NUC", FLAG_GAP: "GAP", FLAG_TRUTH_OBSTACLES: "TRUTH_OBST",
              FLAG_POSE_NOT_SLAM: "POSE_NOT_SLAM", FLAG_WARNING: "WARNING",
              FLAG_IR_PLACEHOLDER: "IR_PLACEHOLDER", FLAG_CORE_ERROR: "CORE_ERROR"}
POSE_SOURCES = {"none": 0, "ground truth": 1, "odometry": 2, "slam": 3}
OBST_SOURCES = {"truth": 0, "detector": 1}

# Display layout (pixels): fused view, bird's-eye view, text panels.
VIEW = (0, DATA_LINES, 768, 576)  # x, y, w, h
BEV = (768, DATA_LINES, 384, 480)
TEXT = (0, DATA_LINES + 576, 768, HEIGHT - DATA_LINES - 576)
STATUS = (768, DATA_LINES + 480, 384, HEIGHT - DATA_LINES - 480)


def flag_names(flags: int) -> list[str]:
    return [n for b, n in FLAG_NAMES.items() if flags & b]


def encode_results(res: dict) -> bytes:
    """The result bytes of one frame (``docs/hmi.md``); ``res`` as :func:`decode_results` returns."""
    obs = list(res.get("obstacles", []))
    if len(obs) > MAX_OBSTACLES:
        raise TarmacError(f"{len(obs)} obstacles do not fit the {DATA_LINES} result lines (max {MAX_OBSTACLES})")
    pose = res.get("pose") or (float("nan"),) * 3
    body = b"".join(_OBST.pack(int(o["id"]), OBST_SOURCES[o["source"]], int(o["zone"]),
                               o["x_near"], o["x_far"], o["y_min"], o["y_max"],
                               *(int(np.clip(round(v), 0, 65535)) for v in o["bbox"]), int(o["pixels"]))
                    for o in obs)

    def head(crc):
        return _HEAD.pack(MAGIC, VERSION, _HEAD.size, int(res["frame"]),
                          float("nan") if res.get("time") is None else float(res["time"]),
                          *(float(v) for v in pose),
                          POSE_SOURCES[res.get("pose_source", "none")], int(res["zone"]), len(obs),
                          int(res["flags"]), int(res.get("frames_lost_before", 0)), 0, crc)

    crc = zlib.crc32(head(0) + body)
    return head(crc) + body


def decode_results(data) -> dict:
    """Read the results back from a display frame (H×W×3 uint8) or from raw bytes.

    Raises TarmacError when the lines carry no valid record (magic, version, CRC-32).
    """
    if isinstance(data, np.ndarray):
        if data.shape != (HEIGHT, WIDTH, 3) or data.dtype != np.uint8:
            raise TarmacError(f"a display frame is {WIDTH}x{HEIGHT} RGB uint8, got {data.shape} {data.dtype}")
        raw = data[:DATA_LINES].tobytes()
    else:
        raw = bytes(data)
    if len(raw) < _HEAD.size or raw[:8] != MAGIC:
        raise TarmacError("no Tarmac HMI results in these lines (magic missing: a picture-form or lossy frame?)")
    (magic, version, hsize, frame, t, x, y, yaw, psrc, zone, n, flags, lost, _res, crc) = _HEAD.unpack_from(raw)
    if version != VERSION or hsize != _HEAD.size:
        raise TarmacError(f"HMI results version {version} (header {hsize} B) is not supported (version {VERSION})")
    end = _HEAD.size + n * _OBST.size
    if n > MAX_OBSTACLES or end > len(raw):
        raise TarmacError(f"HMI results claim {n} obstacles, more than the lines hold")
    zeroed = raw[: _HEAD.size - 4] + b"\0\0\0\0" + raw[_HEAD.size:end]
    if zlib.crc32(zeroed) != crc:
        raise TarmacError("HMI results fail their CRC-32 (corrupted lines)")
    src = {v: k for k, v in POSE_SOURCES.items()}[psrc]
    osrc = {v: k for k, v in OBST_SOURCES.items()}
    obs = []
    for k in range(n):
        (oid, os_, oz, xn, xf, y0, y1, b0, b1, b2, b3, pix) = _OBST.unpack_from(raw, _HEAD.size + k * _OBST.size)
        obs.append({"id": oid, "source": osrc[os_], "zone": oz, "x_near": xn, "x_far": xf,
                    "y_min": y0, "y_max": y1, "bbox": [b0, b1, b2, b3], "pixels": pix})
    return {"frame": frame, "time": None if np.isnan(t) else t,
            "pose": None if np.isnan(x) else (x, y, yaw), "pose_source": src, "zone": zone,
            "flags": flags, "frames_lost_before": lost, "obstacles": obs}


def write_results(frame: np.ndarray, res: dict) -> None:
    """Write the result bytes into the first lines of ``frame`` (zeros after them)."""
    b = encode_results(res)
    lines = np.zeros(CAPACITY, np.uint8)
    lines[: len(b)] = np.frombuffer(b, np.uint8)
    frame[:DATA_LINES] = lines.reshape(DATA_LINES, WIDTH, 3)


def picture_form(frame: np.ndarray, res: dict) -> np.ndarray:
    """The frame for people: the result lines replaced by a text bar with the same facts."""
    out = frame.copy()
    out[:DATA_LINES] = (24, 24, 24)
    t = "-" if res.get("time") is None else f"{res['time']:.3f} s"
    pose = res.get("pose")
    ps = "-" if pose is None else f"x {pose[0]:.1f} y {pose[1]:.1f} m hdg {np.degrees(pose[2]):.0f}"
    text = (f"TARMAC SART  frame {res['frame']}  t {t}  {ps} ({res.get('pose_source', 'none')})  "
            f"obstacles {len(res.get('obstacles', []))}  " + " ".join(flag_names(res["flags"])))
    _text(out, text, (6, 20), 0.45, (230, 230, 230))
    return out


def _text(img, s, org, scale=0.5, color=(255, 255, 255), thick=1):
    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, thick, cv2.LINE_AA)


#: Obstacles farther than this are outlined on the fused view without a label (clutter).
LABEL_RANGE_M = 80.0
ZONE_COLOURS = {0: (80, 220, 80), 1: (255, 190, 0), 2: (255, 40, 40)}  # RGB


def results_of(f: dict, pipeline) -> dict:
    """The HMI result record of a frame in the pipeline's state dict."""
    sx = VIEW[2] / pipeline.view_size[0]
    sy = VIEW[3] / pipeline.view_size[1]
    obs = []
    for o in f.get("obstacles", []):
        b = o["bbox"]
        obs.append({**{k: v for k, v in o.items() if not k.startswith("_")},
                    "bbox": [VIEW[0] + b[0] * sx, VIEW[1] + b[1] * sy, VIEW[0] + b[2] * sx, VIEW[1] + b[3] * sy]})
    return {"frame": f["index"], "time": f["time"], "pose": f.get("pose"), "pose_source": pipeline.pose_source,
            "zone": int(f.get("zone", 0)), "flags": int(f["flags"]), "frames_lost_before": int(f.get("lost", 0)),
            "obstacles": obs}


def compose(f: dict, pipeline) -> np.ndarray:
    """The display frame (binary result lines + picture) of one processed frame."""
    env = pipeline.envelope
    # a core's sticky error / reach flags, or a non-zero RTL status word
    if any(v.get("error") or v.get("reach_error") or v.get("status") for v in f["core_flags"].values()):
        f["flags"] |= FLAG_CORE_ERROR
    img = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    x, y, w, h = VIEW
    sx, sy = w / pipeline.view_size[0], h / pipeline.view_size[1]
    view = cv2.resize(f["fused"], (w, h), interpolation=cv2.INTER_AREA)
    for o in f.get("obstacles", []):
        col = ZONE_COLOURS[o["zone"]]
        for c in o.get("_outlines", []):
            pts = np.round(c * [sx, sy]).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(view, [pts], True, col, 2, cv2.LINE_AA)
        b = o["bbox"]
        if o["zone"] or o["x_near"] < LABEL_RANGE_M:  # far obstacles keep their outline, not a label
            _text(view, f"truth #{o['id']} {o['x_near']:.0f} m", (int(b[0] * sx), max(12, int(b[1] * sy) - 4)), 0.42, col)
    _text(view, "fused IR+VIS (max)  obstacles: TRUTH outlines (no detector yet)", (6, h - 8), 0.45, (255, 255, 0))
    img[y:y + h, x:x + w] = view

    bx, by, bw, bh = BEV
    if "bev" in f:
        bev = cv2.resize(f["bev"], (bw, bh), interpolation=cv2.INTER_AREA) if f["bev"].shape[:2] != (bh, bw) else f["bev"].copy()
    else:
        bev = np.zeros((bh, bw, 3), np.uint8)
    draw_envelope(bev, pipeline.bev, env)
    for o in f.get("obstacles", []):
        g = o.get("_ground")
        if g is not None and len(g):
            p = np.round(pipeline.bev.pixel_of_ground(g) * (bw / pipeline.bev.width)).astype(np.int32)
            if np.all((p[:, 1] < 0) | (p[:, 1] >= bh)):
                continue  # beyond the view: its label would be clutter
            hull = cv2.convexHull(p.reshape(-1, 1, 2))
            cv2.fillConvexPoly(bev, hull, ZONE_COLOURS[o["zone"]], cv2.LINE_AA)
    if f.get("zone", 0):
        cv2.rectangle(bev, (0, 0), (bw - 1, 34), (200, 0, 0), -1)
        _text(bev, f"WARNING: OBSTACLE IN {'GEAR TRACK' if f['zone'] == 2 else 'WINGSPAN'}", (8, 24), 0.6, (255, 255, 255), 2)
    _text(bev, f"bird's eye  {env.aircraft} span {env.span:.1f} m track {env.track:.2f} m", (4, bh - 8), 0.4, (255, 255, 0))
    img[by:by + bh, bx:bx + bw] = bev

    res = results_of(f, pipeline)
    tx, ty, tw, th = TEXT
    ts = "-" if f["time"] is None else "%.3f s" % f["time"]
    lines = [f"frame {f['index']}   t = {ts}"]
    p = f.get("pose")
    lines.append("position: -" if p is None else
                 f"position x {p[0]:8.2f} m  y {p[1]:8.2f} m  heading {np.degrees(p[2]):6.1f} deg  "
                 f"[{pipeline.pose_source.upper()}, not SLAM]")
    lines.append(f"obstacles (truth): {len(res['obstacles'])}   in envelope: "
                 + (", ".join(f"#{o['id']} {o['x_near']:.0f} m" for o in res["obstacles"] if o["zone"]) or "none"))
    lines.append("flags: " + (" ".join(flag_names(res["flags"])) or "-"))
    if f["flags"] & FLAG_NUC:
        lines.append("IR NUC shutter frame: IR image held from the last scene frame")
    if f.get("lost"):
        lines.append(f"{f['lost']} frame(s) dropped before this one (time-stamp gap)")
    for k, s in enumerate(lines):
        _text(img, s, (tx + 8, ty + 24 + 24 * k), 0.5, (230, 230, 230))
    sx0, sy0, _, _ = STATUS
    for k, (name, fl) in enumerate(f["core_flags"].items()):
        _text(img, f"{name}: " + (", ".join(f"{a}={int(b) if isinstance(b, bool) else b}" for a, b in fl.items()) or "ok"),
              (sx0 + 6, sy0 + 24 + 22 * k), 0.42, (200, 200, 200))
    write_results(img, res)
    return img


def draw_envelope(bev: np.ndarray, birdseye, env) -> None:
    """Wing-tip and gear-track lines of the envelope on a bird's-eye image."""
    for half, col in ((env.span / 2, ZONE_COLOURS[1]), (env.track / 2, ZONE_COLOURS[2])):
        for side in (-1, 1):
            a = birdseye.pixel_of_ground([[env.x_min, side * half], [env.x_min + env.lookahead, side * half]])
            s = bev.shape[1] / birdseye.width
            cv2.line(bev, tuple(int(v) for v in a[0] * s), tuple(int(v) for v in a[1] * s), col, 1, cv2.LINE_AA)
    a = birdseye.pixel_of_ground([[env.x_min + env.lookahead, -env.span / 2], [env.x_min + env.lookahead, env.span / 2]])
    s = bev.shape[1] / birdseye.width
    cv2.line(bev, tuple(int(v) for v in a[0] * s), tuple(int(v) for v in a[1] * s), ZONE_COLOURS[1], 1, cv2.LINE_AA)

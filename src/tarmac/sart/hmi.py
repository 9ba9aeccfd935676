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
VERSION = 2
#: Fixed part: magic, version, header size, frame, time, x, y, yaw, pose source, zone,
#: obstacle count, status flags, frames lost before, CRC-32.
_HEAD = struct.Struct("<8sHHIdddd BBH I H H I")
#: One obstacle: id, source, zone, x_near, x_far, y_min, y_max (m), bbox x0 y0 x1 y1 (display px), pixels.
_OBST = struct.Struct("<HBBffffHHHHI")
#: The LDF block (version 2), right after the fixed part: SLAM landmarks, matched, inliers,
#: Harris points, Sobel contour pixels, IPM blobs, reserved, pose sigmas x, y (m), heading (rad).
_LDF = struct.Struct("<HHHHIHHfff")
LDF_FIELDS = ("landmarks", "matched", "inliers", "points", "contour_px", "blobs")
MAX_OBSTACLES = (CAPACITY - _HEAD.size - _LDF.size) // _OBST.size

FLAG_NUC = 1 << 0  # IR NUC shutter frame: IR held from the last scene frame
FLAG_GAP = 1 << 1  # frames were dropped before this one (time-stamp gap)
FLAG_TRUTH_OBSTACLES = 1 << 2  # obstacles are ground truth (no detector stage)
FLAG_POSE_NOT_SLAM = 1 << 3  # pose from odometry / ground truth (no SLAM stage)
FLAG_WARNING = 1 << 4  # an obstacle is inside the aircraft's envelope
FLAG_IR_PLACEHOLDER = 1 << 5  # IR 16 -> 8 bit by the percentile-stretch placeholder
FLAG_CORE_ERROR = 1 << 6  # a core raised an error flag this frame
FLAG_SLAM_LOST = 1 << 7  # SLAM matched fewer than 2 landmarks: pose by prediction only
FLAG_NAMES = {FLAG_NUC: "NUC", FLAG_GAP: "GAP", FLAG_TRUTH_OBSTACLES: "TRUTH_OBST",
              FLAG_POSE_NOT_SLAM: "POSE_NOT_SLAM", FLAG_WARNING: "WARNING",
              FLAG_IR_PLACEHOLDER: "IR_PLACEHOLDER", FLAG_CORE_ERROR: "CORE_ERROR",
              FLAG_SLAM_LOST: "SLAM_LOST"}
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
    def clip(v, hi):  # np.clip's result for one number, without NumPy's per-call cost
        return int(min(max(v, 0), hi))

    body = b"".join(_OBST.pack(int(o["id"]), OBST_SOURCES[o["source"]], int(o["zone"]),
                               o["x_near"], o["x_far"], o["y_min"], o["y_max"],
                               *(clip(round(v), 65535) for v in o["bbox"]), int(o["pixels"]))
                    for o in obs)

    ldf = res.get("ldf") or {}
    sig = ldf.get("sigma") or (float("nan"),) * 3
    block = _LDF.pack(*(clip(ldf.get(k, 0), 2**32 - 1 if k == "contour_px" else 65535) for k in LDF_FIELDS),
                      0, *(float(v) for v in sig))
    body = block + body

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
    end = _HEAD.size + _LDF.size + n * _OBST.size
    if n > MAX_OBSTACLES or end > len(raw):
        raise TarmacError(f"HMI results claim {n} obstacles, more than the lines hold")
    zeroed = raw[: _HEAD.size - 4] + b"\0\0\0\0" + raw[_HEAD.size:end]
    if zlib.crc32(zeroed) != crc:
        raise TarmacError("HMI results fail their CRC-32 (corrupted lines)")
    src = {v: k for k, v in POSE_SOURCES.items()}[psrc]
    osrc = {v: k for k, v in OBST_SOURCES.items()}
    vals = _LDF.unpack_from(raw, _HEAD.size)
    ldf = {**dict(zip(LDF_FIELDS, vals[:len(LDF_FIELDS)])), "sigma": tuple(vals[len(LDF_FIELDS) + 1:])}
    if np.isnan(ldf["sigma"][0]):
        ldf["sigma"] = None
    obs = []
    for k in range(n):
        (oid, os_, oz, xn, xf, y0, y1, b0, b1, b2, b3, pix) = _OBST.unpack_from(raw, _HEAD.size + _LDF.size + k * _OBST.size)
        obs.append({"id": oid, "source": osrc[os_], "zone": oz, "x_near": xn, "x_far": xf,
                    "y_min": y0, "y_max": y1, "bbox": [b0, b1, b2, b3], "pixels": pix})
    return {"frame": frame, "time": None if np.isnan(t) else t,
            "pose": None if np.isnan(x) else (x, y, yaw), "pose_source": src, "zone": zone,
            "flags": flags, "frames_lost_before": lost, "ldf": ldf, "obstacles": obs}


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
    ldf = {"sigma": None}
    if "slam" in f:
        st = f["slam"]["stat"]
        ldf.update(landmarks=st["landmarks"], matched=st["matched"], inliers=st["inliers"],
                   sigma=f["slam"]["sigma"])
    if "points" in f:
        ldf["points"] = len(f["points"])
    if "contour" in f:
        ldf["contour_px"] = int(np.count_nonzero(f["contour"]))
    if f.get("ipm") is not None:
        ldf["blobs"] = len(f["ipm"]["blobs"])
    return {"frame": f["index"], "time": f["time"], "pose": f.get("pose"), "pose_source": pipeline.pose_source,
            "zone": int(f.get("zone", 0)), "flags": int(f["flags"]), "frames_lost_before": int(f.get("lost", 0)),
            "ldf": ldf, "obstacles": obs}


#: Sobel contour pixels on the fused view (RGB).
CONTOUR_COLOUR = (0, 230, 255)
#: The map panel: metres per pixel and its place (right of the text panel).
MAP = (468, DATA_LINES + 576, 300, HEIGHT - DATA_LINES - 576)
MAP_RES = 0.4


_PLANES: dict = {}


def _blend(img: np.ndarray, mask: np.ndarray, colour, alpha: float) -> None:
    """``img = (1 - alpha) img + alpha colour`` (rounded) where ``mask`` is non-zero, in place:
    whole-image OpenCV passes instead of boolean indexing (which costs ~15 ms at 768x576)."""
    if not mask.any():
        return
    key = (img.shape, tuple(colour))
    plane = _PLANES.get(key)
    if plane is None:
        plane = _PLANES[key] = np.full(img.shape, colour, np.uint8)
    tinted = cv2.addWeighted(img, 1.0 - alpha, plane, alpha, 0.0)
    cv2.copyTo(tinted, mask, img)


def compose(f: dict, pipeline) -> np.ndarray:
    """The display frame (binary result lines + picture) of one processed frame."""
    env = pipeline.envelope
    # a core's sticky error / reach flags, or a non-zero RTL status word
    if any(v.get("error") or v.get("reach_error") or v.get("status") for v in f["core_flags"].values()):
        f["flags"] |= FLAG_CORE_ERROR
    truth_shown = bool(f["flags"] & FLAG_TRUTH_OBSTACLES)
    img = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    x, y, w, h = VIEW
    sx, sy = w / pipeline.view_size[0], h / pipeline.view_size[1]
    # bilinear for the 3/4 scale: 1.1 ms against INTER_AREA's 5.4 ms (one core, 1024x768 RGB)
    view = cv2.resize(f["fused"], (w, h), interpolation=cv2.INTER_LINEAR)
    if "contour" in f:
        # the Sobel core's binary contours, kept where any source pixel of a display pixel is one
        c = cv2.resize(cv2.dilate(f["contour"], np.ones((2, 2), np.uint8)), (w, h), interpolation=cv2.INTER_NEAREST)
        _blend(view, c, CONTOUR_COLOUR, 0.5)
    for o in f.get("obstacles", []):
        col = ZONE_COLOURS[o["zone"]]
        for cnt in o.get("_outlines", []):
            pts = np.round(cnt * [sx, sy]).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(view, [pts], True, col, 2, cv2.LINE_AA)
        b = o["bbox"]
        if o["zone"] or o["x_near"] < LABEL_RANGE_M:  # far obstacles keep their outline, not a label
            tag = f"truth #{o['id']}" if truth_shown else f"#{o['id']}"
            _text(view, f"{tag} {o['x_near']:.0f} m", (int(b[0] * sx), max(12, int(b[1] * sy) - 4)), 0.42, col)
    caption = ("fused IR+VIS (max), Sobel contours, obstacles: "
               + ("TRUTH outlines (no detector on this checkout)" if truth_shown else "IPM detections"))
    _text(view, caption, (6, h - 8), 0.45, (255, 255, 0))
    img[y:y + h, x:x + w] = view

    bx, by, bw, bh = BEV
    if "bev" in f:
        bev = cv2.resize(f["bev"], (bw, bh), interpolation=cv2.INTER_AREA) if f["bev"].shape[:2] != (bh, bw) else f["bev"].copy()
    else:
        bev = np.zeros((bh, bw, 3), np.uint8)
    det = f.get("ipm")
    if det is not None:
        m = (det["mask"] > 0).astype(np.uint8)
        if m.shape != (bh, bw):
            m = cv2.resize(m, (bw, bh), interpolation=cv2.INTER_NEAREST)
        _blend(bev, m, (255, 0, 255), 0.6)
    draw_envelope(bev, pipeline.bev, env)
    for o in f.get("obstacles", []):
        g = o.get("_ground")
        if g is not None and len(g):
            p = np.round(pipeline.bev.pixel_of_ground(g) * (bw / pipeline.bev.width)).astype(np.int32)
            if np.all((p[:, 1] < 0) | (p[:, 1] >= bh)):
                continue  # beyond the view: its label would be clutter
            hull = cv2.convexHull(p.reshape(-1, 1, 2))
            cv2.polylines(bev, [hull], True, ZONE_COLOURS[o["zone"]], 2, cv2.LINE_AA)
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
    src = pipeline.pose_source.upper()
    lines.append("position: -" if p is None else f"x {p[0]:8.2f} m  y {p[1]:7.2f} m  hdg {np.degrees(p[2]):6.1f} deg [{src}]")
    if "slam" in f:
        sg, st = f["slam"]["sigma"], f["slam"]["stat"]
        lines.append(f"SLAM sigma {sg[0]:.2f}/{sg[1]:.2f} m {np.degrees(sg[2]):.2f} deg  "
                     f"landmarks {st['landmarks']} matched {st['matched']}")
    lines.append(f"obstacles ({'truth' if truth_shown else 'IPM'}): {len(res['obstacles'])}  in envelope: "
                 + (", ".join(f"#{o['id']} {o['x_near']:.0f} m" for o in res["obstacles"] if o["zone"]) or "none"))
    lines.append("flags: " + (" ".join(flag_names(res["flags"])) or "-"))
    if f["flags"] & FLAG_NUC:
        lines.append("IR NUC shutter frame: IR held")
    if f.get("lost"):
        lines.append(f"{f['lost']} frame(s) dropped before this one")
    for k, s in enumerate(lines):
        _text(img, s, (tx + 8, ty + 22 + 22 * k), 0.45, (230, 230, 230))
    draw_map(img, f, pipeline)
    sx0, sy0, _, _ = STATUS
    for k, (name, fl) in enumerate(f["core_flags"].items()):
        _text(img, f"{name}: " + (", ".join(f"{a}={int(b) if isinstance(b, bool) else b}" for a, b in fl.items()) or "ok"),
              (sx0 + 6, sy0 + 22 + 20 * k), 0.38, (200, 200, 200))
    write_results(img, res)
    return img


def airport_map(pipeline):
    """The airport's paved surface at :data:`MAP_RES` m/px (a synthetic sequence's layout,
    ``tarmac.scene.world``), with its origin; None for a sequence without a known layout."""
    cached = getattr(pipeline, "_map", False)
    if cached is not False:
        return cached
    pipeline._map = None
    seed = pipeline.seq.meta.get("seed")
    if seed is None or pipeline.seq.meta.get("generator") != "tarmac scene":
        return None
    from tarmac.scene.world import build_airport

    a = build_airport(int(seed))
    x0, y0, x1, y1 = a.bounds
    x0, y0, x1, y1 = x0 - 80, y0 - 80, x1 + 80, y1 + 80
    W, H = int((x1 - x0) / MAP_RES) + 1, int((y1 - y0) / MAP_RES) + 1
    m = np.full((H, W, 3), 30, np.uint8)

    def px(xy):  # north (world +y) up
        xy = np.asarray(xy, float)
        return np.c_[(xy[:, 0] - x0) / MAP_RES, (y1 - xy[:, 1]) / MAP_RES].round().astype(np.int32)

    for poly in a.pavement:
        cv2.fillPoly(m, [px(poly).reshape(-1, 1, 2)], (90, 90, 90))
    cv2.polylines(m, [px(a.route).reshape(-1, 1, 2)], False, (200, 170, 40), 1, cv2.LINE_AA)
    for o in a.obstacles:
        c = np.asarray(o.corners())[:, :2]
        cv2.fillConvexPoly(m, cv2.convexHull(px(c).reshape(-1, 1, 2)), (150, 60, 60))
    pipeline._map = (m, px)
    return pipeline._map


def draw_map(img, f, pipeline) -> None:
    """The map panel: the airport around the vehicle, its SLAM track and heading."""
    mx, my, mw, mh = MAP
    panel = np.full((mh, mw, 3), 20, np.uint8)
    am = airport_map(pipeline)
    p = f.get("pose")
    track = getattr(pipeline, "_track", None)
    if track is None:
        track = pipeline._track = []
    if p is not None:
        track.append(p[:2])
    if am is None or p is None:
        _text(panel, "no airport map" if am is None else "no pose", (8, 24), 0.45, (200, 200, 200))
    else:
        m, px = am
        c = px([p[:2]])[0]
        H, W = m.shape[:2]
        x0, y0 = c[0] - mw // 2, c[1] - mh // 2
        sub = np.full((mh, mw, 3), 30, np.uint8)
        a0, b0 = max(0, x0), max(0, y0)
        a1, b1 = min(W, x0 + mw), min(H, y0 + mh)
        if a1 > a0 and b1 > b0:
            sub[b0 - y0:b1 - y0, a0 - x0:a1 - x0] = m[b0:b1, a0:a1]
        panel = sub
        t = px(np.asarray(track[-600:])) - [x0, y0]
        if len(t) > 1:
            cv2.polylines(panel, [t.reshape(-1, 1, 2)], False, (80, 220, 80), 1, cv2.LINE_AA)
        ctr = (mw // 2, mh // 2)
        tip = (int(ctr[0] + 14 * np.cos(p[2])), int(ctr[1] - 14 * np.sin(p[2])))
        cv2.circle(panel, ctr, 4, (255, 255, 255), -1, cv2.LINE_AA)
        cv2.arrowedLine(panel, ctr, tip, (255, 255, 255), 2, cv2.LINE_AA, tipLength=0.4)
        _text(panel, f"map ({pipeline.pose_source}) {MAP_RES * mw:.0f} m wide, north up", (6, mh - 8), 0.38, (255, 255, 0))
    img[my:my + mh, mx:mx + mw] = panel


_ENVELOPE_LINES: dict = {}


def _envelope_lines(birdseye, env, width: int) -> list:
    """The envelope's lines (end points, colour) on a ``width``-pixel-wide bird's-eye image;
    fixed for a run, so kept per (bird's eye, envelope, width)."""
    key = (id(birdseye), birdseye.A.tobytes(), birdseye.width, env.span, env.track, env.x_min, env.lookahead, width)
    lines = _ENVELOPE_LINES.get(key)
    if lines is None:
        lines = []
        s = width / birdseye.width
        for half, col in ((env.span / 2, ZONE_COLOURS[1]), (env.track / 2, ZONE_COLOURS[2])):
            for side in (-1, 1):
                a = birdseye.pixel_of_ground([[env.x_min, side * half], [env.x_min + env.lookahead, side * half]])
                lines.append((tuple(int(v) for v in a[0] * s), tuple(int(v) for v in a[1] * s), col))
        a = birdseye.pixel_of_ground([[env.x_min + env.lookahead, -env.span / 2], [env.x_min + env.lookahead, env.span / 2]])
        lines.append((tuple(int(v) for v in a[0] * s), tuple(int(v) for v in a[1] * s), ZONE_COLOURS[1]))
        if len(_ENVELOPE_LINES) > 16:
            _ENVELOPE_LINES.clear()
        _ENVELOPE_LINES[key] = lines
    return lines


def draw_envelope(bev: np.ndarray, birdseye, env) -> None:
    """Wing-tip and gear-track lines of the envelope on a bird's-eye image."""
    for p0, p1, col in _envelope_lines(birdseye, env, bev.shape[1]):
        cv2.line(bev, p0, p1, col, 1, cv2.LINE_AA)

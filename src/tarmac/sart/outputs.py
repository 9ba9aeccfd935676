"""What ``tarmac run`` writes: the display video, key-frame PNGs, ``run.json``, the report."""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import cv2
import numpy as np

from tarmac.sart import hmi

VIDEO_NAME, JSON_NAME, REPORT_NAME = "display.mp4", "run.json", "report.html"


class VideoWriter:
    """H.264 MP4 of the display frames in their picture form (PyAV, libx264, yuv420p).

    Lossy: the binary result lines would not survive the chroma subsampling, so the video
    carries the picture form and the PNGs carry the exact frames.
    """

    def __init__(self, path: Path, fps: float):
        import av

        self.path = Path(path)
        self.container = av.open(str(self.path), mode="w")
        rate = max(1, int(round(fps)))
        self.stream = self.container.add_stream("libx264", rate=rate)
        self.stream.width, self.stream.height = hmi.WIDTH, hmi.HEIGHT
        self.stream.pix_fmt = "yuv420p"
        self.stream.options = {"crf": "23", "preset": "veryfast"}
        self.frames = 0

    def write(self, rgb: np.ndarray) -> None:
        import av

        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        for packet in self.stream.encode(frame):
            self.container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        for packet in self.stream.encode():
            self.container.mux(packet)
        self.container.close()


def save_png(path: Path, rgb: np.ndarray) -> None:
    if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")


def _clean(x):
    """JSON-safe values (NaN -> None, numpy scalars -> Python)."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items() if not str(k).startswith("_")}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path: Path, doc: dict) -> None:
    Path(path).write_text(json.dumps(_clean(doc), indent=1))


def _png_uri(rgb: np.ndarray, max_w: int | None = None) -> str:
    img = rgb
    if max_w and img.shape[1] > max_w:
        s = max_w / img.shape[1]
        img = cv2.resize(img, (max_w, int(round(img.shape[0] * s))), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return "data:image/png;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def _fig_uri(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def plots(doc: dict) -> dict:
    """Trajectory vs ground truth and per-stage time per frame, as PNG data URIs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = doc["frames"]
    out = {}
    est = np.array([f["pose"][:2] for f in frames if f.get("pose")], float).reshape(-1, 2)
    gt = np.array([f["pose_truth"][:2] for f in frames if f.get("pose_truth")], float).reshape(-1, 2)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    if len(gt):
        ax.plot(gt[:, 0], gt[:, 1], "k-", lw=2, label="ground truth")
    if len(est):
        ax.plot(est[:, 0], est[:, 1], "r--", lw=1.5, label=f"pose ({doc['pose_source']})")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.axis("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title("trajectory")
    out["trajectory"] = _fig_uri(fig)
    plt.close(fig)
    sc = [(f["index"], f["detection"]) for f in frames if f.get("detection")]
    if sc:
        fig, ax = plt.subplots(figsize=(7, 3))
        i = [k for k, _ in sc]
        ax.plot(i, [d["detected"] / d["objects"] if d["objects"] else np.nan for _, d in sc], "g.-",
                label="detection rate (objects detected / scored)")
        ax2 = ax.twinx()
        ax2.bar(i, [d["false_alarms"] for _, d in sc], color="r", alpha=0.35, width=0.8, label="false alarms")
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel("frame")
        ax.set_ylabel("detection rate")
        ax2.set_ylabel("false alarms (blobs)")
        ax.set_title("IPM obstacles against the truth, per frame")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
        out["detection"] = _fig_uri(fig)
        plt.close(fig)
    pe = [(f["index"], np.hypot(f["pose"][0] - f["pose_truth"][0], f["pose"][1] - f["pose_truth"][1]))
          for f in frames if f.get("pose") and f.get("pose_truth")]
    if pe:
        fig, ax = plt.subplots(figsize=(7, 2.6))
        ax.plot([k for k, _ in pe], [e for _, e in pe], "r.-")
        ax.set_xlabel("frame")
        ax.set_ylabel("position error (m)")
        ax.set_title(f"pose ({doc['pose_source']}) against the ground truth")
        ax.grid(alpha=0.3)
        out["pose_error"] = _fig_uri(fig)
        plt.close(fig)
    names = [n for n in frames[0]["times_ms"] if n != "frame"] if frames else []
    fig, ax = plt.subplots(figsize=(7, 3.5))
    idx = [f["index"] for f in frames]
    bottom = np.zeros(len(frames))
    for n in names:
        v = np.array([f["times_ms"].get(n, 0.0) for f in frames])
        ax.bar(idx, v, bottom=bottom, label=n, width=0.9)
        bottom += v
    ax.set_xlabel("frame")
    ax.set_ylabel("ms")
    if frames and "frame" in frames[0]["times_ms"]:
        ax.plot(idx, [f["times_ms"]["frame"] for f in frames], "k.-", lw=1, label="frame (wall; lanes overlap)")
    ax.set_title("time per stage per frame (stacked: the sum of the stages)")
    ax.legend(fontsize=7, ncol=3)
    out["stage_times"] = _fig_uri(fig)
    plt.close(fig)
    return out


def _table(rows, head) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def write_report(path: Path, doc: dict, key_frames: dict) -> None:
    """One self-contained HTML page (every image a data URI)."""
    p = plots(doc)
    m = doc["metrics"]
    parts = [f"<h1>Tarmac SART run</h1><p>{html.escape(doc['summary'])}</p>"]
    notes = doc.get("notes", [])
    if notes:
        parts.append("<h2>Notes</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    st = doc["stages"]
    parts.append("<h2>Stages</h2>" + _table(
        [(s["name"], s["kind"], s["core"] or "-", s["note"], f"{doc['stage_ms_mean'].get(s['name'], 0):.2f}")
         for s in st["ran"]], ("stage", "kind", "core", "what", "mean ms/frame")))
    if st["absent"]:
        parts.append("<p>Not on this checkout (their place in the loop is kept): "
                     + "; ".join(f"<b>{html.escape(k)}</b>: {html.escape(v)}" for k, v in st["absent"].items()) + "</p>")
    head = []
    if isinstance(m.get("detection"), dict):
        d = m["detection"]
        rate = "-" if d["detection_rate"] is None else f"{100 * d['detection_rate']:.0f} %"
        head.append(f"obstacles (IPM): detected {d['detected']} of {d['object_frames']} object-frames ({rate}) over "
                    f"{d['frames_scored']} scored frames; {d['false_alarms_per_frame']:.2f} false alarms per frame; "
                    f"false-alarm pixel rate {100 * d['fp_pixel_rate']:.2f} %")
    elif "detection" in m:
        head.append("obstacles: " + str(m["detection"]))
    if "pose_error_m" in m:
        e = m["pose_error_m"]
        extra = f" (odometry alone: {e['odometry_ate_rmse']:.3f} m)" if "odometry_ate_rmse" in e else ""
        head.append(f"pose ({e['source']}): ATE {e['ate_rmse']:.3f} m RMSE, max {e['max']:.3f} m, final "
                    f"{e['final']:.3f} m over {e.get('path_length_m', 0):.1f} m{extra}")
    faults = []
    faults.append("NUC shutter frames: " + (", ".join(str(k) for k in m.get("nuc_frames", [])) or "none")
                  + " (IR held from the last scene frame; SLAM runs on the visible view)")
    faults.append("dropped frames: " + (", ".join(f"{v} dropped frame(s) before frame {k}"
                                                  for k, v in m.get("gaps", {}).items()) or "none") + " (found from the frame times; SLAM predicts over the gap)")
    skipped = [(f["index"], f["core_flags"]["ipm"].get("reason", "")) for f in doc["frames"]
               if f.get("core_flags", {}).get("ipm", {}).get("primed") == 0]
    if skipped:
        faults.append("IPM not compared on frames " + ", ".join(f"{k} ({r})" for k, r in skipped)
                      + "; the display holds the last detection there")
    parts.append("<h2>Results</h2><ul>" + "".join(f"<li>{html.escape(t)}</li>" for t in head + faults) + "</ul>")
    parts.append("<h2>Metrics</h2>" + _table([(k, json.dumps(_clean(v))) for k, v in m.items()], ("metric", "value")))
    parts.append(f"<h2>Trajectory</h2><img alt='trajectory' src='{p['trajectory']}'>")
    if "pose_error" in p:
        parts.append(f"<img alt='pose error' src='{p['pose_error']}'>")
    if "detection" in p:
        parts.append(f"<h2>Detection and false alarms per frame</h2><img alt='detection' src='{p['detection']}'>")
    parts.append(f"<h2>Time per stage</h2><img alt='stage times' src='{p['stage_times']}'>")
    parts.append("<h2>Key frames</h2>")
    for label, img in key_frames.items():
        parts.append(f"<figure><img alt='{html.escape(label)}' src='{_png_uri(img, 860)}'>"
                     f"<figcaption>{html.escape(label)}</figcaption></figure>")
    rows = []
    for f in doc["frames"]:
        core = "; ".join(f"{c}: " + (",".join(f"{k}={v}" for k, v in fl.items()) or "ok") for c, fl in f["core_flags"].items())
        d = f.get("detection")
        perr = "-"
        if f.get("pose") and f.get("pose_truth"):
            perr = f"{np.hypot(f['pose'][0] - f['pose_truth'][0], f['pose'][1] - f['pose_truth'][1]):.3f}"
        rows.append((f["index"], "-" if f["time"] is None else f"{f['time']:.3f}", " ".join(hmi.flag_names(f["flags"])),
                     f["frames_lost_before"], f["zone_name"], f["n_obstacles"],
                     "-" if not d else f"{d['detected']}/{d['objects']}", "-" if not d else d["false_alarms"],
                     perr, f"{f['times_ms'].get('frame', sum(f['times_ms'].values())):.1f}", core))
    parts.append("<h2>Per frame</h2>" + _table(rows, ("frame", "t (s)", "status flags", "lost before", "envelope",
                                                       "obstacles", "detected / truth objects", "false alarms",
                                                       "pose error (m)", "ms", "core flags")))
    style = ("body{font-family:sans-serif;margin:1.5em;max-width:1100px}table{border-collapse:collapse;font-size:12px}"
             "td,th{border:1px solid #bbb;padding:2px 6px}img{max-width:100%}figure{display:inline-block;margin:4px}")
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Tarmac SART run</title>"
            f"<style>{style}</style></head><body>{''.join(parts)}</body></html>")
    Path(path).write_text(page)

"""``tarmac run`` as a library function: a sequence in, the display video, PNGs, ``run.json``
and the report out."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from tarmac.errors import TarmacError
from tarmac.sart import hmi, outputs
from tarmac.sart.aircraft import envelope_for
from tarmac.sart.pipeline import Pipeline, registration_error, zone_name

#: The built-in sequence: taxiing at ~7 m/s towards an aircraft's wing across the taxiway
#: (x 136-142 m) and a cone on the centre line's side, half-size sensors (IR 512x384,
#: visible 480x360) so that rendering and running it take about a minute on 2 cores; one NUC
#: shutter frame (camera frame 31) and one dropped frame (camera frame 20).
BUILTIN = {"frames": 40, "scale": 0.5, "start": 16.5, "nuc_period": 32, "drop_frames": (20,), "seed": 0}


def builtin_sequence(out_dir: Path, *, preset: str = "night-fog", frames: int | None = None,
                     progress: bool = True) -> Path:
    """Render the built-in sequence into ``out_dir`` (replacing an earlier one there)."""
    from tarmac.scene.generate import generate_sequence

    b = dict(BUILTIN)
    n = int(frames) if frames is not None else b["frames"]
    drops = tuple(k for k in b["drop_frames"] if 0 < k < n)
    return generate_sequence(out_dir, preset=preset, frames=n, seed=b["seed"], progress=progress,
                             nuc_period=b["nuc_period"], scale=b["scale"], start=b["start"],
                             force=True, drop_frames=drops)


def _key_frames(results, n_frames):
    """Frames the report shows: first, each NUC frame, each frame after a gap, the first
    warning, last (a frame already chosen keeps its first label)."""
    keys = {0: "first frame"}
    warned = False
    for r in results:
        if r.flags & hmi.FLAG_NUC:
            keys.setdefault(r.index, "NUC shutter frame (IR held)")
        if r.frames_lost_before:
            keys.setdefault(r.index, f"after {r.frames_lost_before} dropped frame(s)")
        if r.zone and not warned:
            warned = True
            keys.setdefault(r.index, "first envelope warning")
    keys.setdefault(n_frames - 1, "last frame")
    return dict(sorted(keys.items()))


def run_sequence(seq_dir, out_dir, *, frames: int | None = None, backend: str = "model",
                 aircraft: str = "A320", lookahead: float = 40.0, progress: bool = True,
                 keep_arrays: bool = False, log=print, flat_field: bool = True) -> dict:
    """Run the SART pipeline on a sequence folder; returns the ``run.json`` document
    (with ``_results``, the per-frame :class:`FrameResult` objects, when ``keep_arrays``)."""
    from tqdm import tqdm

    from tarmac.scene.sequence import load_sequence

    out = Path(out_dir)
    seq_path = Path(seq_dir)
    if not seq_path.is_dir():
        raise TarmacError(f"{seq_path}: not a folder (tarmac run takes a sequence folder, docs/scene.md)")
    try:
        seq = load_sequence(seq_path)
    except TarmacError as exc:
        raise TarmacError(f"{seq_path} is not a usable sequence folder: {exc}") from None
    env = envelope_for(aircraft, lookahead)
    n = len(seq) if frames is None else int(frames)
    if not 1 <= n <= len(seq):
        raise TarmacError(f"--frames must be within 1 .. {len(seq)} for this sequence (got {frames})")
    pipe = Pipeline(seq, env, backend=backend, flat_field=flat_field)
    pipe.plan(n)
    notes = []
    if pipe.top is not None:
        pipe.top.progress = progress
        from tarmac.sart.frontend import COVERS, NOT_COVERED

        notes.append(f"--backend rtl: {', '.join(COVERS)} on the SART top (tarmac_sart_top, compiled Verilator "
                     f"fast path, {n} frames from reset, build {pipe.top.params}); on their per-core RTL: "
                     + "; ".join(f"{k}: {v}" for k, v in NOT_COVERED.items()))
        notes += pipe.top.notes
        for t in notes[-1 - len(pipe.top.notes):]:
            log("note: " + t)
    if not pipe.has_truth:
        notes.append("this sequence has no ground truth (truth/vis/ absent): obstacle and registration "
                     "metrics are skipped")
        log("note: " + notes[-1])
    if seq.poses is None:
        notes.append("no groundtruth.csv: trajectory error skipped")
    absent = pipe.stage_report()["absent"]
    if absent:
        notes.append("not run on this checkout / sequence: " + ", ".join(absent) + " (run.json stages.absent; "
                     f"the pose is from {pipe.pose_source}"
                     + (", the obstacles are ground-truth outlines" if pipe.ipm is None else "") + ")")
    out.mkdir(parents=True, exist_ok=True)
    pipe.warm_up()
    video = outputs.VideoWriter(out / outputs.VIDEO_NAME, fps=_fps(seq))
    results = []
    t0 = time.perf_counter()
    bar = tqdm(range(n), desc="tarmac run", unit="frame", disable=not progress)
    # frames in flight on the pipeline's two threads while this one writes the video
    frames = pipe.run_frames(range(n), keep_arrays=keep_arrays)
    try:
        for i, r in zip(bar, frames):
            res = hmi.decode_results(r.arrays["display"])
            video.write(hmi.picture_form(r.arrays["display"], res))
            results.append(r)
            if not keep_arrays:
                first_warning = bool(r.zone) and not any(q.zone for q in results[:-1])
                keep = i in (0, n - 1) or first_warning or r.flags & (hmi.FLAG_NUC | hmi.FLAG_GAP)
                r.arrays = {"display": r.arrays["display"]} if keep else {}
    finally:
        frames.close()
        video.close()
        pipe.close()
    wall = time.perf_counter() - t0
    if pipe.top is not None and pipe.top.report:
        t = pipe.top.report
        log(f"SART top: {t['cycles']} cycles in {t['sim_s']:.1f} s = {t['cycles_per_s'] / 1e6:.3f} M cycles/s "
            f"({t['cycles_per_frame']:.0f} per frame), status_err 0x{t['status_err']:04x}")
    keys = _key_frames(results, n)
    key_imgs = {}
    for i, label in keys.items():
        r = results[i]
        disp = r.arrays["display"]  # kept in the loop (the filters' state forbids a re-run)
        outputs.save_png(out / f"hmi_{i:06d}.png", disp)  # exact: the result lines decode
        pic = hmi.picture_form(disp, hmi.decode_results(disp))
        outputs.save_png(out / f"frame_{i:06d}.png", pic)
        key_imgs[f"frame {i}: {label}"] = pic
    doc = _document(seq, pipe, results, n, wall, backend, env, notes, keys)
    outputs.write_json(out / outputs.JSON_NAME, doc)
    outputs.write_report(out / outputs.REPORT_NAME, doc, key_imgs)
    if keep_arrays:
        doc["_results"] = results
        doc["_pipeline"] = pipe
    return doc


def _fps(seq) -> float:
    if seq.times is not None and len(seq.times) > 1:
        return 1.0 / float(np.median(np.diff(seq.times)))
    return float(seq.meta.get("fps", 30.0))


def _document(seq, pipe, results, n, wall, backend, env, notes, keys) -> dict:
    frames = []
    for r in results:
        frames.append({"index": r.index, "time": r.time, "flags": r.flags, "flag_names": hmi.flag_names(r.flags),
                       "frames_lost_before": r.frames_lost_before, "zone": r.zone, "zone_name": zone_name(r.zone),
                       "pose": r.pose, "pose_truth": r.pose_truth, "n_obstacles": len(r.obstacles),
                       "obstacles": [{k: v for k, v in o.items() if not k.startswith("_")} for o in r.obstacles],
                       "truth_obstacle_pixels": r.truth_obstacle_pixels, "core_flags": r.core_flags,
                       "truth_zone": r.truth_zone, "detection": r.score, "slam": r.slam,
                       "times_ms": r.times_ms})
    names = list(results[0].times_ms) if results else []
    stage_ms = {k: float(np.mean([r.times_ms[k] for r in results])) for k in names}
    metrics = {"frames": n, "wall_s": wall, "frames_per_s": n / wall if wall > 0 else None,
               "nuc_frames": [r.index for r in results if r.flags & hmi.FLAG_NUC],
               "gaps": {str(r.index): r.frames_lost_before for r in results if r.frames_lost_before},
               "warning_frames": [r.index for r in results if r.zone]}
    scored = [r.score for r in results if r.score is not None]
    if pipe.ipm is None:
        metrics["detection"] = ("not measured: the IPM cores (warp, ipm_diff, morph) are not on this checkout; "
                                "obstacles shown are ground truth")
    elif not scored:
        metrics["detection"] = ("not measured: no truth on this sequence" if not pipe.has_truth or seq.poses is None
                                else f"not measured: fewer than {pipe.ipm.s.step + 1} frames")
    else:
        objs = [o for sc in scored for o in sc["per_object"] if o["scored"]]
        free = sum(sc["free_px"] for sc in scored)
        by_cls = {}
        for o in objs:
            d = by_cls.setdefault(o["cls"], [0, 0])
            d[0] += 1
            d[1] += int(o["detected"])
        metrics["detection"] = {
            "frames_scored": len(scored), "object_frames": len(objs), "detected": sum(o["detected"] for o in objs),
            "detection_rate": (sum(o["detected"] for o in objs) / len(objs)) if objs else None,
            "false_alarms": sum(sc["false_alarms"] for sc in scored),
            "false_alarms_per_frame": sum(sc["false_alarms"] for sc in scored) / len(scored),
            "fp_pixel_rate": sum(sc["fp_px"] for sc in scored) / max(1, free),
            "objects_detected_at_least_once": sorted({o["id"] for o in objs if o["detected"]}),
            "objects_scored": sorted({o["id"] for o in objs}),
            "by_class": {k: {"object_frames": v[0], "detected": v[1]} for k, v in sorted(by_cls.items())},
            "unscored_no_region": sorted({o["id"] for sc in scored for o in sc["per_object"] if not o["scored"]}),
            "scoring": "tarmac.ipm.truth on the display's grid: an object is detected when the mask covers >= 20 px "
                       "or 10 % of its region; a blob < 10 % inside every region is a false alarm"}
        tz = [(r.truth_zone, r.zone) for r in results if r.truth_zone is not None and r.score is not None]
        metrics["warning_vs_truth"] = {
            "frames": len(tz), "truth_in_envelope": sum(a > 0 for a, _ in tz),
            "warned_and_truth": sum(a > 0 and b > 0 for a, b in tz),
            "warned_without_truth": sum(a == 0 and b > 0 for a, b in tz),
            "note": "truth counts every obstacle point <= 6 m high in the corridor, wings included, "
                    "which IPM cannot see (nothing of them on the ground)"}
    slam_rows = [r.slam for r in results if r.slam is not None]
    if slam_rows:
        metrics["slam"] = {"mean_landmarks": float(np.mean([s_["landmarks"] for s_ in slam_rows])),
                           "mean_matched": float(np.mean([s_["matched"] for s_ in slam_rows])),
                           "lost_frames": [r.index for r in results if r.flags & hmi.FLAG_SLAM_LOST]}
    nuc_meta = int(seq.meta.get("nuc_period", 0) or 0)
    if nuc_meta:
        metrics["nuc_frames_expected"] = "every %d-th camera frame (meta.yaml nuc_period)" % nuc_meta
    if seq.meta.get("dropped_frames"):
        metrics["dropped_frames_in_meta"] = list(seq.meta["dropped_frames"])
    if pipe.has_truth:
        metrics["registration_ground_error_ir_px"] = registration_error(seq, pipe.reg)
        px = [r.truth_obstacle_pixels or 0 for r in results]
        metrics["truth_coverage"] = {
            "frames_with_truth_obstacles": int(sum(p > 0 for p in px)),
            "mean_obstacle_pixel_fraction": float(np.mean(px) / (seq.calib["vis"].width * seq.calib["vis"].height)),
            "obstacles_seen": sorted({o["id"] for r in results for o in r.obstacles})}
    if seq.poses is not None:
        est = np.array([r.pose[:2] for r in results if r.pose is not None and r.pose_truth is not None], float)
        gt = np.array([r.pose_truth[:2] for r in results if r.pose is not None and r.pose_truth is not None], float)
        if len(est):
            e = np.hypot(*(est - gt).T)
            metrics["pose_error_m"] = {"source": pipe.pose_source, "ate_rmse": float(np.sqrt(np.mean(e ** 2))),
                                       "max": float(e.max()), "final": float(e[-1]),
                                       "path_length_m": float(np.sum(np.hypot(*np.diff(gt, axis=0).T))) if len(gt) > 1 else 0.0,
                                       "alignment": "none (the filter starts at the first frame's true pose)"}
            od = seq.odometry
            if od is not None and od.x is not None and pipe.pose_source != "odometry":
                idx = [r.index for r in results if r.pose_truth is not None]
                eo = np.hypot(np.asarray(od.x)[idx] - gt[:, 0], np.asarray(od.y)[idx] - gt[:, 1])
                metrics["pose_error_m"]["odometry_ate_rmse"] = float(np.sqrt(np.mean(eo ** 2)))
    summary = (f"{seq.path}: {n} of {len(seq)} frames, backend {backend}, aircraft {env.aircraft} "
               f"(span {env.span} m, track {env.track} m, {env.lookahead:g} m ahead); {n / wall:.2f} frames/s; "
               f"{len(metrics['warning_frames'])} frames with an envelope warning, "
               f"NUC frames {metrics['nuc_frames'] or 'none'}, "
               f"dropped-frame gaps before frames {list(metrics['gaps']) or 'none'}")
    return {"format": "tarmac-run", "version": 1, "sequence": str(seq.path), "backend": backend,
            "aircraft": {"type": env.aircraft, "span_m": env.span, "track_m": env.track,
                         "lookahead_m": env.lookahead},
            "pose_source": pipe.pose_source, "tables": pipe.table_info, "stages": pipe.stage_report(),
            "stage_ms_mean": stage_ms, "metrics": metrics, "notes": notes, "summary": summary,
            "key_frames": {str(k): v for k, v in keys.items()},
            "outputs": {"video": outputs.VIDEO_NAME, "report": outputs.REPORT_NAME,
                        "pngs": [f"hmi_{k:06d}.png" for k in keys] + [f"frame_{k:06d}.png" for k in keys]},
            "frames": frames}

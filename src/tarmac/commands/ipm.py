"""``tarmac ipm``: obstacle detection by inverse perspective mapping on a sequence.

    tarmac ipm --mode mono|stereo SEQ_DIR OUT_DIR [--threshold T] [--erode K] [--dilate K]
               [--step N] [--motion truth|odometry] [--motion-error DX DY DYAW_DEG]
               [--range-m XMIN XMAX YMIN YMAX] [--resolution-m R] [--frames A:B]
               [--backend model|rtl]

Mono: each visible frame's bird's-eye view against the view ``--step`` frames earlier, warped
by the ego-motion homography of the ground plane (eq. 4.1). Stereo: the right camera's view
against the left camera's (``vis_right/``, ``tarmac scene --stereo``). Then the thresholded
difference, erosion and dilation, and blobs. Writes ``OUT_DIR/mask/NNNNNN.png`` (the
obstacle mask on the ground grid, far at the top), ``OUT_DIR/overlay/NNNNNN.png`` (view,
mask in red, truth regions outlined in green), ``OUT_DIR/blobs.csv`` (the obstacle map in
metres, vehicle frame) and, when the sequence has ground truth, ``OUT_DIR/objects.csv`` and
``OUT_DIR/metrics.json`` (per-object detection, false alarms, mask IoU: docs/cores/ipm.md).
"""

from __future__ import annotations

from tarmac.commands import add_command, frame_range


def register(sub):
    p = add_command(sub, "ipm", "obstacle detection by inverse perspective mapping (mono or stereo)", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR")
    p.add_argument("out_dir", metavar="OUT_DIR")
    p.add_argument("--mode", choices=("mono", "stereo"), default="mono")
    p.add_argument("--threshold", type=int, default=16, help="|a - b| >= T marks a pixel (default 16)")
    p.add_argument("--erode", type=int, default=3, help="erosion size 0/3/5/7 (default 3)")
    p.add_argument("--dilate", type=int, default=5, help="dilation size 0/3/5/7 (default 5)")
    p.add_argument("--min-area", type=int, default=12, help="smallest blob kept, grid pixels (default 12)")
    p.add_argument("--step", type=int, default=4, help="mono: frames between the two views (default 4)")
    p.add_argument("--motion", choices=("truth", "odometry"), default="truth",
                   help="mono: ego motion from the true poses or the dead-reckoned odometry")
    p.add_argument("--motion-error", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("DX", "DY", "DYAW"),
                   help="mono: error added to the ego motion (m, m, degrees), to probe its effect")
    p.add_argument("--range-m", type=float, nargs=4, default=(4.0, 30.0, -8.0, 8.0),
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX"), help="ground grid in metres (default 4 30 -8 8)")
    p.add_argument("--resolution-m", type=float, default=0.1, metavar="R", help="metres per grid pixel (default 0.1)")
    p.add_argument("--frames", type=frame_range, default=(0, None), metavar="A:B", help="frames A … B-1 only")
    p.add_argument("--backend", choices=("model", "rtl"), default="model")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    import csv
    import json
    from pathlib import Path

    from tqdm import tqdm

    from tarmac.errors import TarmacError
    from tarmac.ipm.pipeline import Ipm, IpmSettings
    from tarmac.scene.sequence import load_sequence

    s = IpmSettings(mode=args.mode, range_m=tuple(args.range_m), resolution_m=args.resolution_m,
                    thresh=args.threshold, erode=args.erode, dilate=args.dilate, min_area=args.min_area,
                    step=args.step, motion=args.motion, motion_error=tuple(args.motion_error), backend=args.backend)
    s.check()
    seq = load_sequence(args.seq_dir)
    ipm = Ipm(seq, s)
    a, b = args.frames
    frames = [i for i in ipm.frames() if i >= a and (b is None or i < b)]
    if not frames:
        raise TarmacError(f"ipm: no frame to process in {a}:{'' if b is None else b} "
                          f"({len(seq)} frames{', step ' + str(s.step) if s.mode == 'mono' else ''})")
    truth = None
    try:
        from tarmac.ipm.truth import GridTruth

        truth = GridTruth(ipm)
    except ValueError as exc:
        print(f"no metrics: {exc}")
    out = Path(args.out_dir)
    (out / "mask").mkdir(parents=True, exist_ok=True)
    (out / "overlay").mkdir(exist_ok=True)
    from tarmac.images import write_image
    from tarmac.ipm.render import overlay

    blob_rows, frame_scores, obj_scores = [], [], []
    for i in tqdm(frames, desc=f"tarmac ipm {s.mode}", unit="frame", disable=args.no_progress):
        det = ipm.detect(i)
        region = None
        if truth is not None:
            fs, objs = truth.score(det)
            frame_scores.append(fs)
            obj_scores += objs
            region = truth.region(i)
        write_image(out / "mask" / f"{i:06d}.png", det.mask)
        write_image(out / "overlay" / f"{i:06d}.png", overlay(det, region))
        for k, bl in enumerate(det.blobs):
            blob_rows.append((i, k, bl.area, *bl.bbox, round(bl.near_xy_m[0], 3), round(bl.near_xy_m[1], 3)))
    with open(out / "blobs.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("frame", "blob", "area_px", "x_px", "y_px", "w_px", "h_px", "near_x_m", "near_y_m"))
        w.writerows(blob_rows)
    msg = f"{len(frames)} frames, {s.mode} IPM, grid {ipm.view.width}x{ipm.view.height} at {s.resolution_m:g} m/px"
    if truth is not None:
        from tarmac.ipm.truth import as_rows, summary

        rows = as_rows(obj_scores)
        if rows:
            with open(out / "objects.csv", "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
        summ = summary(frame_scores, obj_scores)
        (out / "metrics.json").write_text(json.dumps({"settings": {k: v for k, v in vars(s).items()},
                                                      "summary": summ, "frames": as_rows(frame_scores)}, indent=1))
        msg += (f"; objects detected {summ['detected']}/{summ['objects']} ({100 * summ['detection_rate']:.1f} %), "
                f"false alarms {summ['false_alarms_per_frame']:.2f}/frame, mask IoU {summ['mean_iou']:.3f}")
    print(msg + f" -> {out}")
    return 0

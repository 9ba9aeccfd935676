"""``tarmac slam``: monocular EKF-SLAM (RT-SLAM style) over a sequence folder.

    tarmac slam SEQ_DIR -o OUT_DIR [--camera ir|vis] [--motion imu|odometry|none] [--backend model|rtl]
                        [--fault drop:K] [--fault flat:K] [--fault gain:K:A:B]

writes ``OUT_DIR/trajectory.tum`` (vehicle in the world frame, TUM), ``dead_reckoning.tum`` (the
same motion model without vision), ``landmarks.csv`` (map), ``frames.csv`` (per-frame statistics,
step timings and events such as gap / flat / lost) and ``stats.yaml``.  The filter starts at the
ground-truth pose of the first frame when the sequence has one (else the identity).
``--backend rtl``: each frame's active search runs on the active-search RTL core (Verilator +
cocotb, :func:`tarmac.sim.active_search_rtl.slam_searcher`: 32 requests a frame, 4 KiB capture),
one simulation a frame; bit-exact with the model, so the trajectory is the model backend's
(``tests/slam/test_slam.py::test_slam_rtl_backend_equals_model``), only slower.
"""

from __future__ import annotations

import time
from pathlib import Path

from tarmac.commands import add_command
from tarmac.errors import TarmacError


def register(sub):
    p = add_command(sub, "slam", "EKF-SLAM over a sequence: TUM trajectory, landmark map, statistics", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR")
    p.add_argument("-o", "--out", required=True, metavar="OUT_DIR")
    p.add_argument("--camera", choices=("ir", "vis"), default="ir")
    p.add_argument("--motion", choices=("imu", "odometry", "none"), default="odometry")
    p.add_argument("--backend", choices=("model", "rtl"), default="model")
    p.add_argument("--max-landmarks", type=int, default=30)
    p.add_argument("--rho0", type=float, default=0.05, help="initial inverse depth of a new landmark, 1/m (default 0.05: 20 m)")
    p.add_argument("--sigma-rho", type=float, default=0.08, help="its standard deviation, 1/m (default 0.08)")
    p.add_argument("--ground-sigma", type=float, default=0.0, metavar="M",
                   help="ground vehicle: hold the height to the start's within M metres (default 0: off)")
    p.add_argument("--level-sigma", type=float, default=None, metavar="RAD",
                   help="hold roll and pitch to 0 within RAD (a vehicle on a flat apron; default: 0.005 with "
                        "--motion odometry, the planar ground-vehicle model, else 0: off)")
    p.add_argument("--ground-points", type=float, default=0.0, metavar="M",
                   help="flat ground: start landmarks below the horizon on the ground plane and hold confirmed "
                        "ground points to it within M metres (metric scale from the camera height; default 0: off)")
    p.add_argument("--bias", choices=("auto", "on", "off"), default="auto",
                   help="IMU biases / odometry yaw-rate bias and speed scale in the state "
                        "(auto, the default: on with --motion imu, off with odometry)")
    p.add_argument("--min-margin", type=float, default=0.0, metavar="Z",
                   help="reject a match whose second-best score (outside the best's 3x3) is within Z of the best "
                        "(ZNCC units; an edge-like, ambiguous match; default 0: off; docs/slam_results.md)")
    p.add_argument("--birth-distinct", type=float, default=0.97, metavar="Z",
                   help="refuse a new landmark whose signature scores Z or more against its own frame 2..4 px "
                        "away (an edge point, the aperture problem; default 0.97, 0: off; docs/slam_results.md)")
    p.add_argument("--aperture-max", type=float, default=0.0, metavar="A",
                   help="> 1: a landmark's pixel sigma along its signature's weak gradient direction grows "
                        "up to A times (structure tensor; default 0: off; docs/slam_results.md)")
    p.add_argument("--ransac-score", choices=("msac", "tiebreak", "count"), default="msac",
                   help="1-point RANSAC hypothesis score: msac (default) the smallest sum over all matches of "
                        "min(d^2, t^2); tiebreak the most inliers, then their smallest squared residuals; count the "
                        "most inliers, the first drawn of equal counts (the --seed decides; docs/slam_results.md)")
    p.add_argument("--ransac-tiebreak", action="store_true", help="the same as --ransac-score tiebreak")
    p.add_argument("--ransac-all", type=int, default=64, metavar="N",
                   help="up to N matches every match is a RANSAC hypothesis, in match order, and the seed does "
                        "not enter (default 64; 0: always draw 20 hypotheses with --seed)")
    p.add_argument("--fixed-px", type=float, default=5.0, metavar="PX",
                   help="retire a landmark whose match stays within --fixed-tol px of its birth pixel while the "
                        "odometry's rotation alone moves a point at infinity there by PX px or more (a feature "
                        "fixed in the image: sensor pattern, vignette), and take no new point at that pixel "
                        "(default 5, 0: off; docs/slam.md, docs/slam_results.md session 14)")
    p.add_argument("--fixed-tol", type=float, default=1.0, metavar="PX", help="see --fixed-px (default 1)")
    p.add_argument("--fixed-window", type=float, default=0.0, metavar="S",
                   help="see --fixed-px: the rotation over the last S seconds of the landmark's track "
                        "(default 0: since its birth)")
    p.add_argument("--fixed-nsigma", type=float, default=0.0, metavar="N",
                   help="see --fixed-px: the rotation must also exceed --fixed-tol + N sigmas of the odometry's "
                        "rotation error over the baseline (its yaw-rate noise and bias; default 0: off)")
    p.add_argument("--fixed-hits", type=int, default=1, metavar="N",
                   help="see --fixed-px: N consecutive image-fixed matches (each left out of the update) retire "
                        "the landmark (default 1)")
    p.add_argument("--min-separation", type=float, default=0.0, metavar="PX",
                   help="no new landmark within PX pixels of a landmark's projection (default 0: the tile test only)")
    p.add_argument("--flat-field", choices=("on", "off"), default="off",
                   help="IR: the lab two-point flat field (calib/ir_flat_*.png) before the 8-bit stretch; removes "
                        "the lens vignette and fixed pattern, which are fixed in the image (default off; "
                        "docs/slam_results.md)")
    p.add_argument("--clahe-clip", type=float, default=None, metavar="C",
                   help="local contrast (CLAHE, 4x4 tiles) of the 8-bit frame with this clip limit (0: off)")
    p.add_argument("--corner-quality", type=float, default=None, metavar="Q",
                   help="a new point's Harris response must exceed Q x the frame's best")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="only the first N frames")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault: drop:K, flat:K, gain:K:A:B (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="RANSAC seed (default 0)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.scene.sequence import load_sequence
    from tarmac.slam import features, single_thread_blas
    from tarmac.slam.output import write_all
    from tarmac.slam.run import Slam, SlamConfig, parse_faults

    if not (args.rho0 >= 0 and args.sigma_rho > 0):
        raise TarmacError("--rho0 must be >= 0 and --sigma-rho > 0")
    if args.ground_sigma < 0 or args.ground_points < 0 or (args.level_sigma or 0) < 0:
        raise TarmacError("--ground-sigma, --ground-points and --level-sigma must be >= 0")
    if args.level_sigma is None:    # the odometry model is a planar ground vehicle's: level too
        args.level_sigma = 0.005 if args.motion == "odometry" else 0.0
    if args.aperture_max < 0 or args.min_separation < 0 or args.fixed_px < 0 or args.fixed_tol <= 0:
        raise TarmacError("--aperture-max, --min-separation and --fixed-px must be >= 0, --fixed-tol > 0")
    if (args.clahe_clip or 0) < 0 or not 0 < (args.corner_quality if args.corner_quality is not None else 0.5) < 1:
        raise TarmacError("--clahe-clip must be >= 0 and --corner-quality in (0, 1)")
    if not 0 <= args.birth_distinct <= 1:
        raise TarmacError("--birth-distinct must be in [0, 1]")
    if not 0 <= args.min_margin <= 2:
        raise TarmacError("--min-margin must be in [0, 2]")
    if args.ransac_all < 0:
        raise TarmacError("--ransac-all must be >= 0")
    if args.max_landmarks < 1:
        raise TarmacError("--max-landmarks must be >= 1")
    cfg = SlamConfig(camera=args.camera, motion=args.motion, max_landmarks=args.max_landmarks, seed=args.seed,
                     rho0=args.rho0, ground_sigma=args.ground_sigma, ground_points=args.ground_points,
                     level_sigma=args.level_sigma, estimate_bias={"auto": None, "on": True, "off": False}[args.bias], sigma_rho=args.sigma_rho, faults=parse_faults(args.fault),
                     backend=args.backend, min_margin=args.min_margin,
                     birth_distinct=args.birth_distinct, flat_field=args.flat_field == "on",
                     aperture_max=args.aperture_max, min_separation=args.min_separation,
                     fixed_px=args.fixed_px, fixed_tol=args.fixed_tol, fixed_hits=args.fixed_hits, fixed_window=args.fixed_window, fixed_nsigma=args.fixed_nsigma,
                     ransac_score="tiebreak" if args.ransac_tiebreak else args.ransac_score, ransac_all=args.ransac_all,
                     **{k: v for k, v in (("clahe_clip", args.clahe_clip), ("corner_quality", args.corner_quality))
                        if v is not None})
    single_thread_blas()
    seq = load_sequence(args.seq_dir)
    if args.frames is not None:
        if args.frames < 1:
            raise TarmacError("--frames must be >= 1")
        seq._n = min(seq._n, args.frames)
    slam = Slam(seq, cfg)
    t0 = time.perf_counter()
    traj, dr, rows, lm = slam.run(progress=not args.no_progress)
    dt = time.perf_counter() - t0
    events = [f"{r['frame']}:{r['events']}" for r in rows if r["events"]]
    summary = dict(sequence=str(seq.path), camera=cfg.camera, motion=cfg.motion, ground_sigma=cfg.ground_sigma, ground_points=cfg.ground_points,
                   level_sigma=cfg.level_sigma, flat_field=slam.flat is not None, clahe_clip=cfg.clahe_clip,
                   corner_quality=cfg.corner_quality, birth_distinct=cfg.birth_distinct, estimate_bias=cfg.estimate_bias, backend=args.backend,
                   feature_detector=features.BACKEND, frames=len(rows), max_landmarks=cfg.max_landmarks,
                   landmarks_initialised=len(lm), faults=list(args.fault),
                   fixed_px=cfg.fixed_px, landmarks_image_fixed=slam.n_fixed,
                   mean_matched=float(sum(r["matched"] for r in rows) / len(rows)),
                   mean_inliers=float(sum(r["inliers"] for r in rows) / len(rows)),
                   frames_lost=sum("lost" in r["events"] for r in rows),
                   ground_points_confirmed=int(sum(r.get("ground", 0) for r in rows)),
                   final_robot_state=dict(gyro_bias=[round(float(v), 6) for v in traj[-1][1][10:13]],
                                          accel_bias=[round(float(v), 5) for v in traj[-1][1][13:16]],
                                          speed_scale=round(float(traj[-1][1][16]), 5)),
                   events=events, seconds=round(dt, 2), frames_per_second=round(len(rows) / dt, 2))
    out = Path(args.out)
    write_all(out, traj, dr, rows, lm, summary)
    print(f"{len(rows)} frames, {len(lm)} landmarks initialised, mean {summary['mean_inliers']:.1f} inliers/frame, "
          f"{summary['frames_lost']} frames lost, {summary['frames_per_second']} frames/s -> {out}")
    if events:
        print("events: " + "; ".join(events[:12]) + (" ..." if len(events) > 12 else ""))
    return 0

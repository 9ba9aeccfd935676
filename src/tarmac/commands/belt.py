"""``tarmac belt``: the camera belt's occupancy grid from a belt sequence (docs/belt.md).

    tarmac belt SEQ_DIR OUT_DIR [--detector texture|ipm|truth] [--model MODEL.json]
                [--frame robot|world] [--backend model|rtl] [--pose odometry|truth]
                [--sources 1|2] [--frames A:B]

Every frame: each belt camera's image is classified ground/obstacle (``texture``: the
colour/texture classifier, ``--model`` or the belt's stumps (``texture_belt.json``); ``ipm``: mono inverse perspective mapping
against the frame ``--ipm-step`` earlier; ``truth``: the renderer's masks, the upper bound),
one table fetches every grid cell's source pixel(s) and combines them into a log-odds
measurement, the odometry moves it into the robot or world frame and the grid accumulates.
Writes ``OUT_DIR/grid/NNNNNN.{png,npy}`` (accumulated int8 log-odds, 1/16 nat),
``OUT_DIR/measure/NNNNNN.npy`` (this frame's measurement, robot frame),
``OUT_DIR/picture/NNNNNN.png`` (cameras + grid, like the thesis's Fig. 5.21),
``OUT_DIR/belt.gif`` and ``OUT_DIR/metrics.json`` (grid IoU per frame and accumulated, when
the sequence has ``truth/occupancy/``). ``--backend rtl`` runs the fetcher/combiner and the
accumulation through the simulated ``tarmac_belt_fetch`` and ``tarmac_belt_accum`` cores; the
frame change's grid read has no RTL yet and runs on the model.
"""

from __future__ import annotations

from tarmac.commands import add_command, frame_range


def register(sub):
    p = add_command(sub, "belt", "camera belt: four classified cameras fused into an occupancy grid", __doc__)
    p.add_argument("seq_dir", metavar="SEQ_DIR", help="a belt sequence (tarmac scene --rig belt)")
    p.add_argument("out_dir", metavar="OUT_DIR", help="output folder")
    p.add_argument("--detector", choices=("texture", "ipm", "truth"), default="texture",
                   help="per-camera ground/obstacle classification (default texture)")
    p.add_argument("--model", default=None, metavar="MODEL.json", help="texture: the trained classifier (default: the belt's stumps, "
                   "src/tarmac/models/texture_belt.json, trained on belt sequences for the grid)")
    p.add_argument("--frame", choices=("robot", "world"), default="robot", help="frame of the accumulated grid")
    p.add_argument("--backend", choices=("model", "rtl"), default="model", help="fetch/combine and accumulation on the model (default) or the simulated "
                        "tarmac_belt_fetch and tarmac_belt_accum RTL (the frame change runs on the model)")
    p.add_argument("--pose", choices=("odometry", "truth"), default="odometry",
                   help="motion from the wheel odometry (default) or the ground-truth poses")
    p.add_argument("--sources", type=int, choices=(1, 2), default=2,
                   help="pixels per cell: 1 = the thesis's table, 2 = combine two cameras (default)")
    p.add_argument("--evidence", type=int, nargs=2, default=(14, -6), metavar=("OCC", "FREE"),
                   help="log-odds of an obstacle / a ground pixel in 1/16 nat (default 14 -6: on two "
                        "disagreeing cameras the obstacle wins; e.g. 6 -14: the ground wins)")
    p.add_argument("--max-range", type=float, default=14.0, metavar="M", help="reach of a camera on the ground (m)")
    p.add_argument("--world-cells", type=int, default=600, metavar="N", help="world grid N x N cells (default 600)")
    p.add_argument("--ipm-step", type=int, default=4, metavar="K", help="ipm: frames between the two views")
    p.add_argument("--ipm-threshold", type=int, default=8, metavar="T", help="ipm: |now - before| >= T")
    p.add_argument("--ipm-range", type=float, default=8.0, metavar="M",
                   help="ipm: pixels whose ground point is farther than M from the camera are ground")
    p.add_argument("--frames", type=frame_range, default=(0, None), metavar="A:B", help="frame range")
    p.add_argument("--no-gif", action="store_true", help="no animation")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from tarmac.belt import BeltSettings, run_belt

    s = BeltSettings(detector=args.detector, frame=args.frame, backend=args.backend, pose=args.pose,
                     model_path=args.model, sources=args.sources,
                     l_occ=args.evidence[0], l_free=args.evidence[1], max_range_m=args.max_range,
                     world_cells=args.world_cells, ipm_step=args.ipm_step, ipm_thresh=args.ipm_threshold, ipm_range_m=args.ipm_range,
                     frames=tuple(args.frames), gif=not args.no_gif)
    r = run_belt(args.seq_dir, args.out_dir, s, progress=not args.no_progress)
    m = r.metrics
    print(f"{m['frames']} frames -> {r.out_dir} (table: {m['table_coverage_cells']} cells seen, "
          f"{m['table_two_source_cells']} by two cameras)")
    if "final_accumulated" in m:
        fa = m["final_accumulated"]
        fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
        print(f"grid IoU: measurement mean {fmt(m['mean_measure_iou'])}, accumulated (last frame) {fmt(fa['iou'])} "
              f"(precision {fmt(fa['precision'])}, recall {fmt(fa['recall'])})")
        h, n = m["footprints_hit_within_1m"]
        print(f"object level: {fmt(m['mean_pred_within_1m'])} of the marked cells within 1 m of a footprint, "
              f"{h} of {n} footprint sightings marked within 1 m")
    return 0

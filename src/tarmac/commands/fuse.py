"""``tarmac fuse IR VIS OUT``: fuse an aligned infrared / visible pair into one RGB image.

``tarmac fuse --sequence SEQ_DIR OUT_DIR`` registers and fuses a whole sequence: both cameras
are remapped onto the visible camera's undistorted view (one table per camera from the
sequence's calibration and extrinsics, :mod:`tarmac.geometry.registration`), the 16-bit IR is
brought to 8 bits first, and every frame is fused in order (the inlay mode hands its IR
statistics from frame to frame, as the core does)."""

from __future__ import annotations

from pathlib import Path

from tarmac.errors import TarmacError


def register(sub):
    from tarmac.models.fusion import MODES

    p = sub.add_parser(
        "fuse",
        help="fuse an aligned IR + visible pair (modes ycbcr, hsv, inlay, max) into one RGB image",
        description="IR: 8-bit grey (the CLAHE output); VIS: grey or colour, same size. The "
                    "inlay mode uses the IR statistics of the previous frame; for one pair it "
                    "takes the pair's own, as a frame shown twice would.",
    )
    p.add_argument("ir", metavar="IR", help="8-bit infrared image (with --sequence: SEQ_DIR)")
    p.add_argument("vis", metavar="VIS",
                   help="8-bit visible image (grey or colour), same size (with --sequence: OUT_DIR)")
    p.add_argument("output", metavar="OUT", nargs="?", help="fused RGB image (not with --sequence)")
    p.add_argument("--sequence", action="store_true",
                   help="IR and VIS are a sequence folder and an output folder: register and fuse every frame")
    p.add_argument("--frames", type=int, metavar="N", help="with --sequence: only the first N frames")
    p.add_argument("--n-lines", type=int, default=256, help="with --sequence: remap core lines (reach)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--mode", choices=list(MODES), default="max", help="fusion mode (default max)")
    p.add_argument("--weight", type=int, default=128,
                   help="IR share 0..256 (ycbcr, hsv) or inlay strength (default 128)")
    p.add_argument("--k4", type=int, default=6,
                   help="inlay threshold in quarter sigmas above the mean, 0..15 (default 6 = 1.5 sigma)")
    p.add_argument("--backend", choices=("model", "rtl"), default="model",
                   help="golden model (default) or the tarmac_fusion RTL under Verilator")
    p.set_defaults(func=run)


def load_pair(ir_path, vis_path):
    """IR as H×W uint8 (a grey image stored as colour is converted), visible as H×W×3 RGB."""
    import cv2

    from tarmac.images import read_image

    ir = read_image(ir_path)
    if ir.ndim == 3:
        if not (ir[..., 0] == ir[..., 1]).all() or not (ir[..., 1] == ir[..., 2]).all():
            raise TarmacError(f"IR image {ir_path} is in colour; expected a grey infrared image")
        ir = ir[..., 0].copy()
    vis = read_image(vis_path)
    if vis.ndim == 2:
        vis = cv2.cvtColor(vis, cv2.COLOR_GRAY2RGB)
    if vis.shape[:2] != ir.shape:
        raise TarmacError(f"IR {ir_path} is {ir.shape[1]}x{ir.shape[0]} but visible {vis_path} is "
                          f"{vis.shape[1]}x{vis.shape[0]}: give an aligned pair of one size")
    return ir, vis


def ir_to_8bit(counts):
    """The IR front-end before fusion: the CLAHE stage when the core is present, else a
    1-99 % percentile stretch (the scene renderer's display mapping). Returns (8-bit, name)."""
    from tarmac import stages

    if "clahe" in stages.list_stages():
        out, _ = stages.run("clahe", {"frames": [counts]}, backend="model")
        return out[0], "clahe"
    from tarmac.scene.render import ir_to_uint8

    return ir_to_uint8(counts), "percentile stretch (no CLAHE stage)"


def run_sequence(args) -> int:
    import json

    import numpy as np
    from tqdm import tqdm

    from tarmac import stages
    from tarmac.geometry.registration import ground_error, pad_to, registration_for_sequence
    from tarmac.images import write_image
    from tarmac.scene.sequence import load_sequence

    if args.output is not None:
        raise TarmacError("with --sequence give SEQ_DIR and OUT_DIR only")
    seq = load_sequence(args.ir)
    out_dir = Path(args.vis)
    if out_dir.exists() and any(out_dir.iterdir()):
        raise TarmacError(f"output folder {out_dir} is not empty")
    reg = registration_for_sequence(seq, n_lines=args.n_lines)
    n = len(seq) if args.frames is None else min(int(args.frames), len(seq))
    if n < 1:
        raise TarmacError("--frames must be at least 1")
    settings = {"mode": args.mode, "weight": args.weight, "k4": args.k4}
    remap = {"n_lines": args.n_lines, "fill": 0}
    irs, viss, errs, front = [], [], [], None
    for i in tqdm(range(n), desc="register", unit="frame", disable=args.no_progress):
        ir8, front = ir_to_8bit(seq.ir(i))
        irs.append(stages.run("remap", {"frame": pad_to(ir8, reg.out_size), "table": reg.ir_table}, remap,
                              backend=args.backend)[0])
        vis = seq.vis(i)
        vis = np.repeat(vis[..., None], 3, axis=2) if vis.ndim == 2 else vis[..., ::-1]  # BGR file
        viss.append(stages.run("remap", {"frame": pad_to(vis, reg.out_size), "table": reg.vis_table},
                               remap, backend=args.backend)[0])
        truth = seq.truth(i, "vis") if seq.has_truth("vis") else None
        if truth is not None and truth.ground is not None:
            ground = stages.run("remap", {"frame": pad_to(truth.ground.astype(np.uint8) * 255, reg.out_size),
                                          "table": reg.vis_table},
                                remap)[0] == 255
            e = ground_error(reg, seq.calib["ir"], seq.T_vehicle_camera["ir"], seq.T_vehicle_camera["vis"], ground)
            errs.append({"frame": i, "mean_px": float(e.mean()), "max_px": float(e.max()), "n": int(e.size)})
    fused, info = stages.run("fusion", {"irs": irs, "viss": viss}, settings, backend=args.backend)
    out_dir.mkdir(parents=True, exist_ok=True)
    for i, f in enumerate(fused):
        write_image(out_dir / f"{i:06d}.png", f)
    report = {"sequence": str(seq.path), "frames": n, "mode": args.mode, "weight": args.weight,
              "k4": args.k4, "ir_front_end": front, "backend": args.backend,
              "output_grid": {"size": list(reg.out_size), "camera_matrix": reg.K_out.tolist()},
              "H_ir_to_vis": reg.H_ir_to_vis.tolist(), "ground_registration_error_ir_px": errs}
    (out_dir / "fusion.json").write_text(json.dumps(report, indent=2) + "\n")
    worst = max((e["max_px"] for e in errs), default=None)
    print(f"fused {n} frames ({args.mode}, IR front end: {front}) -> {out_dir}/"
          + (f"; ground registration error at most {worst:.3f} IR px" if worst is not None else ""))
    return 0


def run(args) -> int:
    if args.sequence:
        return run_sequence(args)
    if args.output is None:
        raise TarmacError("give IR VIS OUT (or --sequence SEQ_DIR OUT_DIR)")
    from tarmac import stages
    from tarmac.images import write_image
    from tarmac.models.fusion import FusionSettings

    FusionSettings(args.mode, args.weight, args.k4)  # checks the values before any work
    ir, vis = load_pair(args.ir, args.vis)
    # The frame twice: the second sees the first's IR statistics (the inlay mode's input).
    frames, _ = stages.run("fusion", {"irs": [ir, ir], "viss": [vis, vis]},
                           {"mode": args.mode, "weight": args.weight, "k4": args.k4},
                           backend=args.backend)
    out = frames[1]
    write_image(args.output, out)
    print(f"fused {ir.shape[1]}x{ir.shape[0]} ({args.mode}) -> {Path(args.output)}")
    return 0

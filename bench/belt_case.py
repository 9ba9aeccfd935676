"""The camera-belt case the belt benches share (bench_belt.py, bench_belt_rigid.py,
bench_belt_accum.py): a belt sequence rendered at full size (four 640×480 fisheye cameras,
3 frames, clear, taxiing at cruise speed; a few seconds), its table, and frame 2's grids and
frame changes (world grid 600×600, robot grid 300×300)."""

from __future__ import annotations

import tempfile
from types import SimpleNamespace

import cv2
import numpy as np

from tarmac.belt import build_table
from tarmac.belt.pipeline import planar, rigid_map, sequence_poses, world_spec
from tarmac.models import belt as bm


def belt_case(frame: int = 2) -> SimpleNamespace:
    """Everything the belt benches time, from one rendered sequence (see the module doc)."""
    from tarmac.scene.generate import RIGS, generate_sequence
    from tarmac.scene.sequence import load_sequence

    tmp = tempfile.mkdtemp(prefix="bench_belt_")
    generate_sequence(f"{tmp}/seq", preset="clear", frames=3, seed=0, progress=False, start=12.0, cameras=RIGS["belt"])
    seq = load_sequence(f"{tmp}/seq")
    cams = seq.cameras
    spec = seq.occupancy_spec
    poses = sequence_poses(seq, "odometry")
    table = build_table(seq.calib, seq.T_vehicle_camera, spec, cams)
    wspec = world_spec(spec, poses[0], 600)
    i = frame
    truth_cls = [seq.truth(i, c).obstacle.astype(np.uint8) for c in cams]
    m = bm.fetch_combine(table.words, truth_cls)           # the robot grid of frame i
    Mw = rigid_map(wspec, spec, np.linalg.inv(planar(poses[i])))  # robot grid -> world grid
    Mr = rigid_map(spec, spec, np.linalg.inv(planar(poses[i - 1])) @ planar(poses[i]))  # previous robot grid
    return SimpleNamespace(seq=seq, cams=cams, spec=spec, poses=poses, table=table, wspec=wspec, i=i,
                           truth_cls=truth_cls, m=m, Mw=Mw, qw=bm.quantize_rigid(Mw), Mr=Mr,
                           qr=bm.quantize_rigid(Mr), wm=bm.rigid_fetch(m, bm.quantize_rigid(Mw), wspec.shape))


def describe(case, command: str, repeats: int) -> str:
    """The line a belt result starts with: the command, the rig and the grids."""
    c, spec = case, case.spec
    cal = c.seq.calib[c.cams[0]]
    return (f"Command: `{command} --repeats {repeats}` (from the repository root); medians of {repeats} "
            f"interleaved calls after a warm-up. Belt: four {cal.width}×{cal.height} fisheye cameras "
            f"(tarmac scene --rig belt, clear, 12 s in), robot grid {spec.rows}×{spec.cols} cells of "
            f"{spec.resolution_m} m ({int(c.table.coverage.sum())} covered, "
            f"{int((c.table.sources() == 2).sum())} by two cameras), world grid "
            f"{c.wspec.rows}×{c.wspec.cols}.")


def cv_rigid(src, M, shape):
    """The peer of ``rigid_fetch``: ``cv2.warpAffine`` nearest, destination -> source map
    (``WARP_INVERSE_MAP``), float; its rounding differs from the fixed point in a few cells."""
    return cv2.warpAffine(src, M, shape[::-1], flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP, borderValue=0)

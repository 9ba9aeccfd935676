"""The front end of ``tarmac run --backend rtl`` on the SART top itself (issue #17).

The part of the frame loop that ``tarmac_sart_top`` covers — pre-histogram + CLAHE, the IR
and visible remaps, fusion — runs on the compiled Verilator top (:class:`tarmac.sart.host.SartHost`,
the fast path): the host driver writes each frame's registers through the AXI4-Lite port and
streams the whole sequence from reset, as the accelerator would see it from two cameras and
a table reader. The display stream is the fused view, the contour stream ``m_cnt_axis`` the
Sobel stage's contours; the CLAHE output and both remapped views are read at the top's
internal stream handshakes (read by ``fast/sart_fast_tb.sv``), so every view the later
stages use comes out of the top. The stages the top does not have yet (warp for the bird's-eye view, Harris +
BRIEF on the visible view for SLAM, IPM) stay on their
per-core RTL (:func:`tarmac.stages.run`, ``backend="rtl"``).

Host side, as on the model backend: a NUC shutter frame (its IR spread collapses,
:func:`tarmac.sart.pipeline.nuc_frames`) is not shown to the top; the host sends the last
scene frame again in its place, so CLAHE never builds its LUTs from the shutter. The model
backend holds the last scene frame's 8-bit output instead, so on a NUC frame the two
backends differ (the top shows the last scene frame equalised with its own LUTs rather than
its predecessor's); on every other frame they are equal bit for bit (``tests/sart/test_run_rtl.py``),
given that the IR camera frame fills the registration grid (else the top's CLAHE sees the
pad, the model's does not; said in the run's notes) and the fusion mode is not ``inlay``
(the top hands the statistics on from frame to frame, the model's per-frame call has none).
"""

from __future__ import annotations

import sys
import time

import cv2
import numpy as np

from tarmac.errors import TarmacError

#: The loop stages the top replaces, and those it leaves to the per-core RTL.
COVERS = ("ir_8bit", "remap_ir", "remap_vis", "fusion", "sobel")
NOT_COVERED = {
    "birdseye": "warp (not in the top yet)",
    "harris": "Harris + BRIEF on the visible view for SLAM (the top's Harris + BRIEF-256 runs on the "
              "IR view: its points packet is counted, not used)",
    "ipm": "warp + ipm_diff + morph (not in the top yet)",
}


def top_params(view_size, harris_tile_log2: int, *, clahe_tile: int = 256, n_lines: int = 256,
               brief: int = 256) -> dict:
    """Build parameters of the top for one registration grid (frame size = the grid)."""
    w, h = (int(v) for v in view_size)
    max_w = w + (w & 1)
    if not (4 <= max_w <= 2046 and 3 <= h <= 4096):
        raise TarmacError(f"the SART top takes frames of 4..2046 x 3..4096 (the grid is {w}x{h})")
    ht = 1 << int(harris_tile_log2)
    nt = ((max_w - 2 + ht - 1) // ht) * ((h - 2 + ht - 1) // ht)
    depth = 32
    while depth < nt * (1 + brief // 64) + 2:
        depth *= 2
    return {"MAX_W": max_w, "MAX_H": h, "CLAHE_TILE": int(clahe_tile), "N_LINES": int(n_lines),
            "HARRIS_TILE": int(harris_tile_log2), "BRIEF": int(brief), "PTS_DEPTH": depth, "CFG_DEPTH": 4}


def _stderr(msg: str) -> None:
    from tqdm import tqdm

    tqdm.write(f"note: {msg}", file=sys.stderr)  # above tarmac run's bar, not inside it


def decode_status(err: int) -> dict:
    """``status_err`` of the top -> the loop's per-core flags (bit map in docs/cores/sart.md)."""
    e = int(err)
    ir, vis = (e >> 3) & 0xF, (e >> 7) & 0xF
    return {"clahe": {"status_err": e & 0x7},
            "remap_ir": {"status_err": ir, "reach_error": bool(ir & 0x8)},
            # error: a visible frame cut short, completed with black by the top (tarmac_sart_complete)
            "remap_vis": {"status_err": vis, "reach_error": bool(vis & 0x8), "error": bool(e >> 16 & 1)},
            "fusion": {"status": (e >> 11) & 0x7}}


class TopFrontEnd:
    """The covered stages of one run on the compiled top (one run of all planned frames)."""

    def __init__(self, pipeline, frames: int) -> None:
        from tarmac.models.sart import SartSettings
        from tarmac.sart.host import SartHost
        from tarmac.sart.pipeline import SOBEL_THRESHOLD
        from tarmac.stages.clahe import SETTINGS as CS
        from tarmac.stages.fusion import SETTINGS as FS

        self.p = pipeline
        self.n = int(frames)
        self.params = top_params(pipeline.view_size, pipeline.harris_tile_log2, clahe_tile=CS["tile"])
        self.settings = SartSettings(clip=CS["clip"], smooth=CS["smooth"], flat_bins=CS["flat_bins"],
                                     fill_ir=0, fill_vis=0, mode=pipeline.fusion_mode,
                                     weight=FS["weight"], k4=FS["k4"], sobel=SOBEL_THRESHOLD)
        self.host = SartHost(self.params)
        self.result = None
        #: a progress bar of the frames through the top (tarmac run sets it from its own flag)
        self.progress = True
        self.nuc: list[bool] = []
        self.sent_instead: dict[int, int] = {}  # NUC frame -> the scene frame sent in its place
        self.report: dict = {}
        ir = pipeline.seq.calib["ir"]
        w, h = pipeline.view_size
        self.notes = []
        if (ir.width, ir.height) != (w, h):
            self.notes.append(f"the IR camera ({ir.width}x{ir.height}) does not fill the {w}x{h} grid: the top's "
                              "CLAHE equalises the padded frame, the model backend's the camera frame")
        if pipeline.fusion_mode == "inlay":
            self.notes.append("fusion inlay: the top uses the previous frame's IR statistics, the model backend's "
                              "per-frame call none")

    def run(self) -> None:
        from tarmac.geometry.registration import pad_to
        from tarmac.sart.pipeline import nuc_frames

        p = self.p
        t0 = time.perf_counter()
        raw = [p.seq.ir(i) for i in range(self.n)]
        self.nuc = nuc_frames(raw)  # on the raw counts, as the model pipeline checks them
        # the host's flat-field stage comes before the top's pre-histogram, as in the model pipeline
        ir16 = raw if p.flat is None else [p.flat.apply(x) for x in raw]
        irs, viss, last = [], [], None
        for i in range(self.n):
            k = i
            if self.nuc[i] and last is not None:
                k = last
                self.sent_instead[i] = last
            else:
                last = i
            irs.append(pad_to(ir16[k], p.view_size))
            v = p.seq.vis(i)
            rgb = cv2.cvtColor(v, cv2.COLOR_BGR2RGB) if v.ndim == 3 else cv2.cvtColor(v, cv2.COLOR_GRAY2RGB)
            viss.append(pad_to(rgb, p.view_size))
        t_load = time.perf_counter() - t0
        t1 = time.perf_counter()
        exe = self.host.build(search=False, log=_stderr if self.progress else None)  # no request sets below
        t_build = time.perf_counter() - t1
        r = self.host.run(irs, viss, p.reg.ir_table, p.reg.vis_table, self.settings, taps=True,
                          progress=self.progress)
        self.result = r
        w, h = p.view_size
        self.report = {
            "harness": "tarmac.sart.host.SartHost (tarmac_sart_top, compiled Verilator fast path)",
            "executable": str(exe), "parameters": self.params, "frames": self.n,
            "frame_size": [int(w), int(h)], "covers": list(COVERS), "per_core_rtl": NOT_COVERED,
            "cycles": int(r.cycles), "sim_s": float(r.sim_s), "cycles_per_s": float(r.cycles_per_s),
            "cycles_per_frame": float(r.cycles) / self.n, "build_s": float(t_build), "load_s": float(t_load),
            "run_wall_s": float(r.wall_s), "status_err": int(r.status_err),
            "nuc_frames_sent_as": {str(k): v for k, v in self.sent_instead.items()},
        }

    def frame(self, i: int) -> dict:
        """The top's views of frame ``i`` and its per-core flags."""
        from tarmac.models.sart import decode_points
        if not 0 <= i < self.n:
            raise TarmacError(f"frame {i} beyond the {self.n} frames the top ran (Pipeline.plan)")
        if self.result is None:
            self.run()
        r = self.result
        flags = decode_status(r.status[i] if i < len(r.status) else r.status_err)
        pts = r.points[i] if i < len(r.points) else np.zeros((0, 3), np.int64)
        valid = len(decode_points(pts, self.params["BRIEF"])) if len(pts) > 1 else 0
        flags["sart_top"] = {"status_err": int(r.status[i] if i < len(r.status) else r.status_err),
                             "ir_points": valid, "nuc_resent": int(i in self.sent_instead)}
        # the contours: the top's m_cnt_axis (Sobel of the display stream, SOBEL register). The
        # stream carries pixel (x-1, y-1)'s contour at (x, y) (tarmac.models.sobel.stream_words);
        # the loop's are centred (sobel_words). Their frame edge is 0 (the 3x3 window leaves the
        # frame), so the centred frame is the stream moved up and left with a zero last row and column.
        contour = np.zeros_like(r.contours[i])
        contour[:-1, :-1] = r.contours[i][1:, 1:]
        flags["sobel"] = {"contour_px": int(np.count_nonzero(contour))}
        return {"ir8": r.ir8[i], "ir_reg": r.ir_reg[i], "vis_u": r.vis_reg[i], "fused": r.displays[i],
                "contour": contour, "flags": flags, "nuc": bool(self.nuc[i])}

"""Deliberately broken variants: each kind of property must reject one (docs/formal.md).

Each variant is a textual patch of one design source, applied to a copy in the build folder
only; the proof runs bounded (``bmc``) without the induction invariants (define
``TARMAC_FORMAL_NO_INV``), so it is the contract properties themselves that fail.
"""

from __future__ import annotations

from dataclasses import dataclass

from tarmac.formal.sby import Patch


@dataclass(frozen=True)
class Variant:
    name: str
    core: str          # binding name
    proof: str         # proof whose parameters it uses
    kind: str          # property kind that must fail
    what: str          # the defect, in words
    patches: tuple[Patch, ...]
    depth: int = 10
    slow: bool = False


_SKID = "tarmac_skid_buffer.sv"
_FIFO = "tarmac_sync_fifo.sv"
_THRESH = "tarmac_threshold.sv"
_WINDOW = "tarmac_window.sv"
_BELT_RIGID = "tarmac_belt_rigid.sv"
_BELT_FETCH = "tarmac_belt_fetch.sv"
_JOIN2 = "tarmac_join2.sv"  # the join of ipm_diff and belt_accum
_REMAP = ""  # whichever remap source holds the line (the core is being split into files)

VARIANTS: tuple[Variant, ...] = (
    Variant("drop", "skid_buffer", "w4", "count",
            "the skid register never loads: the beat taken while the output stalls is lost",
            (Patch(_SKID, "        skid_valid_d = s_axis_tvalid;", "        skid_valid_d = 1'b0;"),)),
    Variant("stall_data", "skid_buffer", "w4", "stable",
            "the output register changes tdata while the output is stalled",
            (Patch(_SKID, "    out_data_q  <= out_data_d;",
                   "    out_data_q  <= (out_valid_q && !m_axis_tready) ? ~out_data_q : out_data_d;"),)),
    Variant("reset_valid", "skid_buffer", "w4", "reset",
            "reset sets m_axis_tvalid instead of clearing it",
            (Patch(_SKID, "      out_valid_q  <= 1'b0;", "      out_valid_q  <= 1'b1;"),)),
    Variant("deadlock", "skid_buffer", "w4", "resp",
            "s_axis_tready never rises: the slice accepts nothing (a deadlock)",
            (Patch(_SKID, "    ready_d = !skid_valid_d;", "    ready_d = 1'b0;"),)),
    Variant("duplicate", "sync_fifo", "d4", "order",
            "a pop leaves the head word in place: it is sent twice, the next one never "
            "(the count port still agrees)",
            (Patch(_FIFO, "      out0_d      = out1_q;\n", ""),)),
    Variant("drop_eol", "threshold", "w3", "count",
            "the output slice is never offered an end-of-line beat, yet the input takes it: "
            "every EOL pixel is lost",
            (Patch(_THRESH, ".s_axis_tvalid (s_axis_tvalid && keep),",
                   ".s_axis_tvalid (s_axis_tvalid && keep && !s_axis_tlast),"),)),
    Variant("late_eol", "window", "w2h2s2", "geom",
            "the framing gate ends lines one column late (lines of W + 1 beats)",
            (Patch(_WINDOW, "(s_axis_tuser ? sof_w2 : (gx_q == gwm2_q));",
                   "(s_axis_tuser ? sof_w2 : (gx_q == gwm2_q + 1'b1));"),),
            depth=12),
    Variant("window_hang", "window", "w2h2s2", "resp",
            "the settings FIFO reads as full forever: a SOF is never accepted and the input hangs",
            (Patch(_WINDOW, "assign fifo_full = fifo_full_q;",
                   "assign fifo_full = 1'b1;"),), depth=12),
    Variant("presof_pixels", "ipm_diff", "d10", "count",
            "pairs taken before the first SOF go down the pipeline: output beats for input "
            "the core must drop",
            (Patch(_JOIN2, "  assign m_axis_tvalid = both && keep;",
                   "  assign m_axis_tvalid = both;"),)),
    Variant("join_presof", "join2", "a3b2c2", "count",
            "the join passes pairs taken before the first SOF on (it must drop them)",
            (Patch(_JOIN2, "  assign m_axis_tvalid = both && keep;",
                   "  assign m_axis_tvalid = both;"),)),
    Variant("join_b_user", "join2", "a3b2c2", "order",
            "the join passes b's tuser instead of a's",
            (Patch(_JOIN2, "  assign m_axis_tuser  = s_a_axis_tuser;",
                   "  assign m_axis_tuser  = s_b_axis_tuser;"),)),
    Variant("edge_cell", "belt_rigid", "d15", "geom",
            "the range check lets the column one past the source grid through (col <= src_w): "
            "an address outside the grid",
            (Patch(_BELT_RIGID, "(sc1_q < $signed({20'd0, w1_q}))",
                   "(sc1_q <= $signed({20'd0, w1_q}))"),)),
    Variant("presof_beats", "belt_rigid", "d15", "count",
            "beats taken before the first SOF go down the pipeline: addresses for input the "
            "core must drop",
            (Patch(_BELT_RIGID, "      v1_q <= s_axis_tvalid && keep;",
                   "      v1_q <= s_axis_tvalid;"),)),
    Variant("early_fetch", "belt_fetch", "d14", "geom",
            "the image load ends one line early: the table is read while the image's last "
            "line is still to come (and that line's beats wait for the next load)",
            (Patch(_BELT_FETCH, "(13'(irow) + 13'd1 >= 13'(img_h))",
                   "(13'(irow) + 13'd2 >= 13'(img_h))"),)),
    Variant("presof_cells", "belt_fetch", "d14", "count",
            "table beats taken before the frame's SOF go down the pipeline: cells for input "
            "the core must drop",
            (Patch(_BELT_FETCH, "      v1_q <= tab_acc && tab_keep;",
                   "      v1_q <= tab_acc;"),)),
    Variant("long_line", "remap", "w8h4n8", "geom",
            "output lines of W + 1 beats (tlast one column late)",
            (Patch(_REMAP, "assign eol_px     = (ox_q == cur_wm1_q);",
                   "assign eol_px     = (ox_q == cur_w_q);"),),
            depth=24, slow=True),
    Variant("short_packet", "active_search", "tiny_d58", "geom",
            "result packets of 7 words (tlast on word 6, not on the last)",
            (Patch("tarmac_active_search.sv", "assign m_axis_tlast  = (oi == 3'd7);",
                   "assign m_axis_tlast  = (oi == 3'd6);"),),
            depth=34, slow=True),
)


def get(name: str) -> Variant:
    for v in VARIANTS:
        if v.name == name:
            return v
    raise KeyError(name)

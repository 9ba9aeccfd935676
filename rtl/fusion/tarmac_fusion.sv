// SPDX-License-Identifier: Apache-2.0
// IR + visible fusion: two aligned AXI4-Stream video streams in, one RGB888 stream out (§4.4).
//
// s_ir_axis carries the 8-bit infrared (after CLAHE and registration), s_vis_axis the RGB888
// visible (channel c in bits 8c+7:8c); both are joined beat by beat and every output pixel is
// a function of the two input pixels at its position (tarmac.models.fusion is the bit-exact
// specification of every mode). The arithmetic is tarmac_fusion_pixel (11 stages); this
// module joins the streams, holds the settings per frame, runs the statistics engine and
// carries the valid bits. One pixel per clock: every stage advances on the output skid
// buffer's registered ready, so m_axis_tready reaches no input.
//
// Settings (cfg_mode, cfg_weight, cfg_k4, cfg_height) are captured at the IR port's
// start-of-frame handshake and hold for that frame. The inlay mode's threshold is formed from
// what that same handshake captured of the statistics of the last IR frame whose statistics engine had
// finished (tarmac_fusion_stats: StatsClocks of vertical blanking after the frame's last
// pixel); a frame whose SOF comes earlier keeps older statistics and raises status_err[1].
//
// Joining: beats are paired only when both heads agree on tuser. When one head is a start of
// frame and the other is not, the other stream's beats are dropped until it reaches its start
// of frame too (status_err[0]), so the two streams resynchronise on the next frame; a tlast
// that differs is flagged (status_err[0]) and the output takes the IR stream's framing.
// status_err[2]: a frame ended (next SOF) before cfg_height lines: its statistics are dropped.
module tarmac_fusion #(
  parameter int MAX_W = 1024,  // widest frame (sizes the statistics counters)
  parameter int MAX_H = 768    // tallest frame
) (
  input  logic        clk,
  input  logic        rst,
  // Settings, captured at the IR start-of-frame handshake
  input  logic [1:0]  cfg_mode,    // 0 ycbcr, 1 hsv, 2 inlay, 3 max
  input  logic [8:0]  cfg_weight,  // 0..256: IR share (ycbcr, hsv) or inlay strength
  input  logic [3:0]  cfg_k4,      // inlay threshold: mean + cfg_k4/4 sigma
  input  logic [$clog2(MAX_H+1)-1:0] cfg_height,  // lines per frame (ends the statistics)
  // Infrared in
  input  logic [7:0]  s_ir_axis_tdata,
  input  logic        s_ir_axis_tvalid,
  output logic        s_ir_axis_tready,
  input  logic        s_ir_axis_tuser,
  input  logic        s_ir_axis_tlast,
  // Visible in (RGB888)
  input  logic [23:0] s_vis_axis_tdata,
  input  logic        s_vis_axis_tvalid,
  output logic        s_vis_axis_tready,
  input  logic        s_vis_axis_tuser,
  input  logic        s_vis_axis_tlast,
  // Fused out (RGB888)
  output logic [23:0] m_axis_tdata,
  output logic        m_axis_tvalid,
  input  logic        m_axis_tready,
  output logic        m_axis_tuser,
  output logic        m_axis_tlast,
  // Status
  input  logic        err_clear,   // clears status_err (a flag raised in the same clock stays)
  output logic [2:0]  status_err   // [0] streams out of step, [1] statistics late, [2] short frame
);

  if (MAX_W < 1 || MAX_H < 1) begin : gen_bad_size
    $fatal(1, "tarmac_fusion: MAX_W and MAX_H must be >= 1 (got %0d x %0d)", MAX_W, MAX_H);
  end

  localparam int PixW   = $clog2(MAX_W * MAX_H + 1);
  localparam int RowW   = $clog2(MAX_H + 1);
  localparam int Stages = 11;  // registers from the join to the output skid buffer

  // ----------------------------------------------------------------------- join
  logic adv;  // the pipeline moves (output skid buffer has room)
  logic heads, user_differs, drop_ir, drop_vis, take;

  assign heads        = s_ir_axis_tvalid && s_vis_axis_tvalid;
  assign user_differs = heads && (s_ir_axis_tuser != s_vis_axis_tuser);
  assign drop_ir      = user_differs && s_vis_axis_tuser;   // IR behind: skip to its SOF
  assign drop_vis     = user_differs && s_ir_axis_tuser;
  assign take         = heads && !user_differs && adv;
  assign s_ir_axis_tready  = (adv && s_vis_axis_tvalid && !user_differs) || drop_ir;
  assign s_vis_axis_tready = (adv && s_ir_axis_tvalid && !user_differs) || drop_vis;

  // ----------------------------------------------------------------------- settings per frame
  logic [1:0]      mode_q;
  logic [8:0]      weight_q;
  // The frame's statistics and k, captured at its SOF handshake (the threshold is formed from
  // them two pipeline stages later, so no multiply or add sits on the capture path).
  logic [11:0]     m16_f, sigma16_f;
  logic [3:0]      k4_f;
  logic            stats_f;
  logic [RowW-1:0] height_q, row_q;
  logic            last_q;      // the open frame's line in progress is its last (cfg_height)
  logic            in_frame_q;  // a frame is open (its SOF was taken, its last line not yet)
  logic            sof;
  logic [1:0]      mode_b;
  logic [8:0]      weight_b;
  logic            stats_busy, stats_valid;
  logic [11:0]     m16, sigma16;

  assign sof      = take && s_ir_axis_tuser;
  assign mode_b   = sof ? cfg_mode   : mode_q;
  assign weight_b = sof ? cfg_weight : weight_q;

  // Frame end for the statistics: the tlast of line cfg_height - 1. Whether a line is the last
  // is decided when it begins (last_q), so the line count's compare stays off the enables.
  logic line_end, frame_done, short_frame, late_stats, step_err;
  assign line_end    = take && s_ir_axis_tlast;
  assign frame_done  = line_end && (sof ? (RowW'(1) >= cfg_height) : (in_frame_q && last_q));
  assign short_frame = sof && in_frame_q;            // a new SOF before the last line
  assign late_stats  = sof && stats_busy;            // engine still on the previous frame
  assign step_err    = user_differs || (take && s_ir_axis_tlast != s_vis_axis_tlast);

  always_ff @(posedge clk) begin
    if (rst) begin
      mode_q     <= '0;
      weight_q   <= '0;
      m16_f      <= '0;
      sigma16_f  <= '0;
      k4_f       <= '0;
      stats_f    <= 1'b0;
      height_q   <= '0;
      row_q      <= '0;
      last_q     <= 1'b0;
      in_frame_q <= 1'b0;
    end else if (take) begin
      mode_q   <= mode_b;
      weight_q <= weight_b;
      if (sof) begin
        height_q  <= cfg_height;
        m16_f     <= m16;
        sigma16_f <= sigma16;
        k4_f      <= cfg_k4;
        stats_f   <= stats_valid;
      end
      if (frame_done) begin
        in_frame_q <= 1'b0;
      end else if (sof) begin
        in_frame_q <= 1'b1;
        row_q      <= s_ir_axis_tlast ? RowW'(1) : '0;
        last_q     <= (s_ir_axis_tlast ? (RowW+1)'(2) : (RowW+1)'(1)) >= (RowW+1)'(cfg_height);
      end else if (line_end) begin
        row_q  <= row_q + RowW'(1);
        last_q <= (RowW+1)'(row_q) + (RowW+1)'(2) >= (RowW+1)'(height_q);
      end
    end
  end

  tarmac_fusion_stats #(
    .PIX_W (PixW)
  ) u_stats (
    .clk         (clk),
    .rst         (rst),
    .pix_valid   (take && (sof || in_frame_q)),
    .pix_first   (sof),
    .pix         (s_ir_axis_tdata),
    .frame_done  (frame_done),
    .busy        (stats_busy),
    .stats_valid (stats_valid),
    .m16         (m16),
    .sigma16     (sigma16)
  );

  // ----------------------------------------------------------------------- valid bits
  // One per stage of tarmac_fusion_pixel (its registers move on adv, bubbles included).
  logic [Stages-1:0] v_q;   // valid per stage
  always_ff @(posedge clk) begin
    if (rst) begin
      v_q <= '0;
    end else if (adv) begin
      v_q <= {v_q[Stages-2:0], take};
    end
  end

  // ----------------------------------------------------------------------- arithmetic
  logic [23:0] out_rgb;
  logic        u11, l11;
  tarmac_fusion_pixel #(
    .SB_W (2)
  ) u_pix (
    .clk     (clk),
    .rst     (rst),
    .adv     (adv),
    .ir      (s_ir_axis_tdata),
    .rgb     (s_vis_axis_tdata),
    .mode    (mode_b),
    .weight  (weight_b),
    .sb_in   ({s_ir_axis_tuser, s_ir_axis_tlast}),
    .m16     (m16_f),
    .sigma16 (sigma16_f),
    .k4      (k4_f),
    .stats   (stats_f),
    .rgb_out (out_rgb),
    .sb_out  ({u11, l11})
  );

  // ----------------------------------------------------------------------- output
  logic [25:0] m_beat;
  tarmac_skid_buffer #(
    .DATA_W (26)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u11, l11, out_rgb}),
    .s_axis_tvalid (v_q[Stages-1]),
    .s_axis_tready (adv),
    .m_axis_tdata  (m_beat),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );
  assign m_axis_tuser = m_beat[25];
  assign m_axis_tlast = m_beat[24];
  assign m_axis_tdata = m_beat[23:0];

  // ----------------------------------------------------------------------- status
  logic [2:0] err_q;
  always_ff @(posedge clk) begin
    if (rst) err_q <= '0;
    else err_q <= (err_clear ? 3'b000 : err_q) | {short_frame, late_stats, step_err};
  end
  assign status_err = err_q;

endmodule

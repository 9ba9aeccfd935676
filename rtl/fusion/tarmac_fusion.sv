// SPDX-License-Identifier: Apache-2.0
// IR + visible fusion: two aligned AXI4-Stream video streams in, one RGB888 stream out (§4.4).
//
// s_ir_axis carries the 8-bit infrared (after CLAHE and registration), s_vis_axis the RGB888
// visible (channel c in bits 8c+7:8c); both are joined beat by beat and every output pixel is
// a function of the two input pixels at its position (tarmac.models.fusion is the bit-exact
// specification of every mode). One pixel per clock: the pipeline of PipeStages registers
// advances on the output skid buffer's registered ready, so m_axis_tready reaches no input.
//
// Settings (cfg_mode, cfg_weight, cfg_k4, cfg_height) are captured at the IR port's
// start-of-frame handshake and hold for that frame. The inlay mode's threshold is formed at
// that same handshake from the statistics of the last IR frame whose statistics engine had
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
  localparam int Stages = 8;  // registers from the join to the output skid buffer
  localparam logic [15:0] NoneHot = 16'hFFFF;  // threshold no 16*IR (<= 4080) exceeds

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
  logic [15:0]     thr_q;
  logic [RowW-1:0] height_q, row_q;
  logic            in_frame_q;  // a frame is open (its SOF was taken, its last line not yet)
  logic            sof;
  logic [1:0]      mode_b;
  logic [8:0]      weight_b;
  logic [15:0]     thr_b, thr_new;
  logic            stats_busy, stats_valid;
  logic [11:0]     m16, sigma16;
  logic [15:0]     k_sigma;

  assign sof      = take && s_ir_axis_tuser;
  assign k_sigma  = 16'(cfg_k4) * 16'(sigma16);
  assign thr_new  = stats_valid ? 16'(m16) + (k_sigma >> 2) : NoneHot;
  assign mode_b   = sof ? cfg_mode   : mode_q;
  assign weight_b = sof ? cfg_weight : weight_q;
  assign thr_b    = sof ? thr_new    : thr_q;

  // Frame end for the statistics: the tlast of line cfg_height - 1.
  logic line_end, frame_done, short_frame, late_stats, step_err;
  assign line_end    = take && s_ir_axis_tlast;
  assign frame_done  = line_end && (sof ? (RowW'(1) >= cfg_height) : (in_frame_q && row_q + RowW'(1) >= height_q));
  assign short_frame = sof && in_frame_q;            // a new SOF before the last line
  assign late_stats  = sof && stats_busy;            // engine still on the previous frame
  assign step_err    = user_differs || (take && s_ir_axis_tlast != s_vis_axis_tlast);

  always_ff @(posedge clk) begin
    if (rst) begin
      mode_q     <= '0;
      weight_q   <= '0;
      thr_q      <= NoneHot;
      height_q   <= '0;
      row_q      <= '0;
      in_frame_q <= 1'b0;
    end else if (take) begin
      mode_q   <= mode_b;
      weight_q <= weight_b;
      thr_q    <= thr_b;
      if (sof) height_q <= cfg_height;
      if (frame_done) begin
        in_frame_q <= 1'b0;
      end else if (sof) begin
        in_frame_q <= 1'b1;
        row_q      <= s_ir_axis_tlast ? RowW'(1) : '0;
      end else if (line_end) begin
        row_q <= row_q + RowW'(1);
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

  // ----------------------------------------------------------------------- pipeline
  // Stage k registers are named p<k>_*; every stage moves on adv (bubbles included).
  logic [Stages-1:0] v_q;   // valid per stage
  logic [Stages-1:0] u_q;   // tuser per stage
  logic [Stages-1:0] l_q;   // tlast per stage
  always_ff @(posedge clk) begin
    if (rst) begin
      v_q <= '0;
    end else if (adv) begin
      v_q <= {v_q[Stages-2:0], take};
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      u_q <= {u_q[Stages-2:0], s_ir_axis_tuser};
      l_q <= {l_q[Stages-2:0], s_ir_axis_tlast};
    end
  end

  // p1: the joined beat and its frame's settings.
  logic [7:0]  p1_ir, p1_r, p1_g, p1_b;
  logic [1:0]  p1_mode;
  logic [8:0]  p1_w;
  logic [15:0] p1_thr;
  always_ff @(posedge clk) begin
    if (adv) begin
      p1_ir   <= s_ir_axis_tdata;
      p1_r    <= s_vis_axis_tdata[7:0];
      p1_g    <= s_vis_axis_tdata[15:8];
      p1_b    <= s_vis_axis_tdata[23:16];
      p1_mode <= mode_b;
      p1_w    <= weight_b;
      p1_thr  <= thr_b;
    end
  end

  // p2: luma, hexcone extremes, inlay decision.
  logic [7:0]  p2_ir, p2_r, p2_g, p2_b, p2_y, p2_mx, p2_dl;
  logic [1:0]  p2_mode;
  logic [8:0]  p2_w;
  logic [10:0] p2_base;
  logic signed [8:0] p2_num;
  logic        p2_hot;
  logic [7:0]  mx1, mn1;
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [15:0] y_sum;
  /* verilator lint_on UNUSEDSIGNAL */
  always_comb begin
    mx1   = (p1_r >= p1_g) ? ((p1_r >= p1_b) ? p1_r : p1_b) : ((p1_g >= p1_b) ? p1_g : p1_b);
    mn1   = (p1_r <= p1_g) ? ((p1_r <= p1_b) ? p1_r : p1_b) : ((p1_g <= p1_b) ? p1_g : p1_b);
    // 77 R + 150 G + 29 B + 128, constants as shifts (77 = 64+8+4+1, 150 = 128+16+4+2,
    // 29 = 16+8+4+1): adders, no multiplier.
    y_sum = (16'(p1_r) << 6) + (16'(p1_r) << 3) + (16'(p1_r) << 2) + 16'(p1_r)
          + (16'(p1_g) << 7) + (16'(p1_g) << 4) + (16'(p1_g) << 2) + (16'(p1_g) << 1)
          + (16'(p1_b) << 4) + (16'(p1_b) << 3) + (16'(p1_b) << 2) + 16'(p1_b) + 16'd128;
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p2_ir   <= p1_ir;
      p2_r    <= p1_r;
      p2_g    <= p1_g;
      p2_b    <= p1_b;
      p2_mode <= p1_mode;
      p2_w    <= p1_w;
      p2_y    <= y_sum[15:8];
      p2_mx   <= mx1;
      p2_dl   <= mx1 - mn1;
      p2_hot  <= {4'd0, p1_ir, 4'd0} > p1_thr;
      // First maximum in R, G, B order picks the hexcone sector (as the model).
      if (mx1 == p1_r) begin
        p2_base <= 11'd0;
        p2_num  <= $signed({1'b0, p1_g}) - $signed({1'b0, p1_b});
      end else if (mx1 == p1_g) begin
        p2_base <= 11'd512;
        p2_num  <= $signed({1'b0, p1_b}) - $signed({1'b0, p1_r});
      end else begin
        p2_base <= 11'd1024;
        p2_num  <= $signed({1'b0, p1_r}) - $signed({1'b0, p1_g});
      end
    end
  end

  // p3: reciprocal lookups (256-entry ROMs, round(65536 / d)) and the luma mix.
  logic [16:0] recip_rom [256];
  for (genvar d = 0; d < 256; d++) begin : gen_recip
    assign recip_rom[d] = (d == 0) ? 17'd0 : 17'((65536 + d / 2) / d);
  end

  logic [7:0]  p3_ir, p3_r, p3_g, p3_b, p3_y, p3_mx, p3_dl, p3_yf;
  logic [1:0]  p3_mode;
  logic [8:0]  p3_w;
  logic [10:0] p3_base;
  logic signed [8:0] p3_num;
  logic        p3_hot;
  logic [16:0] p3_rmx, p3_rdl;
  always_ff @(posedge clk) begin
    if (adv) begin
      p3_ir   <= p2_ir;
      p3_r    <= p2_r;
      p3_g    <= p2_g;
      p3_b    <= p2_b;
      p3_y    <= p2_y;
      p3_mx   <= p2_mx;
      p3_dl   <= p2_dl;
      p3_mode <= p2_mode;
      p3_w    <= p2_w;
      p3_base <= p2_base;
      p3_num  <= p2_num;
      p3_hot  <= p2_hot;
      p3_rmx  <= recip_rom[p2_mx];
      p3_rdl  <= recip_rom[p2_dl];
      p3_yf   <= (p2_ir > p2_y) ? p2_ir : p2_y;  // the max mode's luma (ycbcr's is mixed in p5)
    end
  end

  // p4: saturation and hue.
  logic [7:0]  p4_ir, p4_r, p4_g, p4_b, p4_y, p4_mx, p4_yf;
  logic [1:0]  p4_mode;
  logic [8:0]  p4_w, p4_s;
  logic [10:0] p4_h;
  logic        p4_hot;
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [24:0] s_prod;
  /* verilator lint_on UNUSEDSIGNAL */
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic signed [26:0] f_prod;
  /* verilator lint_on UNUSEDSIGNAL */
  logic signed [11:0] h_raw;
  always_comb begin
    s_prod = 25'(p3_dl) * 25'(p3_rmx) + 25'd128;
    f_prod = 27'(p3_num) * 27'($signed({1'b0, p3_rdl})) + 27'sd128;
    h_raw  = $signed({1'b0, p3_base}) + 12'(f_prod >>> 8);
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p4_ir   <= p3_ir;
      p4_r    <= p3_r;
      p4_g    <= p3_g;
      p4_b    <= p3_b;
      p4_y    <= p3_y;
      p4_mx   <= p3_mx;
      p4_yf   <= p3_yf;
      p4_mode <= p3_mode;
      p4_w    <= p3_w;
      p4_hot  <= p3_hot;
      p4_s    <= s_prod[16:8];
      if (p3_dl == 8'd0) p4_h <= 11'd0;
      else if (h_raw < 0) p4_h <= 11'(h_raw + 12'sd1536);
      else p4_h <= 11'(h_raw);
    end
  end

  // p5: the IR as a hue, mixed with the visible hue.
  logic [7:0]  p5_ir, p5_r, p5_g, p5_b, p5_y, p5_v, p5_yf;
  logic [1:0]  p5_mode;
  logic [8:0]  p5_w, p5_s;
  logic [10:0] p5_h;
  logic        p5_hot;
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [20:0] mix_h;
  /* verilator lint_on UNUSEDSIGNAL */
  logic [10:0] mix_a, mix_b;
  always_comb begin
    // One pair of multipliers for both mixing modes (the mode holds for a frame):
    // ycbcr mixes IR with Y, hsv mixes the IR's hue 6 IR (= 4 IR + 2 IR) with H.
    mix_a = (p4_mode == 2'd1) ? (11'(p4_ir) << 2) + (11'(p4_ir) << 1) : 11'(p4_ir);
    mix_b = (p4_mode == 2'd1) ? p4_h : 11'(p4_y);
    mix_h = 21'(p4_w) * 21'(mix_a) + 21'(9'd256 - p4_w) * 21'(mix_b) + 21'd128;
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p5_ir   <= p4_ir;
      p5_r    <= p4_r;
      p5_g    <= p4_g;
      p5_b    <= p4_b;
      p5_y    <= p4_y;
      p5_v    <= p4_mx;
      p5_yf   <= (p4_mode == 2'd0) ? mix_h[15:8] : p4_yf;
      p5_mode <= p4_mode;
      p5_w    <= p4_w;
      p5_hot  <= p4_hot;
      p5_s    <= p4_s;
      p5_h    <= mix_h[18:8];
    end
  end

  // p6: HSV -> RGB products, first half (p and the two saturation-by-fraction terms).
  logic [7:0]  p6_ir, p6_r, p6_g, p6_b, p6_y, p6_v, p6_yf, p6_p, p6_sf;
  logic [8:0]  p6_sf2;
  logic [1:0]  p6_mode;
  logic [8:0]  p6_w;
  logic [2:0]  p6_sec;
  logic        p6_hot;
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] p_prod, sf_prod, sf2_prod;
  /* verilator lint_on UNUSEDSIGNAL */
  always_comb begin
    p_prod   = 17'(p5_v) * 17'(9'd256 - p5_s);
    sf_prod  = 17'(p5_s) * 17'(p5_h[7:0]);
    sf2_prod = 17'(p5_s) * 17'(9'd256 - 9'(p5_h[7:0]));
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p6_ir   <= p5_ir;
      p6_r    <= p5_r;
      p6_g    <= p5_g;
      p6_b    <= p5_b;
      p6_y    <= p5_y;
      p6_v    <= p5_v;
      p6_yf   <= p5_yf;
      p6_mode <= p5_mode;
      p6_w    <= p5_w;
      p6_hot  <= p5_hot;
      p6_sec  <= p5_h[10:8];
      p6_p    <= p_prod[15:8];
      p6_sf   <= sf_prod[15:8];
      p6_sf2  <= sf2_prod[16:8];
    end
  end

  // p7: q and t, and the other modes' channels.
  logic [7:0]  p7_v, p7_p, p7_q, p7_t;
  logic [2:0]  p7_sec;
  logic [1:0]  p7_mode;
  logic [23:0] p7_other;  // ycbcr / max / inlay result
  // Full-width products: the low byte is the rounding remainder (>> 8) and the top bits are
  // zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] q_prod, t_prod;
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]  q_a, t_a;
  logic [8:0]  q_b, t_b;
  logic signed [9:0] dy;
  logic [23:0] luma_rgb, inlay_rgb;
  function automatic logic [7:0] sat8(input logic signed [9:0] x);
    sat8 = (x < 0) ? 8'd0 : (x > 10'sd255) ? 8'd255 : x[7:0];
  endfunction
  always_comb begin
    // Two multipliers serve hsv (q, t) and inlay (the dimmed G, B): one mode per frame, so
    // their operands are multiplexed rather than the products.
    q_a     = (p6_mode == 2'd1) ? p6_v : p6_g;
    t_a     = (p6_mode == 2'd1) ? p6_v : p6_b;
    q_b     = (p6_mode == 2'd1) ? 9'd256 - 9'(p6_sf) : 9'd256 - p6_w;
    t_b     = (p6_mode == 2'd1) ? 9'd256 - p6_sf2 : 9'd256 - p6_w;
    q_prod  = 17'(q_a) * 17'(q_b);
    t_prod  = 17'(t_a) * 17'(t_b);
    dy        = $signed({2'b0, p6_yf}) - $signed({2'b0, p6_y});
    luma_rgb  = {sat8($signed({2'b0, p6_b}) + dy), sat8($signed({2'b0, p6_g}) + dy),
                 sat8($signed({2'b0, p6_r}) + dy)};
    inlay_rgb = p6_hot ? {t_prod[15:8], q_prod[15:8], (p6_ir > p6_r) ? p6_ir : p6_r}
                       : {p6_b, p6_g, p6_r};
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p7_v     <= p6_v;
      p7_p     <= p6_p;
      p7_q     <= q_prod[15:8];
      p7_t     <= t_prod[15:8];
      p7_sec   <= p6_sec;
      p7_mode  <= p6_mode;
      p7_other <= (p6_mode == 2'd2) ? inlay_rgb : luma_rgb;
    end
  end

  // p8: the hexcone sector's channel order, and the output word.
  logic [23:0] p8_rgb, hsv_rgb;
  always_comb begin
    unique case (p7_sec)
      3'd0:    hsv_rgb = {p7_p, p7_t, p7_v};
      3'd1:    hsv_rgb = {p7_p, p7_v, p7_q};
      3'd2:    hsv_rgb = {p7_t, p7_v, p7_p};
      3'd3:    hsv_rgb = {p7_v, p7_q, p7_p};
      3'd4:    hsv_rgb = {p7_v, p7_p, p7_t};
      default: hsv_rgb = {p7_q, p7_p, p7_v};
    endcase
  end
  always_ff @(posedge clk) begin
    if (adv) p8_rgb <= (p7_mode == 2'd1) ? hsv_rgb : p7_other;
  end

  // ----------------------------------------------------------------------- output
  logic [25:0] m_beat;
  tarmac_skid_buffer #(
    .DATA_W (26)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u_q[Stages-1], l_q[Stages-1], p8_rgb}),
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

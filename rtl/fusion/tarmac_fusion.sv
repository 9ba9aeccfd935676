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
  // The frame's statistics and k, captured at its SOF handshake (the threshold is formed from
  // them two pipeline stages later, so no multiply or add sits on the capture path).
  logic [11:0]     m16_f, sigma16_f;
  logic [3:0]      k4_f;
  logic            stats_f;
  logic [RowW-1:0] height_q, row_q;
  logic            in_frame_q;  // a frame is open (its SOF was taken, its last line not yet)
  logic            sof;
  logic [1:0]      mode_b;
  logic [8:0]      weight_b;
  logic            stats_busy, stats_valid;
  logic [11:0]     m16, sigma16;

  assign sof      = take && s_ir_axis_tuser;
  assign mode_b   = sof ? cfg_mode   : mode_q;
  assign weight_b = sof ? cfg_weight : weight_q;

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
      m16_f      <= '0;
      sigma16_f  <= '0;
      k4_f       <= '0;
      stats_f    <= 1'b0;
      height_q   <= '0;
      row_q      <= '0;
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

  // Fields carried unchanged down the pipeline: c<k> holds them for stage k (aligned with
  // the p<k> registers); a field is born at the stage that computes it (y at 4, ymax at 5).
  typedef struct packed {
    logic [7:0] ir, r, g, b;
    logic [1:0] mode;
    logic [8:0] w;
    logic       hot;
    logic [7:0] v, y, ymax;
    logic [10:0] ir6;  // 6 IR: the IR as a hue (hsv mode), formed early off the multiplier path
  } carry_t;
  carry_t c2, c3, c4, c5, c6, c7, c8, c9;
  // The last stage reads only some of the carried fields.
  /* verilator lint_off UNUSEDSIGNAL */
  carry_t c10;
  /* verilator lint_on UNUSEDSIGNAL */
  carry_t c2_d, c4_d, c5_d;

  // p1: the joined beat and its frame's settings.
  logic [7:0]  p1_ir, p1_r, p1_g, p1_b;
  logic [1:0]  p1_mode;
  logic [8:0]  p1_w;
  always_ff @(posedge clk) begin
    if (adv) begin
      p1_ir   <= s_ir_axis_tdata;
      p1_r    <= s_vis_axis_tdata[7:0];
      p1_g    <= s_vis_axis_tdata[15:8];
      p1_b    <= s_vis_axis_tdata[23:16];
      p1_mode <= mode_b;
      p1_w    <= weight_b;
    end
  end

  // Every multiplier sits alone between two registers (its operands registered, its full
  // product registered; the rounding shift and any sum in the next stage): ECP5 reached 90 MHz
  // with a multiply and its sum in one clock. Fields a stage does not change ride along in
  // the `c<k>` registers below.

  // p2: weighted colour terms (shift-add: 77 = 64+8+4+1, 150 = 128+16+4+2, 29 = 16+8+4+1),
  // hexcone extremes.
  logic [15:0] p2_yr, p2_yg, p2_yb;
  logic [7:0]  p2_mx, p2_dl;
  logic [10:0] p2_base;
  logic signed [8:0] p2_num;
  logic [7:0]  mx1, mn1;
  always_comb begin
    mx1 = (p1_r >= p1_g) ? ((p1_r >= p1_b) ? p1_r : p1_b) : ((p1_g >= p1_b) ? p1_g : p1_b);
    mn1 = (p1_r <= p1_g) ? ((p1_r <= p1_b) ? p1_r : p1_b) : ((p1_g <= p1_b) ? p1_g : p1_b);
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p2_yr  <= (16'(p1_r) << 6) + (16'(p1_r) << 3) + (16'(p1_r) << 2) + 16'(p1_r);
      p2_yg  <= (16'(p1_g) << 7) + (16'(p1_g) << 4) + (16'(p1_g) << 2) + (16'(p1_g) << 1);
      p2_yb  <= (16'(p1_b) << 4) + (16'(p1_b) << 3) + (16'(p1_b) << 2) + 16'(p1_b);
      p2_mx  <= mx1;
      p2_dl  <= mx1 - mn1;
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

  // The inlay threshold of the pixel at each stage: k sigma at 2, the sum at 3, the
  // comparison born into the carry at 4 (the frame's captured values hold for the pixels in p1).
  logic [15:0] p2_ks, p3_thr;
  logic [11:0] p2_m16;
  logic        p2_stats;
  always_ff @(posedge clk) begin
    if (adv) begin
      p2_ks    <= 16'(k4_f) * 16'(sigma16_f);
      p2_m16   <= m16_f;
      p2_stats <= stats_f;
      p3_thr   <= p2_stats ? 16'(p2_m16) + (p2_ks >> 2) : NoneHot;
    end
  end

  // p3: luma, reciprocal lookups (256-entry ROMs, round(65536 / d)).
  logic [16:0] recip_rom [256];
  for (genvar d = 0; d < 256; d++) begin : gen_recip
    assign recip_rom[d] = (d == 0) ? 17'd0 : 17'((65536 + d / 2) / d);
  end
  logic [7:0]  p3_y, p3_dl;
  logic [10:0] p3_base;
  logic signed [8:0] p3_num;
  logic [16:0] p3_rmx, p3_rdl;
  // Full-width sums and products: the low byte is the rounding remainder (>> 8) and the top
  // bits are zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [15:0] y_sum;
  /* verilator lint_on UNUSEDSIGNAL */
  assign y_sum = p2_yr + p2_yg + p2_yb + 16'd128;
  always_ff @(posedge clk) begin
    if (adv) begin
      p3_y    <= y_sum[15:8];
      p3_dl   <= p2_dl;
      p3_base <= p2_base;
      p3_num  <= p2_num;
      p3_rmx  <= recip_rom[p2_mx];
      p3_rdl  <= recip_rom[p2_dl];
    end
  end

  // p4: saturation and hue products; the max mode's luma.
  logic [24:0] p4_sraw;
  logic signed [26:0] p4_fraw;
  logic [10:0] p4_base;
  logic        p4_gray;
  logic [7:0]  p4_ymax;
  always_ff @(posedge clk) begin
    if (adv) begin
      p4_sraw <= 25'(p3_dl) * 25'(p3_rmx);
      p4_fraw <= 27'(p3_num) * 27'($signed({1'b0, p3_rdl}));
      p4_base <= p3_base;
      p4_gray <= p3_dl == 8'd0;
      p4_ymax <= (c3.ir > p3_y) ? c3.ir : p3_y;
    end
  end

  // p5: S and H (rounded, hue wrapped to 0..1535).
  logic [8:0]  p5_s;
  logic [10:0] p5_h;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [24:0] s_round;
  logic signed [26:0] f_round;
  /* verilator lint_on UNUSEDSIGNAL */
  logic signed [11:0] h_raw;
  always_comb begin
    s_round = p4_sraw + 25'd128;
    f_round = p4_fraw + 27'sd128;
    h_raw   = $signed({1'b0, p4_base}) + 12'(f_round >>> 8);
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p5_s <= s_round[16:8];
      if (p4_gray) p5_h <= 11'd0;
      else if (h_raw < 0) p5_h <= 11'(h_raw + 12'sd1536);
      else p5_h <= 11'(h_raw);
    end
  end

  // p6: the mix products (ycbcr: IR with Y; hsv: the IR's hue 6 IR with H), one pair of
  // multipliers for both (the mode holds for a frame); 256 - S for the HSV products.
  logic [19:0] p6_ma, p6_mb;
  logic [8:0]  p6_s, p6_nots;
  logic [10:0] mix_a, mix_b;
  always_comb begin
    mix_a = (c5.mode == 2'd1) ? c5.ir6 : 11'(c5.ir);
    mix_b = (c5.mode == 2'd1) ? p5_h : 11'(c5.y);
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p6_ma   <= 20'(c5.w) * 20'(mix_a);
      p6_mb   <= 20'(9'd256 - c5.w) * 20'(mix_b);
      p6_s    <= p5_s;
      p6_nots <= 9'd256 - p5_s;
    end
  end

  // p7: the mixed luma (ycbcr) or hue (hsv).
  logic [10:0] p7_h2;
  logic [8:0]  p7_s, p7_nots;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [20:0] mix_sum;
  /* verilator lint_on UNUSEDSIGNAL */
  assign mix_sum = 21'(p6_ma) + 21'(p6_mb) + 21'd128;
  always_ff @(posedge clk) begin
    if (adv) begin
      p7_h2   <= mix_sum[18:8];
      p7_s    <= p6_s;
      p7_nots <= p6_nots;
    end
  end

  // p8: HSV -> RGB first products (p = V(256 - S), S f); the luma modes' colour.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] p8_praw;  // V (256 - S) <= 255 * 256: bits 15:8, the rest rounding
  /* verilator lint_on UNUSEDSIGNAL */
  logic [16:0] p8_sfraw;
  logic [8:0]  p8_s;
  logic [2:0]  p8_sec;
  logic [23:0] p8_luma;
  logic [7:0]  yf7;
  logic signed [9:0] dy;
  function automatic logic [7:0] sat8(input logic signed [9:0] x);
    sat8 = (x < 0) ? 8'd0 : (x > 10'sd255) ? 8'd255 : x[7:0];
  endfunction
  always_comb begin
    yf7 = (c7.mode == 2'd0) ? p7_h2[7:0] : c7.ymax;
    dy  = $signed({2'b0, yf7}) - $signed({2'b0, c7.y});
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p8_praw  <= 17'(c7.v) * 17'(p7_nots);
      p8_sfraw <= 17'(p7_s) * 17'(p7_h2[7:0]);
      p8_s     <= p7_s;
      p8_sec   <= p7_h2[10:8];
      p8_luma  <= {sat8($signed({2'b0, c7.b}) + dy), sat8($signed({2'b0, c7.g}) + dy),
                   sat8($signed({2'b0, c7.r}) + dy)};
    end
  end

  // p9: S f and S (256 - f) (= 256 S - S f), and the operands of the last two multipliers:
  // hsv's q = V(256 - S f) and t = V(256 - S(256 - f)), or the inlay's dimmed G and B.
  logic [7:0]  p9_p, p9_qa, p9_ta;
  logic [8:0]  p9_qb, p9_tb;
  logic [2:0]  p9_sec;
  logic [23:0] p9_luma;
  logic [7:0]  sf;
  logic [8:0]  sf2;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] sf2_raw;
  /* verilator lint_on UNUSEDSIGNAL */
  always_comb begin
    sf      = p8_sfraw[15:8];
    sf2_raw = {p8_s, 8'd0} - p8_sfraw;
    sf2     = sf2_raw[16:8];
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p9_p    <= p8_praw[15:8];
      p9_sec  <= p8_sec;
      p9_luma <= p8_luma;
      if (c8.mode == 2'd1) begin
        p9_qa <= c8.v;
        p9_ta <= c8.v;
        p9_qb <= 9'd256 - 9'(sf);
        p9_tb <= 9'd256 - sf2;
      end else begin
        p9_qa <= c8.g;
        p9_ta <= c8.b;
        p9_qb <= 9'd256 - c8.w;
        p9_tb <= 9'd256 - c8.w;
      end
    end
  end

  // p10: the last products.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] p10_qraw, p10_traw;  // products <= 255 * 256: bits 15:8, the rest rounding
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]  p10_p;
  logic [2:0]  p10_sec;
  logic [23:0] p10_luma;
  always_ff @(posedge clk) begin
    if (adv) begin
      p10_qraw <= 17'(p9_qa) * 17'(p9_qb);
      p10_traw <= 17'(p9_ta) * 17'(p9_tb);
      p10_p    <= p9_p;
      p10_sec  <= p9_sec;
      p10_luma <= p9_luma;
    end
  end

  // p11: the hexcone sector's channel order, the inlay, and the output word.
  logic [23:0] p11_rgb, hsv_rgb, inlay_rgb;
  logic [7:0]  q8, t8;
  always_comb begin
    q8 = p10_qraw[15:8];
    t8 = p10_traw[15:8];
    unique case (p10_sec)
      3'd0:    hsv_rgb = {p10_p, t8, c10.v};
      3'd1:    hsv_rgb = {p10_p, c10.v, q8};
      3'd2:    hsv_rgb = {t8, c10.v, p10_p};
      3'd3:    hsv_rgb = {c10.v, q8, p10_p};
      3'd4:    hsv_rgb = {c10.v, p10_p, t8};
      default: hsv_rgb = {q8, p10_p, c10.v};
    endcase
    inlay_rgb = c10.hot ? {t8, q8, (c10.ir > c10.r) ? c10.ir : c10.r} : {c10.b, c10.g, c10.r};
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      unique case (c10.mode)
        2'd1:    p11_rgb <= hsv_rgb;
        2'd2:    p11_rgb <= inlay_rgb;
        default: p11_rgb <= p10_luma;
      endcase
    end
  end

  always_comb begin
    c2_d      = '0;
    c2_d.ir   = p1_ir;
    c2_d.r    = p1_r;
    c2_d.g    = p1_g;
    c2_d.b    = p1_b;
    c2_d.mode = p1_mode;
    c2_d.w    = p1_w;
    c2_d.hot  = 1'b0;
    c2_d.v    = mx1;
    c2_d.ir6  = (11'(p1_ir) << 2) + (11'(p1_ir) << 1);
    c4_d      = c3;
    c4_d.y    = p3_y;
    c4_d.hot  = {4'd0, c3.ir, 4'd0} > p3_thr;
    c5_d      = c4;
    c5_d.ymax = p4_ymax;
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      c2  <= c2_d;
      c3  <= c2;
      c4  <= c4_d;
      c5  <= c5_d;
      c6  <= c5;
      c7  <= c6;
      c8  <= c7;
      c9  <= c8;
      c10 <= c9;
    end
  end

  // ----------------------------------------------------------------------- output
  logic [25:0] m_beat;
  tarmac_skid_buffer #(
    .DATA_W (26)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u_q[Stages-1], l_q[Stages-1], p11_rgb}),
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

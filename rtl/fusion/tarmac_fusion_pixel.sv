// SPDX-License-Identifier: Apache-2.0
// The fusion core's arithmetic: one IR pixel and one RGB888 pixel in, the fused RGB888 pixel
// out, 11 enabled clocks later (every mode of tarmac.models.fusion.fuse_frame, given the
// frame's settings and inlay statistics). No control: every register loads on `adv`, bubbles
// included; the caller (tarmac_fusion) joins the streams, captures the settings per frame,
// computes the statistics and carries the valid bits. SB_W side-band bits (the beat's tuser
// and tlast) travel with the pixel, so the caller needs no delay line of its own for them.
module tarmac_fusion_pixel #(
  parameter int SB_W = 2
) (
  input  logic            clk,
  input  logic            rst,     // resets the delay lines' pointers only
  input  logic            adv,     // the pipeline moves
  input  logic [7:0]      ir,      // the beat (stage 0) ...
  input  logic [23:0]     rgb,     //   visible, channel c in bits 8c+7:8c
  input  logic [1:0]      mode,    //   its frame's mode, 0 ycbcr, 1 hsv, 2 inlay, 3 max
  input  logic [8:0]      weight,  //   its frame's weight (0..256)
  input  logic [SB_W-1:0] sb_in,   //   side-band
  // The inlay threshold's inputs for the pixel in stage 1 (the values the caller
  // captured at this pixel's frame's SOF): mean and deviation x16, k x4, statistics valid.
  input  logic [11:0]     m16,
  input  logic [11:0]     sigma16,
  input  logic [3:0]      k4,
  input  logic            stats,
  output logic [23:0]     rgb_out, // stage 11's pixel (combinational from its registers)
  output logic [SB_W-1:0] sb_out
);

  // The delay lines' shared write pointer (one for all three: they advance together).
  logic [3:0] wa_q;
  always_ff @(posedge clk) begin
    if (rst) wa_q <= '0;
    else if (adv) wa_q <= wa_q + 4'd1;
  end

  // The side-band: a register at stage 1 (p1_sb), in u_c5 to stage 5, a register at stage 6
  // (c6_sb), in u_px7 to stage 11.
  logic [SB_W-1:0] p1_sb, c6_sb;

  // Fields carried unchanged down the first stages (aligned with the p<k> registers): the
  // mode in registers (c2, c3: it selects operands), the weight to stage 2; IR, G and B for
  // stage 3 from a distributed-RAM delay line written beside c2 (u_c3), IR once more in c4
  // (with the hot flag born there); all of them (IR, R or V, G, B, mode, weight) for stage 5
  // from a second delay line written beside c2 (u_c5: no flip-flops for stages 3 and 4), with
  // the side-band.
  // Stage 6 reads the mode and weight (c6_*). After stage 6 nothing of the input pixel
  // travels but one 24-bit word and the mode.
  typedef struct packed {
    logic [7:0] ir, r, g, b;
    logic [1:0] mode;
    logic [8:0] w;
    logic [SB_W-1:0] sb;
  } carry_t;
  carry_t     c2_d, c5;
  logic [7:0] c3_ir, c3_g, c3_b, c4_ir;
  logic [1:0] c2_mode, c3_mode, c6_mode;
  logic [8:0] c2_w, c6_w;
  logic       c4_hot, c5_hot;

  // p1: the joined beat and its frame's settings.
  logic [7:0]  p1_ir, p1_r, p1_g, p1_b;
  logic [1:0]  p1_mode;
  logic [8:0]  p1_w;
  always_ff @(posedge clk) begin
    if (adv) begin
      p1_ir   <= ir;
      p1_r    <= rgb[7:0];
      p1_g    <= rgb[15:8];
      p1_b    <= rgb[23:16];
      p1_mode <= mode;
      p1_w    <= weight;
      p1_sb   <= sb_in;
    end
  end

  // Every multiplier sits alone between two registers (its operands registered, its full
  // product registered; the rounding shift and any sum in the next stage): ECP5 reached 90 MHz
  // with a multiply and its sum in one clock. The mode holds for a frame, so the two
  // multipliers of stage 5 serve every mode: hsv's S and hue products, the ycbcr mix, the
  // inlay's dimmed G and B. The later ones (the hsv mix, p, S f, q or t) serve hsv alone.

  // p2: weighted colour terms (shift-add: 77 = 64+8+4+1, 150 = 128+16+4+2, 29 = 16+8+4+1),
  // hexcone extremes.
  logic [15:0] p2_yr, p2_yg, p2_yb;
  logic [7:0]  p2_mx, p2_dl;
  logic [10:0] p2_base;
  logic signed [8:0] p2_num;
  // The hexcone's extremes and sector from the six pairwise differences, all formed in
  // parallel from the stage-1 registers: each difference's borrow is a compare (x >= y), the
  // flags pick the maximum, the sector and max - min among values already formed, so one carry
  // chain and a few LUTs lie between stage 1 and stage 2 (comparing, then muxing, then
  // comparing the maximum again for the sector placed at 132.8 MHz on ECP5).
  logic [8:0]  d_rg, d_gr, d_rb, d_br, d_gb, d_bg;  // {borrow, x - y}
  logic        ge_rg, ge_gr, ge_rb, ge_br, ge_gb, ge_bg;
  logic        r_max, g_max, r_min, g_min;
  logic [7:0]  mx1, dl1;
  always_comb begin
    d_rg  = {1'b0, p1_r} - {1'b0, p1_g};
    d_gr  = {1'b0, p1_g} - {1'b0, p1_r};
    d_rb  = {1'b0, p1_r} - {1'b0, p1_b};
    d_br  = {1'b0, p1_b} - {1'b0, p1_r};
    d_gb  = {1'b0, p1_g} - {1'b0, p1_b};
    d_bg  = {1'b0, p1_b} - {1'b0, p1_g};
    ge_rg = !d_rg[8];
    ge_gr = !d_gr[8];
    ge_rb = !d_rb[8];
    ge_br = !d_br[8];
    ge_gb = !d_gb[8];
    ge_bg = !d_bg[8];
    // First maximum in R, G, B order (the model's sector order); the minimum's value alone
    // matters, so any order does for it.
    r_max = ge_rg && ge_rb;
    g_max = !r_max && ge_gb;
    r_min = ge_gr && ge_br;
    g_min = !r_min && ge_bg;
    mx1   = r_max ? p1_r : g_max ? p1_g : p1_b;
    // max - min: the difference of the two (0 when one channel is both, i.e. all equal).
    if (r_max) dl1 = r_min ? 8'd0 : g_min ? d_rg[7:0] : d_rb[7:0];
    else if (g_max) dl1 = r_min ? d_gr[7:0] : d_gb[7:0];
    else dl1 = r_min ? d_br[7:0] : g_min ? d_bg[7:0] : 8'd0;
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p2_yr  <= (16'(p1_r) << 6) + (16'(p1_r) << 3) + (16'(p1_r) << 2) + 16'(p1_r);
      p2_yg  <= (16'(p1_g) << 7) + (16'(p1_g) << 4) + (16'(p1_g) << 2) + (16'(p1_g) << 1);
      p2_yb  <= (16'(p1_b) << 4) + (16'(p1_b) << 3) + (16'(p1_b) << 2) + 16'(p1_b);
      p2_mx  <= mx1;
      p2_dl  <= dl1;
      // The sector's base and numerator (G - B, B - R or R - G, 9-bit two's complement).
      if (r_max) begin
        p2_base <= 11'd0;
        p2_num  <= $signed(d_gb);
      end else if (g_max) begin
        p2_base <= 11'd512;
        p2_num  <= $signed(d_br);
      end else begin
        p2_base <= 11'd1024;
        p2_num  <= $signed(d_rg);
      end
    end
  end

  // The inlay threshold of the pixel at each stage (the frame's captured values hold for the
  // pixels in p1), m16 + ((k4 sigma16) >> 2) by shift-add (k4 has 4 bits; a multiplier for a
  // per-frame constant): k4 sigma16 = 4 (2 k4[3] + k4[2]) sigma16 + (2 k4[1] + k4[0]) sigma16,
  // so the threshold is m16 + (2 k4[3] + k4[2]) sigma16 + (((2 k4[1] + k4[0]) sigma16) >> 2):
  // the first sum and the low part at 2, the threshold at 3, the comparison born into the
  // carry at 4. Below 2^15 (m16 <= 4080, sigma16 <= 2040).
  logic [14:0] p2_thr_hi, p3_thr;
  logic [13:0] p2_ks_lo;
  logic        p2_stats, p3_stats;
  always_ff @(posedge clk) begin
    if (adv) begin
      p2_thr_hi <= 15'(m16) + (k4[3] ? 15'(sigma16) << 1 : 15'd0)
                            + (k4[2] ? 15'(sigma16) : 15'd0);
      p2_ks_lo  <= (k4[1] ? 14'(sigma16) << 1 : 14'd0) + (k4[0] ? 14'(sigma16) : 14'd0);
      p2_stats  <= stats;
      p3_thr    <= p2_thr_hi + 15'(p2_ks_lo >> 2);
      p3_stats  <= p2_stats;
    end
  end

  // p3: luma, reciprocal lookups (256-entry ROM, round(65536 / d)), read as one block-RAM
  // ROM with two read ports (the address registers are the RAM's own, p2_mx and p2_dl feed
  // them); p4 registers the RAM outputs in the fabric before the multipliers. As a LUT decode
  // the table took 7.5 ns on ECP5 (134 MHz); read straight into a multiplier, the RAM's
  // clock-to-output (4.3 ns without its output register) left 106 MHz.
  // (Yosys would build the table from LUTs on xc6v without the attribute.)
  (* rom_style = "block" *) logic [16:0] recip_rom [256];
  initial begin
    for (int d = 0; d < 256; d++) begin
      recip_rom[d] = (d == 0) ? 17'd0 : 17'((65536 + d / 2) / d);
    end
  end
  logic [7:0]  p3_y, p3_dl;
  logic [10:0] p3_base;
  logic signed [8:0] p3_num;
  logic [16:0] p3_rmx, p3_rdl;
  logic [8:0]  p3_wop;  // the luma modes' first-multiplier operand: w (ycbcr) or 256 - w
  // Full-width sums and products: the low byte is the rounding remainder (>> 8) and the top
  // bits are zero by the ranges in tarmac.models.fusion.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [15:0] y_sum;
  /* verilator lint_on UNUSEDSIGNAL */
  assign y_sum = p2_yr + p2_yg + p2_yb + 16'd128;
  // The ROM reads, alone in their process (a block-RAM read port with its clock enable).
  always_ff @(posedge clk) begin
    if (adv) begin
      p3_rmx <= recip_rom[p2_mx];
      p3_rdl <= recip_rom[p2_dl];
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p3_y    <= y_sum[15:8];
      p3_dl   <= p2_dl;
      p3_base <= p2_base;
      p3_num  <= p2_num;
      p3_wop  <= (c2_mode == 2'd0) ? c2_w : 9'd256 - c2_w;
    end
  end

  // p4: the operands of the two stage-5 multipliers, per mode (one LUT after the RAM):
  //   hsv:   dl x R16[max] (S),   num x R16[dl] (hue)
  //   ycbcr: w x (IR - Y)  (the mix w IR + (256 - w) Y = 256 Y + w (IR - Y))
  //   inlay: (256 - w) x G,       (256 - w) x B     (the hot pixels' dimmed G and B)
  // and the max mode's luma change max(IR, Y) - Y = max(IR - Y, 0).
  logic signed [17:0] p4_a1, p4_a2;
  logic signed [9:0]  p4_b1, p4_b2;
  logic [10:0] p4_base;
  logic        p4_gray;
  logic [7:0]  p4_dmax;
  logic signed [9:0] dly;  // IR - Y
  assign dly = $signed({2'b0, c3_ir}) - $signed({2'b0, p3_y});
  always_ff @(posedge clk) begin
    if (adv) begin
      p4_base <= p3_base;
      p4_gray <= p3_dl == 8'd0;
      p4_dmax <= dly[9] ? 8'd0 : dly[7:0];
      if (c3_mode == 2'd1) begin
        p4_a1 <= $signed({1'b0, p3_rmx});
        p4_b1 <= $signed({2'b0, p3_dl});
        p4_a2 <= $signed({1'b0, p3_rdl});
        p4_b2 <= $signed({p3_num[8], p3_num});
      end else begin
        p4_a1 <= $signed({9'b0, p3_wop});
        p4_b1 <= (c3_mode == 2'd0) ? dly : $signed({2'b0, c3_g});
        p4_a2 <= $signed({9'b0, p3_wop});
        p4_b2 <= $signed({2'b0, c3_b});
      end
    end
  end

  // p5: the two products.
  logic signed [27:0] p5_m1, p5_m2;
  logic [10:0] p5_base;
  logic        p5_gray;
  logic [7:0]  p5_dmax;
  logic signed [12:0] p5_e0, p5_e1;
  logic [10:0] p5_ir6, ir6;  // 6 IR: the IR as a hue (hsv mode)
  assign ir6 = (11'(c4_ir) << 2) + (11'(c4_ir) << 1);
  always_ff @(posedge clk) begin
    if (adv) begin
      p5_m1   <= p4_a1 * p4_b1;
      p5_m2   <= p4_a2 * p4_b2;
      p5_base <= p4_base;
      p5_gray <= p4_gray;
      p5_dmax <= p4_dmax;
      // 6 IR - H for both outcomes of the hue's wrap-around, but for the product's share.
      p5_ir6  <= ir6;
      p5_e0   <= $signed({2'b0, ir6}) - $signed({2'b0, p4_base});
      p5_e1   <= $signed({2'b0, ir6}) - $signed({2'b0, p4_base}) - 13'sd1536;
    end
  end

  // p6: hsv: S and H (rounded, hue wrapped to 0..1535), and the operands of the hue mix
  // w 6 IR + (256 - w) H = 256 H + w (6 IR - H), the difference formed beside H (from
  // p5_e0/p5_e1), not after it. Every mode: the pixel word and the luma change dy that the
  // next stage adds to each channel (ycbcr: (w (IR - Y) + 128) >> 8; max: max(IR - Y, 0);
  // inlay: the pixel, hot or not, and dy = 0; hsv: V, in the red byte since stage 2).
  logic [8:0]  p6_s;
  logic [10:0] p6_b;
  logic signed [11:0] p6_d;
  logic [23:0] p6_px;
  logic signed [9:0] p6_dy;
  /* verilator lint_off UNUSEDSIGNAL */
  logic signed [27:0] s_round, f_round, y_round;
  logic signed [12:0] d0, d1;  // within -1535..1530
  /* verilator lint_on UNUSEDSIGNAL */
  logic signed [11:0] h_raw, fr8;
  always_comb begin
    s_round = p5_m1 + 28'sd128;
    y_round = p5_m1 + 28'sd128;
    f_round = p5_m2 + 28'sd128;
    fr8     = 12'(f_round >>> 8);
    h_raw   = $signed({1'b0, p5_base}) + fr8;
    d0      = p5_e0 - 13'(fr8);
    d1      = p5_e1 - 13'(fr8);
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p6_s <= s_round[16:8];
      if (p5_gray) begin
        p6_b <= 11'd0;
        p6_d <= $signed({1'b0, p5_ir6});
      end else if (h_raw < 0) begin
        p6_b <= 11'(h_raw + 12'sd1536);
        p6_d <= d1[11:0];
      end else begin
        p6_b <= 11'(h_raw);
        p6_d <= d0[11:0];
      end
      unique case (c5.mode)
        2'd0:    p6_dy <= 10'(y_round >>> 8);
        2'd3:    p6_dy <= $signed({2'b0, p5_dmax});
        default: p6_dy <= '0;
      endcase
      unique case (c5.mode)
        2'd2:    p6_px <= c5_hot ? {p5_m2[15:8], p5_m1[15:8], (c5.ir > c5.r) ? c5.ir : c5.r}
                                 : {c5.b, c5.g, c5.r};
        default: p6_px <= {c5.b, c5.g, c5.r};
      endcase
    end
  end

  // p7: the hue mix product (hsv); 256 - S for the HSV products; the luma modes' colour
  // c + dy, saturated (dy = 0 leaves the inlay's and hsv's word as it is). From here the
  // word's low byte (V in hsv mode) travels in registers (p7_v .. p11_v: stages 8, 10 and 11
  // read it); its G and B bytes, the mode, tuser and tlast travel in the delay line u_px7
  // (written beside p7, read as stage 11's): no flip-flops for stages 7 to 11.
  logic signed [21:0] p7_m;   // w (a - b), |.| <= 256 * 1535
  logic [10:0] p7_b;
  logic [8:0]  p7_s, p7_nots;
  logic [7:0]  p7_v;
  logic [23:0] px7_d;
  function automatic logic [7:0] sat8(input logic signed [9:0] x);
    sat8 = (x < 0) ? 8'd0 : (x > 10'sd255) ? 8'd255 : x[7:0];
  endfunction
  always_ff @(posedge clk) begin
    if (adv) begin
      p7_m    <= $signed({1'b0, c6_w}) * p6_d;  // signed 10 x 12 bits: one DSP
      p7_b    <= p6_b;
      p7_s    <= p6_s;
      p7_nots <= 9'd256 - p6_s;
      p7_v    <= px7_d[7:0];
    end
  end
  assign px7_d = {sat8($signed({2'b0, p6_px[23:16]}) + p6_dy),
                  sat8($signed({2'b0, p6_px[15:8]}) + p6_dy),
                  sat8($signed({2'b0, p6_px[7:0]}) + p6_dy)};

  // Stage 11's G and B bytes, mode (the output picks hsv's channels or the pixel word),
  // tuser and tlast: written with stage 7, read 5 enabled clocks later.
  logic [15:0] px11_hi;
  logic [1:0]  md11;
  tarmac_fusion_dly #(
    .DATA_W (SB_W + 18),
    .DEPTH  (5)
  ) u_px7 (
    .clk (clk),
    .en  (adv),
    .wa  (wa_q),
    .d   ({c6_sb, c6_mode, px7_d[23:8]}),
    .q   ({sb_out, md11, px11_hi})
  );

  // p8: the mixed hue.
  logic [10:0] p8_h2;
  logic [8:0]  p8_s, p8_nots;
  logic [7:0]  p8_v;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [21:0] mix_sum;  // w a + (256 - w) b + 128 >= 0, below 2^19
  /* verilator lint_on UNUSEDSIGNAL */
  assign mix_sum = 22'({p7_b, 8'd0}) + 22'(p7_m) + 22'd128;
  always_ff @(posedge clk) begin
    if (adv) begin
      p8_h2   <= mix_sum[18:8];
      p8_s    <= p7_s;
      p8_nots <= p7_nots;
      p8_v    <= p7_v;
    end
  end

  // p9: HSV -> RGB first products. S f on a multiplier; p = V(256 - S) >> 8 (needed only at
  // the output, so it has time) by quarter squares from a block-RAM table, no multiplier:
  // a b = floor((a + b)^2 / 4) - floor((a - b)^2 / 4) exactly (a + b and a - b have the same
  // parity), with a = V <= 255 and b = 256 - S <= 256, so a + b <= 511. The table's two read
  // ports take a + b and |a - b| (the RAM's address registers are the p9 stage), p10 registers
  // its outputs in the fabric, p11 holds the difference's bits 15:8. V is the pixel word's low
  // byte.
  (* rom_style = "block" *) logic [15:0] qsq_rom [512];
  initial begin
    for (int k = 0; k < 512; k++) qsq_rom[k] = 16'((k * k) / 4);
  end
  logic [8:0]  qs_sum, qs_dif;
  logic [15:0] p9_qs_a, p9_qs_b;
  assign qs_sum = 9'(p8_v) + p8_nots;
  assign qs_dif = (9'(p8_v) >= p8_nots) ? 9'(p8_v) - p8_nots : p8_nots - 9'(p8_v);
  always_ff @(posedge clk) begin
    if (adv) begin
      p9_qs_a <= qsq_rom[qs_sum];
      p9_qs_b <= qsq_rom[qs_dif];
    end
  end
  logic [16:0] p9_sfraw;
  logic [8:0]  p9_s;
  logic [2:0]  p9_sec;
  logic [7:0]  p9_v;
  always_ff @(posedge clk) begin
    if (adv) begin
      p9_sfraw <= 17'(p8_s) * 17'(p8_h2[7:0]);
      p9_s     <= p8_s;
      p9_sec   <= p8_h2[10:8];
      p9_v     <= p8_v;
    end
  end

  // p10: S f and S (256 - f) (= 256 S - S f); each hexcone sector uses one of
  // q = V(256 - S f) and t = V(256 - S(256 - f)) (q in the odd sectors, t in the even), so
  // one multiplier forms the one the pixel needs.
  logic [15:0] p10_qs_a, p10_qs_b;
  logic [8:0]  p10_x;
  logic [2:0]  p10_sec;
  logic [7:0]  p10_v;
  logic [7:0]  sf;
  logic [8:0]  sf2;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] sf2_raw;
  /* verilator lint_on UNUSEDSIGNAL */
  always_comb begin
    sf      = p9_sfraw[15:8];
    sf2_raw = {p9_s, 8'd0} - p9_sfraw;
    sf2     = sf2_raw[16:8];
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      p10_qs_a <= p9_qs_a;
      p10_qs_b <= p9_qs_b;
      p10_sec <= p9_sec;
      p10_v   <= p9_v;
      p10_x   <= p9_sec[0] ? 9'd256 - 9'(sf) : 9'd256 - sf2;
    end
  end

  // p11: the last product.
  /* verilator lint_off UNUSEDSIGNAL */
  logic [16:0] p11_qtraw;  // product <= 255 * 256: bits 15:8, the rest rounding
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]  p11_p;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [15:0] pdiff;  // V (256 - S) <= 255 * 256: bits 15:8, the rest rounding
  /* verilator lint_on UNUSEDSIGNAL */
  assign pdiff = p10_qs_a - p10_qs_b;
  logic [2:0]  p11_sec;
  logic [7:0]  p11_v;
  always_ff @(posedge clk) begin
    if (adv) begin
      p11_qtraw <= 17'(p10_v) * 17'(p10_x);
      p11_p     <= pdiff[15:8];
      p11_sec   <= p10_sec;
      p11_v     <= p10_v;
    end
  end

  // Out of stage 11 (into the output skid buffer, no register of its own): the hexcone
  // sector's channel order (hsv), else the pixel word.
  logic [23:0] hsv_rgb;
  logic [7:0]  qt8, v11;
  always_comb begin
    qt8 = p11_qtraw[15:8];
    v11 = p11_v;
    unique case (p11_sec)
      3'd0:    hsv_rgb = {p11_p, qt8, v11};
      3'd1:    hsv_rgb = {p11_p, v11, qt8};
      3'd2:    hsv_rgb = {qt8, v11, p11_p};
      3'd3:    hsv_rgb = {v11, qt8, p11_p};
      3'd4:    hsv_rgb = {v11, p11_p, qt8};
      default: hsv_rgb = {qt8, p11_p, v11};
    endcase
  end
  assign rgb_out = (md11 == 2'd1) ? hsv_rgb : {px11_hi, p11_v};

  always_comb begin
    c2_d.ir   = p1_ir;
    c2_d.r    = (p1_mode == 2'd1) ? mx1 : p1_r;  // hsv needs V alone, in the red field
    c2_d.g    = p1_g;
    c2_d.b    = p1_b;
    c2_d.mode = p1_mode;
    c2_d.w    = p1_w;
    c2_d.sb   = p1_sb;
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      c2_mode <= p1_mode;
      c2_w    <= p1_w;
      c3_mode <= c2_mode;
      c4_ir   <= c3_ir;
      c4_hot  <= p3_stats && ({3'd0, c3_ir, 4'd0} > p3_thr);
      c5_hot  <= c4_hot;
      c6_mode <= c5.mode;
      c6_w    <= c5.w;
      c6_sb   <= c5.sb;
    end
  end
  // Stage 3's IR, G and B, written with stage 2, read 2 enabled clocks later.
  tarmac_fusion_dly #(
    .DATA_W (24),
    .DEPTH  (2)
  ) u_c3 (
    .clk (clk),
    .en  (adv),
    .wa  (wa_q),
    .d   ({p1_ir, p1_g, p1_b}),
    .q   ({c3_ir, c3_g, c3_b})
  );
  // Stage 5's fields, written with stage 2, read 4 enabled clocks later.
  tarmac_fusion_dly #(
    .DATA_W (43 + SB_W),  // $bits(carry_t): IR, R, G, B, mode, weight, side-band (Yosys
                          // reads no $bits of a typedef here)
    .DEPTH  (4)
  ) u_c5 (
    .clk (clk),
    .en  (adv),
    .wa  (wa_q),
    .d   (c2_d),
    .q   (c5)
  );

endmodule

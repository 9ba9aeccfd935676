// SPDX-License-Identifier: Apache-2.0
// Homography coordinate generator: per output pixel, the source point as a remap coefficient word.
//
// Contract: docs/cores/warp.md "Arithmetic" (thesis eq. 2.24, Fig. 4.13 b, §4.3). The numerators
// and the denominator are affine in (x, y), so they are kept as running sums (6 adders, no
// multiplier, exact: no drift); the projective division is a normalisation of D to 24 bits, a
// 1024-entry seed ROM, one Newton step and two products. The model is
// src/tarmac/models/warp.py (_words); every step below names the model's step.
//
// The pipeline advances as one block when the output slice has room (`adv`, a register), so no
// combinational path runs from m_coef_tready into the datapath. Every pixel carries its frame's
// source limits and row, so frames (even of one pixel) follow each other without a drain.
module tarmac_warp_coord #(
  parameter int MAX_W = 1024,  // largest output / source width (<= 2047: the fill word's column)
  parameter int MAX_H = 1024   // largest output / source height (<= 4096)
) (
  input  logic                       clk,
  input  logic                       rst,

  // Frame descriptor (head of the top's settings FIFO); taken (desc_ready) when a frame starts.
  input  logic                       desc_valid,
  output logic                       desc_ready,
  input  logic signed [47:0]         desc_n00, desc_n01, desc_n02,  // x numerator, 2^-28 units
  input  logic signed [47:0]         desc_n10, desc_n11, desc_n12,  // y numerator, 2^-28 units
  input  logic signed [39:0]         desc_d0, desc_d1, desc_d2,     // denominator, 2^-36 units
  input  logic [$clog2(MAX_W+1)-1:0] desc_w,   // output frame width (1..MAX_W, clamped)
  input  logic [$clog2(MAX_H+1)-1:0] desc_h,   // output frame height
  input  logic [$clog2(MAX_W+1)-1:0] desc_sw,  // source width (fill limit)
  input  logic [$clog2(MAX_H+1)-1:0] desc_sh,  // source height

  output logic [31:0]                m_coef_tdata,
  output logic                       m_coef_tvalid,
  input  logic                       m_coef_tready,
  output logic                       m_coef_tuser
);

  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  localparam int NW = 48;                 // numerator registers and sums
  localparam int DW = 40;                 // denominator registers and sums
  localparam logic [31:0] FILL_WORD = 32'hFFE0_0000;

  if (MAX_W < 2 || MAX_W > 2047) begin : gen_bad_max_w
    $fatal(1, "tarmac_warp_coord: MAX_W must be within 2..2047 (got %0d)", MAX_W);
  end
  if (MAX_H < 1 || MAX_H > 4096) begin : gen_bad_max_h
    $fatal(1, "tarmac_warp_coord: MAX_H must be within 1..4096 (got %0d)", MAX_H);
  end

  // Bit length of a non-negative value (0 for 0), a priority encoder over two stages (one
  // stage was the ECP5 critical path, 7.61 ns): p2a takes the bit length within each byte,
  // p2 the highest non-zero byte's, plus 8 per byte below it.
  localparam int NG = NW / 8;
  function automatic logic [3:0] bitlen8(input logic [7:0] v);
    logic [3:0] b;
    b = '0;
    for (int i = 0; i < 8; i++) begin
      if (v[i]) b = 4'(i + 1);
    end
    bitlen8 = b;
  endfunction
  function automatic logic [4*NG-1:0] bitlen_bytes(input logic [NW-1:0] v);
    for (int g = 0; g < NG; g++) begin
      bitlen_bytes[4*g +: 4] = bitlen8(v[8*g +: 8]);
    end
  endfunction
  function automatic logic [5:0] bitlen_join(input logic [4*NG-1:0] l);
    logic [5:0] b;
    b = '0;
    for (int g = 0; g < NG; g++) begin
      if (l[4*g +: 4] != 4'd0) b = 6'(8 * g) + 6'(l[4*g +: 4]);
    end
    bitlen_join = b;
  endfunction

  // Reciprocal seeds, SEED[i] = round(2^25 / (2049 + 2i)) ~ 2^14 / (1 + (i + 0.5)/1024):
  // the midpoint of each of the 1024 mantissa intervals (model: SEED).
  logic [13:0] seed_rom [0:1023];
  initial begin
    for (int i = 0; i < 1024; i++) begin
      seed_rom[i] = 14'(((1 << 26) + (2049 + 2 * i)) / (2 * (2049 + 2 * i)));
    end
  end

  // ------------------------------------------------------------------ issue
  logic adv;                 // the whole pipeline moves this clock
  logic active_q;            // a frame is being issued
  logic [WW-1:0] x_q;
  logic [HW-1:0] y_q;
  logic [WW-1:0] swm1_q;
  logic [HW-1:0] shm1_q;
  logic signed [NW-1:0] n00_q, n01_q, n10_q, n11_q;
  logic signed [DW-1:0] d0_q, d1_q;
  logic signed [NW-1:0] xr_q, yr_q, xc_q, yc_q;   // row start and current pixel sums
  logic signed [DW-1:0] dr_q, dc_q;
  logic issue;
  // End-of-row / end-of-frame flags, registered (x_q == W - 1, y_q == H - 1): the ~300 row
  // and pixel sum registers' enable and select then come from flip-flops (the compare in
  // front of that fan-out was the ECP5 critical path, 7.87 ns). wm2_q, hm2_q: size - 2,
  // compared with the counters ahead of time.
  logic xlast_q, ylast_q, w1_q;
  logic [WW-1:0] wm2_q;
  logic [HW-1:0] hm2_q;

  assign issue      = adv && active_q;
  assign desc_ready = !active_q && desc_valid;

  always_ff @(posedge clk) begin
    if (rst) begin
      active_q <= 1'b0;
    end else if (desc_ready) begin
      active_q <= 1'b1;
    end else if (issue && xlast_q && ylast_q) begin
      active_q <= 1'b0;
    end
  end

  logic signed [NW-1:0] xr_next, yr_next;
  logic signed [DW-1:0] dr_next;
  assign xr_next = xr_q + n01_q;
  assign yr_next = yr_q + n11_q;
  assign dr_next = dr_q + d1_q;

  always_ff @(posedge clk) begin
    if (desc_ready) begin
      n00_q <= desc_n00;  n01_q <= desc_n01;
      n10_q <= desc_n10;  n11_q <= desc_n11;
      d0_q  <= desc_d0;   d1_q  <= desc_d1;
      xr_q  <= desc_n02;  yr_q  <= desc_n12;  dr_q <= desc_d2;
      xc_q  <= desc_n02;  yc_q  <= desc_n12;  dc_q <= desc_d2;
      x_q   <= '0;
      y_q   <= '0;
      wm2_q <= desc_w - WW'(2);
      hm2_q <= desc_h - HW'(2);
      w1_q    <= desc_w == WW'(1);
      xlast_q <= desc_w == WW'(1);
      ylast_q <= desc_h == HW'(1);
      swm1_q <= desc_sw - WW'(1);
      shm1_q <= desc_sh - HW'(1);
    end else if (issue) begin
      if (xlast_q) begin
        x_q  <= '0;
        y_q  <= y_q + HW'(1);
        xlast_q <= w1_q;
        ylast_q <= y_q == hm2_q;
        xr_q <= xr_next;  yr_q <= yr_next;  dr_q <= dr_next;
        xc_q <= xr_next;  yc_q <= yr_next;  dc_q <= dr_next;
      end else begin
        x_q  <= x_q + WW'(1);
        xlast_q <= x_q == wm2_q;
        xc_q <= xc_q + n00_q;
        yc_q <= yc_q + n10_q;
        dc_q <= dc_q + d0_q;
      end
    end
  end

  // ------------------------------------------------------------------ pipeline
  // Valid bits and the carried frame data (row, first-word flag, source limits).
  localparam int NS = 17;
  logic [NS:1] v_q;
  logic [NS:1] sof_q;
  logic [HW-1:0] y_p [NS:1];
  logic [WW-1:0] swm1_p [NS:1];
  logic [HW-1:0] shm1_p [NS:1];

  always_ff @(posedge clk) begin
    if (rst) begin
      v_q <= '0;
    end else if (adv) begin
      v_q <= {v_q[NS-1:1], issue};
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      sof_q     <= {sof_q[NS-1:1], (x_q == '0 && y_q == '0)};
      y_p[1]    <= y_q;
      swm1_p[1] <= swm1_q;
      shm1_p[1] <= shm1_q;
      for (int s = 2; s <= NS; s++) begin
        y_p[s]    <= y_p[s-1];
        swm1_p[s] <= swm1_p[s-1];
        shm1_p[s] <= shm1_p[s-1];
      end
    end
  end

  // p1: the pixel's sums (model step 1).
  logic signed [NW-1:0] x1_q, y1_q;
  logic signed [DW-1:0] d1s_q;
  // p2a: bit lengths within each byte; p2: bit lengths (step 3).
  logic signed [NW-1:0] x2a_q, y2a_q;
  logic signed [DW-1:0] d2a_q;
  logic [4*NG-1:0] lb2a_q, lx2a_q, ly2a_q;
  logic signed [NW-1:0] x2_q, y2_q;
  logic signed [DW-1:0] d2_q;
  logic [5:0] b2_q, sx2_q, sy2_q;
  // p3: D > 0, overflow, shifts by multiples of 8; p4: the rest of the shift.
  logic       ok3_q;
  logic [2:0] shf3_q;
  logic [29:0] xs3_q, ys3_q;   // window of X·2^17 >> coarse: the 23 result bits + 7
  logic [30:0] ds3_q;          // window of D·2^23 >> coarse: the 24 result bits + 7
  logic       ok4_q;
  logic signed [22:0] xn4_q, yn4_q;
  logic [23:0] dm4_q;
  // p5: seed read (the block RAM's read register); p5b: a register after the block RAM, so
  // its slow clock-to-out (ECP5 DP16KD without its output register: 4.26 ns) meets no logic;
  // p6: Dm·r0 (two partial products); p7: delta; p8: r0·delta; p9: R;
  // p10: partial products of Xn·R, Yn·R; p11, p11b: their sums; p12: rounding; p13: fill
  // tests and dy; p14: the clamp of dy and the word.
  // The wide products are split at bit 17 of the unsigned operand, so each partial product fits
  // one DSP48E1 (25x18) and the sum of the partial products gets a stage of its own (timing).
  logic       ok5_q, ok5b_q, ok6_q, ok7_q, ok8_q, ok9_q, ok10_q, ok11_q, ok11b_q, ok12_q;
  logic signed [22:0] xn5_q, yn5_q, xn5b_q, yn5b_q, xn6_q, yn6_q, xn7_q, yn7_q, xn8_q, yn8_q, xn9_q, yn9_q;
  logic [23:0] dm5_q, dm5b_q;
  logic [13:0] r05_q, r05b_q, r06_q, r07_q, r08_q;
  logic [30:0] t6l_q;          // Dm[16:0]·r0
  logic [20:0] t6h_q;          // Dm[23:17]·r0
  logic signed [17:0] dl7_q;
  logic signed [32:0] p8_q;
  logic [24:0] r9_q;
  // R = Rh·2^17 + Rl (Rl = R[16:0], Rh = R[24:17]) and Xn = Xh·2^17 + Xl (Xl = Xn[16:0]
  // unsigned, Xh = Xn[22:17] signed), so each partial product is at most 18 x 18 (one ECP5
  // MULT18X18D; the s23 x u17 product of one stage took two and a fabric sum: 7.86 ns).
  logic [33:0]        pxll_q, pyll_q;   // Xl·Rl (u17 x u17)
  logic [24:0]        pxlh_q, pylh_q;   // Xl·Rh (u17 x u8)
  logic signed [22:0] pxhl_q, pyhl_q;   // Xh·Rl (s6 x u17)
  logic signed [13:0] pxhh_q, pyhh_q;   // Xh·Rh (s6 x u8)
  logic signed [47:0] pxlo11_q, pylo11_q;   // Xl·R
  logic signed [47:0] pxhi11_q, pyhi11_q;   // Xh·R
  logic signed [47:0] px11_q, py11_q;
  logic signed [20:0] wx12_q, wy12_q;
  logic        in13_q;
  logic signed [14:0] dy13_q;
  logic signed [20:0] wx13_q;
  logic [5:0]  wy13_q;
  logic [31:0] word14_q;

  always_ff @(posedge clk) begin
    if (adv) begin
      // p1
      x1_q  <= xc_q;
      y1_q  <= yc_q;
      d1s_q <= dc_q;
      // p2a
      x2a_q  <= x1_q;
      y2a_q  <= y1_q;
      d2a_q  <= d1s_q;
      lb2a_q <= bitlen_bytes(NW'(d1s_q));
      lx2a_q <= bitlen_bytes(x1_q ^ {NW{x1_q[NW-1]}});
      ly2a_q <= bitlen_bytes(y1_q ^ {NW{y1_q[NW-1]}});
      // p2
      x2_q  <= x2a_q;
      y2_q  <= y2a_q;
      d2_q  <= d2a_q;
      b2_q  <= bitlen_join(lb2a_q);
      sx2_q <= bitlen_join(lx2a_q);
      sy2_q <= bitlen_join(ly2a_q);
      // p3: (b - 1) >> 3 selects the coarse shift; D <= 0 or sig(X) > b + 4 -> no source
      ok3_q  <= !d2_q[DW-1] && (d2_q != '0) && ({1'b0, sx2_q} <= {1'b0, b2_q} + 7'd4)
                && ({1'b0, sy2_q} <= {1'b0, b2_q} + 7'd4);
      shf3_q <= 3'(b2_q - 6'd1);
      xs3_q  <= 30'($signed({x2_q, 17'b0}) >>> {(b2_q - 6'd1) >> 3, 3'b000});
      ys3_q  <= 30'($signed({y2_q, 17'b0}) >>> {(b2_q - 6'd1) >> 3, 3'b000});
      ds3_q  <= 31'(({d2_q[DW-2:0], 23'b0}) >> {(b2_q - 6'd1) >> 3, 3'b000});
      // p4
      ok4_q <= ok3_q;
      xn4_q <= 23'(xs3_q >> shf3_q);
      yn4_q <= 23'(ys3_q >> shf3_q);
      dm4_q <= 24'(ds3_q >> shf3_q);
      // p5: seed ROM (a block RAM read, registered)
      ok5_q <= ok4_q;
      xn5_q <= xn4_q;  yn5_q <= yn4_q;
      dm5_q <= dm4_q;
      r05_q <= seed_rom[dm4_q[22:13]];
      // p5b: the seed out of the block RAM into the fabric
      ok5b_q <= ok5_q;
      xn5b_q <= xn5_q;  yn5b_q <= yn5_q;
      dm5b_q <= dm5_q;
      r05b_q <= r05_q;
      // p6: t = Dm·r0
      ok6_q <= ok5b_q;
      xn6_q <= xn5b_q;  yn6_q <= yn5b_q;
      r06_q <= r05b_q;
      t6l_q <= 31'(dm5b_q[16:0]) * 31'(r05b_q);
      t6h_q <= 21'(dm5b_q[23:17]) * 21'(r05b_q);
      // p7: delta = (2^37 - t) >> 10 (fits s18: |delta| < 2^16, datasheet)
      ok7_q <= ok6_q;
      xn7_q <= xn6_q;  yn7_q <= yn6_q;
      r07_q <= r06_q;
      dl7_q <= 18'((39'sd1 <<< 37) - $signed({1'b0, 38'(t6l_q) + (38'(t6h_q) << 17)}) >>> 10);
      // p8: r0·delta
      ok8_q <= ok7_q;
      xn8_q <= xn7_q;  yn8_q <= yn7_q;
      r08_q <= r07_q;
      p8_q  <= $signed({1'b0, r07_q}) * 33'(dl7_q);
      // p9: R = (r0 << 10) + ((r0·delta) >> 17)
      ok9_q <= ok8_q;
      xn9_q <= xn8_q;  yn9_q <= yn8_q;
      r9_q  <= 25'({1'b0, r08_q, 10'b0}) + 25'(p8_q >>> 17);
      // p10: partial products of the source point times 2^33 (step 5)
      ok10_q <= ok9_q;
      pxll_q <= 34'(xn9_q[16:0]) * 34'(r9_q[16:0]);
      pyll_q <= 34'(yn9_q[16:0]) * 34'(r9_q[16:0]);
      pxlh_q <= 25'(xn9_q[16:0]) * 25'(r9_q[24:17]);
      pylh_q <= 25'(yn9_q[16:0]) * 25'(r9_q[24:17]);
      pxhl_q <= 23'($signed(xn9_q[22:17])) * $signed({6'b0, r9_q[16:0]});
      pyhl_q <= 23'($signed(yn9_q[22:17])) * $signed({6'b0, r9_q[16:0]});
      pxhh_q <= 14'($signed(xn9_q[22:17])) * $signed({6'b0, r9_q[24:17]});
      pyhh_q <= 14'($signed(yn9_q[22:17])) * $signed({6'b0, r9_q[24:17]});
      // p11: Xl·R = Xl·Rl + Xl·Rh·2^17 and Xh·R = Xh·Rl + Xh·Rh·2^17
      ok11_q   <= ok10_q;
      pxlo11_q <= $signed({14'b0, pxll_q}) + $signed({6'b0, pxlh_q, 17'b0});
      pylo11_q <= $signed({14'b0, pyll_q}) + $signed({6'b0, pylh_q, 17'b0});
      pxhi11_q <= 48'(pxhl_q) + (48'(pxhh_q) <<< 17);
      pyhi11_q <= 48'(pyhl_q) + (48'(pyhh_q) <<< 17);
      // p11b: Xn·R = Xl·R + Xh·R·2^17
      ok11b_q <= ok11_q;
      px11_q  <= pxlo11_q + (pxhi11_q <<< 17);
      py11_q  <= pylo11_q + (pyhi11_q <<< 17);
      // p12: (q + 8) >> 4 with q = p >> 23, i.e. 1/64 px rounded half up
      ok12_q <= ok11b_q;
      wx12_q <= 21'(((px11_q >>> 23) + 48'sd8) >>> 4);
      wy12_q <= 21'(((py11_q >>> 23) + 48'sd8) >>> 4);
      // p13: fill test against the source (step 6) and the row offset dy
      in13_q   <= in_source(ok12_q, wx12_q, wy12_q, swm1_p[NS-2], shm1_p[NS-2]);
      dy13_q   <= $signed({1'b0, wy12_q[19:6]}) - $signed({1'b0, 14'(y_p[NS-2])});
      wx13_q   <= wx12_q;
      wy13_q   <= wy12_q[5:0];
      // p14: dy clamped to 9 bits, and the word (subtract, compares and clamp in one clock
      // were the ECP5 critical path after the seed register: 9.5 ns, 105.8 MHz, one seed)
      word14_q <= make_word(in13_q, wx13_q, wy13_q, dy13_q);
    end
  end

  function automatic logic in_source(input logic ok, input logic signed [20:0] wx,
                                     input logic signed [20:0] wy, input logic [WW-1:0] swm1,
                                     input logic [HW-1:0] shm1);
    in_source = ok && !wx[20] && !wy[20] && (wx <= $signed({4'b0, 11'(swm1), 6'b0}))
                && (wy <= $signed({3'b0, 12'(shm1), 6'b0}));
  endfunction

  /* verilator lint_off UNUSEDSIGNAL */  // the word keeps wx[16:0]
  function automatic logic [31:0] make_word(input logic in_src, input logic signed [20:0] wx,
                                            input logic [5:0] wy_frac,
                                            input logic signed [14:0] dy_in);
  /* verilator lint_on UNUSEDSIGNAL */
    // dy fits s9 exactly when its bits 14..8 are all equal; else it saturates by its sign.
    // (Two clamp compares in series, two carry chains, were the ECP5 critical path at
    // 5ad478a: 6.98 ns, 143.4 MHz, seed 1.)
    logic [8:0] dy;
    dy = (dy_in[14:8] == 7'h00 || dy_in[14:8] == 7'h7F) ? dy_in[8:0]
         : (dy_in[14] ? 9'h100 : 9'h0FF);
    make_word = in_src ? {wx[16:6], dy, wx[5:0], wy_frac} : FILL_WORD;
  endfunction

  // ------------------------------------------------------------------ output slice
  logic out_ready;
  tarmac_skid_buffer #(
    .DATA_W(33)
  ) u_out_skid (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({sof_q[NS], word14_q}),
    .s_axis_tvalid (v_q[NS]),
    .s_axis_tready (out_ready),
    .m_axis_tdata  ({m_coef_tuser, m_coef_tdata}),
    .m_axis_tvalid (m_coef_tvalid),
    .m_axis_tready (m_coef_tready)
  );
  assign adv = out_ready;

endmodule

// SPDX-License-Identifier: Apache-2.0
// Ground / obstacle classifier (thesis §2.9.1, §4.5.2, §5.5.2; Ibarra Manzano's texture/colour
// classifier): RGB888 in, one class byte per pixel out (1 = obstacle, 0 = ground / border).
//
// Front (9 clocks, one enable, then a register slice): sRGB decode ROM, fixed-point XYZ/white matrix, CIE f() ROM,
// L8 a8 b8 (OpenCV's 8-bit Lab layout). Then an 8x8 tarmac_window of {b8, a8, L8}, of which
// only the two newest columns are used: per row the pair (x-1, x) of q = L8 >> 3 gives
// s = q + q_left, |d|, s^2, d^2 and HLUT[|d|]; column sums; window sums kept incrementally
// (each accepted column added, the one 8 columns older subtracted: exact in modular
// arithmetic); Unser features (S1, D2, HS, C2 +- 64 D2 with C2 = 64 S2 - S1^2) and the
// colour sums; N_STUMPS stumps {feature, threshold, le, gt} from the STUMPS parameter,
// summed weights > 0 = obstacle. CLUSTER = 1 adds Unser's cluster shade and prominence
// (features 8, 9: central moments of s from S3 = sum s^3, S4 = sum s^4, exact modulo 2^34 /
// 2^45; the model's cluster variant, tarmac.models.texture.stream_features(cluster=True)). Position (x, y) carries the class of the window whose
// bottom-right corner is (x, y): 0 unless x >= 8 and y >= 7. Golden model:
// tarmac.models.texture (stream_mask); contract docs/cores/texture.md.
module tarmac_texture #(
  parameter int MAX_W = 1024,  // widest frame (>= 2)
  parameter int MAX_H = 768,   // tallest frame
  parameter bit CLUSTER = 1'b0, // 1: also cluster shade and prominence (features 8, 9)
  parameter logic [64*tarmac_texture_pkg::N_STUMPS-1:0] STUMPS =
    CLUSTER ? tarmac_texture_pkg::CLUSTER_STUMPS : tarmac_texture_pkg::DEFAULT_STUMPS,
  localparam int XW = $clog2(MAX_W + 1),
  localparam int YW = $clog2(MAX_H + 1)
) (
  input  logic          clk,
  input  logic          rst,
  input  logic [XW-1:0] cfg_width,      // } captured at the SOF handshake (carried with the beat)
  input  logic [YW-1:0] cfg_height,     // }
  input  logic [23:0]   s_axis_tdata,   // R [7:0], G [15:8], B [23:16]
  input  logic          s_axis_tvalid,
  output logic          s_axis_tready,
  input  logic          s_axis_tuser,
  input  logic          s_axis_tlast,
  output logic [7:0]    m_axis_tdata,   // 1 = obstacle
  output logic          m_axis_tvalid,
  input  logic          m_axis_tready,
  output logic          m_axis_tuser,
  output logic          m_axis_tlast,
  input  logic          err_clear,
  output logic          err_frame
);

  localparam int N_STUMPS = tarmac_texture_pkg::N_STUMPS;
  localparam logic [72*256-1:0]  PROD0 = tarmac_texture_pkg::PROD0;
  localparam logic [72*256-1:0]  PROD1 = tarmac_texture_pkg::PROD1;
  localparam logic [72*256-1:0]  PROD2 = tarmac_texture_pkg::PROD2;
  localparam logic [12*64-1:0]   SQ    = tarmac_texture_pkg::SQ;
  localparam logic [13*4096-1:0] FLUT  = tarmac_texture_pkg::FLUT;
  localparam logic [8*32-1:0]    HLUT  = tarmac_texture_pkg::HLUT;
  localparam int W12 = 12;
  localparam int W14 = 14;
  localparam int W16 = 16;
  localparam int W18 = 18;
  localparam int W24 = 24;
  localparam int W27 = 27;
  localparam int W6  = 6;
  localparam int W9  = 9;
  localparam int W11 = 11;
  localparam int W13 = 13;
  localparam int W15 = 15;
  localparam int W20 = 20;
  localparam int W21 = 21;
  localparam int W25 = 25;
  localparam int W26 = 26;
  localparam int FB  = XW + YW + 2;   // carried beside the front's data: width, height, user, last
  // CLUSTER = 1: one back-end stage more (the s^3 / s^4 table reads registered per row before
  // the row-pair sums), the base features delayed to match (latency 26 instead of 25)
  localparam int CL  = CLUSTER ? 1 : 0;
  localparam int NB  = 11 + CL;       // back-end stages carrying valid / flags

  // ------------------------------------------------------------------ tables
  // prod_rom_j[v] = {GAMMA[v] * MAT[2][j], GAMMA[v] * MAT[1][j], GAMMA[v] * MAT[0][j]}: the
  // sRGB decode and the matrix products in one table per channel (no multiplier)
  // (tarmac_sdp_ram_oreg with its contents, HAS_INIT = 1, and the write port tied off: read
  // latch and the block RAM's own output register, f1 / f1b and f4 / f4b below; the f()
  // table once per channel)

  // ------------------------------------------------------------------ front (enable ce)
  // ce comes from flip-flops only: the register slice between the front and the window
  // (u_front_out) gives a registered ready, so the window's ready chain (line buffer ready ->
  // SOF gate -> s_axis_tready) no longer runs into the enables of the front's 9 stages and
  // block RAMs (the ECP5 critical path of xga_cluster at aabddd6: 6.84 ns into prod_rom2 CEB)
  logic          ce, win_in_ready, front_ready;
  logic [8:0]    fv_q;
  logic [FB-1:0] fb_q [9];
  assign ce            = front_ready || !fv_q[8];
  assign s_axis_tready = ce;

  always_ff @(posedge clk) begin
    if (rst) begin
      fv_q <= '0;
    end else if (ce) begin
      fv_q <= {fv_q[7:0], s_axis_tvalid};
    end
  end
  always_ff @(posedge clk) begin
    if (ce) begin
      fb_q[0] <= {cfg_width, cfg_height, s_axis_tuser, s_axis_tlast};
      for (int k = 1; k < 9; k++) fb_q[k] <= fb_q[k-1];
    end
  end

  // f1: sRGB decode and matrix products (table per channel, read latch);
  // f1b: the table's output register (on ECP5 the DP16KD's own: its slow unregistered
  // output, 4.1 ns, no longer reaches a fabric flip-flop)
  logic [71:0] lin_r [3];
  tarmac_sdp_ram_oreg #(.DATA_W (72), .DEPTH (256), .HAS_INIT (1'b1), .INIT (PROD0)) u_prod0 (
    .clk (clk), .wr_en (1'b0), .wr_addr ('0), .wr_data ('0),
    .rd_en (ce), .rd_addr (s_axis_tdata[7:0]), .out_en (ce), .rd_data (lin_r[0]));
  tarmac_sdp_ram_oreg #(.DATA_W (72), .DEPTH (256), .HAS_INIT (1'b1), .INIT (PROD1)) u_prod1 (
    .clk (clk), .wr_en (1'b0), .wr_addr ('0), .wr_data ('0),
    .rd_en (ce), .rd_addr (s_axis_tdata[15:8]), .out_en (ce), .rd_data (lin_r[1]));
  tarmac_sdp_ram_oreg #(.DATA_W (72), .DEPTH (256), .HAS_INIT (1'b1), .INIT (PROD2)) u_prod2 (
    .clk (clk), .wr_en (1'b0), .wr_addr ('0), .wr_data ('0),
    .rd_en (ce), .rd_addr (s_axis_tdata[23:16]), .out_en (ce), .rd_data (lin_r[2]));
  // f2: the products of row i (X, Y, Z), registered once more (as the multiplies were)
  logic [24:0] prod_q [9];
  always_ff @(posedge clk) begin
    if (ce) begin
      for (int i = 0; i < 3; i++) begin
        for (int j = 0; j < 3; j++) begin
          prod_q[3*i+j] <= W25'(lin_r[j][24*i +: 24]);
        end
      end
    end
  end
  // f3: sums, round, clip to 12 bits
  logic [26:0] tsum [3];
  logic [11:0] t_q  [3];
  always_comb begin
    for (int i = 0; i < 3; i++) begin
      tsum[i] = W27'(prod_q[3*i]) + W27'(prod_q[3*i+1]) + W27'(prod_q[3*i+2]) + 27'd2048;
    end
  end
  always_ff @(posedge clk) begin
    if (ce) begin
      for (int i = 0; i < 3; i++) begin
        t_q[i] <= (tsum[i][26:24] != 3'd0) ? 12'hfff : tsum[i][23:12];
      end
    end
  end
  // f4: f() table (read latch); f4b: its output register (as f1b)
  logic [12:0] f_r [3];
  for (genvar i = 0; i < 3; i++) begin : gen_f
    tarmac_sdp_ram_oreg #(.DATA_W (13), .DEPTH (4096), .HAS_INIT (1'b1), .INIT (FLUT)) u_f (
      .clk (clk), .wr_en (1'b0), .wr_addr ('0), .wr_data ('0),
      .rd_en (ce), .rd_addr (t_q[i]), .out_en (ce), .rd_data (f_r[i]));
  end
  // f4c: the differences (their own clock: ECP5 119 MHz with difference and product in one)
  logic signed [13:0] dxy, dyz;
  logic        [12:0] fy_q;
  always_ff @(posedge clk) begin
    if (ce) begin
      dxy  <= $signed({1'b0, f_r[0]}) - $signed({1'b0, f_r[1]});
      dyz  <= $signed({1'b0, f_r[1]}) - $signed({1'b0, f_r[2]});
      fy_q <= f_r[1];
    end
  end
  // f5: products by constants as shifts and adds (no multiplier):
  // 4733 = 4096 + 512 + 128 - 2 - 1, 500 = 512 - 16 + 4, 200 = 128 + 64 + 8
  logic        [25:0] pl_q;
  logic signed [23:0] pa_q, pb_q;
  logic signed [23:0] dxy24, dyz24;
  assign dxy24 = W24'(dxy);
  assign dyz24 = W24'(dyz);
  always_ff @(posedge clk) begin
    if (ce) begin
      pl_q <= (W26'(fy_q) << 12) + (W26'(fy_q) << 9) + (W26'(fy_q) << 7)
            - (W26'(fy_q) << 1) - W26'(fy_q);
      pa_q <= (dxy24 <<< 9) - (dxy24 <<< 4) + (dxy24 <<< 2);
      pb_q <= (dyz24 <<< 7) + (dyz24 <<< 6) + (dyz24 <<< 3);
    end
  end
  // f6: L8, a8, b8. The offsets folded into one constant each (a8 = floor((pa + 2048) / 4096)
  // + 128 = floor((pa + 2048 + 128 * 4096) / 4096)), the clip by the top bits of the sum
  // (negative: the sign; above 255: any bit above the 8 of the result) instead of compares
  logic signed [27:0] lsh;
  logic signed [24:0] ash, bsh;
  logic [7:0]         l8_q, a8_q, b8_q;
  always_comb begin
    lsh = $signed({2'b0, pl_q}) - 28'sd2641101;                 // - 2673869 + 32768
    ash = $signed({pa_q[23], pa_q}) + 25'sd526336;               // + 2048 + 128 * 4096
    bsh = $signed({pb_q[23], pb_q}) + 25'sd526336;
  end
  always_ff @(posedge clk) begin
    if (ce) begin
      l8_q <= lsh[27] ? 8'd0 : (|lsh[26:24]) ? 8'd255 : lsh[23:16];
      a8_q <= ash[24] ? 8'd0 : (|ash[23:20]) ? 8'd255 : ash[19:12];
      b8_q <= bsh[24] ? 8'd0 : (|bsh[23:20]) ? 8'd255 : bsh[19:12];
    end
  end

  // ------------------------------------------------------------------ front -> window slice
  // one clock more latency (25): {size, user, last, b8, a8, L8} through a skid buffer
  logic [FB+23:0] fw_data;
  logic           fw_valid;
  tarmac_skid_buffer #(
    .DATA_W (FB + 24)
  ) u_front_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({fb_q[8], b8_q, a8_q, l8_q}),
    .s_axis_tvalid (fv_q[8]),
    .s_axis_tready (front_ready),
    .m_axis_tdata  (fw_data),
    .m_axis_tvalid (fw_valid),
    .m_axis_tready (win_in_ready)
  );

  // ------------------------------------------------------------------ window
  logic [8*8*24-1:0] win;
  logic              win_valid, win_user, win_last, win_full, win_eof, adv;
  logic [XW-1:0]     win_x, win_w;
  logic [YW-1:0]     win_y, win_h;
  logic              win_cfg;

  tarmac_window #(
    .DATA_W (24),
    .MAX_W  (MAX_W),
    .MAX_H  (MAX_H),
    .SIZE   (8),
    .CFG_W  (1)
  ) u_window (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (fw_data[FB+23 -: XW]),
    .cfg_height    (fw_data[26 +: YW]),
    .s_cfg         (1'b0),
    .s_axis_tdata  (fw_data[23:0]),
    .s_axis_tvalid (fw_valid),
    .s_axis_tready (win_in_ready),
    .s_axis_tuser  (fw_data[25]),
    .s_axis_tlast  (fw_data[24]),
    .m_axis_tdata  (win),
    .m_axis_tvalid (win_valid),
    .m_axis_tready (adv),
    .m_axis_tuser  (win_user),
    .m_axis_tlast  (win_last),
    .m_x           (win_x),
    .m_y           (win_y),
    .m_full        (win_full),
    .m_eof         (win_eof),
    .m_width       (win_w),
    .m_height      (win_h),
    .m_cfg         (win_cfg),
    .err_clear     (err_clear),
    .err_frame     (err_frame)
  );

  // ------------------------------------------------------------------ back (enable adv)
  // flags per stage: valid, user, last, full
  logic [NB-1:0] bv_q;
  logic [3:0]    bf_q [NB];  // {user, last, full, -}
  always_ff @(posedge clk) begin
    if (rst) begin
      bv_q <= '0;
    end else if (adv) begin
      bv_q <= {bv_q[NB-2:0], win_valid};
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      bf_q[0] <= {win_user, win_last, win_full && (win_x != XW'(7)), 1'b0};
      for (int k = 1; k < NB; k++) bf_q[k] <= bf_q[k-1];
    end
  end

  // b1: per row pair sums / differences, colour column sums
  logic [5:0]  s_q  [8];
  logic [4:0]  ad_q [8];
  logic [10:0] cl1_q, ca1_q, cb1_q;
  logic [10:0] cl1, ca1, cb1;
  for (genvar r = 0; r < 8; r++) begin : gen_row
    logic [4:0] qn, qp;
    assign qn = win[24*(8*r + 7) + 3 +: 5];
    assign qp = win[24*(8*r + 6) + 3 +: 5];
    always_ff @(posedge clk) begin
      if (adv) begin
        s_q[r]  <= W6'(qn) + W6'(qp);
        ad_q[r] <= (qn >= qp) ? qn - qp : qp - qn;
      end
    end
  end
  always_comb begin
    cl1 = '0;
    ca1 = '0;
    cb1 = '0;
    for (int r = 0; r < 8; r++) begin
      cl1 = cl1 + W11'(win[24*(8*r + 7) +: 8]);
      ca1 = ca1 + W11'(win[24*(8*r + 7) + 8 +: 8]);
      cb1 = cb1 + W11'(win[24*(8*r + 7) + 16 +: 8]);
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      cl1_q <= cl1;
      ca1_q <= ca1;
      cb1_q <= cb1;
    end
  end

  // b2: squares and homogeneity terms; sum of s
  logic [11:0] ss_q [8];
  logic [9:0]  dd_q [8];
  logic [7:0]  hh_q [8];
  logic [7:0]  cs1a_q, cs1b_q;  // sum of s in two halves (rows 0-3, 4-7); added in b3
  logic [10:0] cl2_q, ca2_q, cb2_q;
  always_ff @(posedge clk) begin
    if (adv) begin
      for (int r = 0; r < 8; r++) begin
        ss_q[r] <= SQ[12*s_q[r] +: 12];           // squares from a table (no multiplier)
        dd_q[r] <= SQ[12*ad_q[r] +: 10];
        hh_q[r] <= HLUT[8*ad_q[r] +: 8];
      end
      // two 4-operand sums here, their sum in b3 beside the other column sums: the
      // 8-operand sum in one clock was an ECP5 critical path (s_q -> cs1_q, 7.04 ns, 7
      // levels, xga_cluster seed 3 at c5d45a1; xga seed 2 at e75e234)
      cs1a_q <= 8'(s_q[0]) + 8'(s_q[1]) + 8'(s_q[2]) + 8'(s_q[3]);
      cs1b_q <= 8'(s_q[4]) + 8'(s_q[5]) + 8'(s_q[6]) + 8'(s_q[7]);
      cl2_q <= cl1_q;
      ca2_q <= ca1_q;
      cb2_q <= cb1_q;
    end
  end

  // b3: column sums
  localparam int ColW = 11 + 11 + 11 + 9 + 15 + 13 + 11;   // 81
  logic [ColW-1:0] col_q;
  logic [14:0]     cs2;
  logic [12:0]     cd2;
  logic [10:0]     ch;
  always_comb begin
    cs2 = '0;
    cd2 = '0;
    ch  = '0;
    for (int r = 0; r < 8; r++) begin
      cs2 = cs2 + W15'(ss_q[r]);
      cd2 = cd2 + W13'(dd_q[r]);
      ch  = ch + W11'(hh_q[r]);
    end
  end
  always_ff @(posedge clk) begin
    if (adv) col_q <= {cl2_q, ca2_q, cb2_q, W9'(cs1a_q) + W9'(cs1b_q), cs2, cd2, ch};
  end

  // b4: window sums over the last 8 valid columns (a column enters only with a valid beat)
  logic [ColW-1:0] dl_q [8];
  logic [13:0]     ls_q, as_q, bs_q, hs_q;
  logic [11:0]     s1_q;
  logic [17:0]     s2_q;
  logic [15:0]     d2_q;
  logic [ColW-1:0] old;
  assign old = dl_q[7];
  always_ff @(posedge clk) begin
    if (rst) begin
      for (int k = 0; k < 8; k++) dl_q[k] <= '0;
      ls_q <= '0;
      as_q <= '0;
      bs_q <= '0;
      s1_q <= '0;
      s2_q <= '0;
      d2_q <= '0;
      hs_q <= '0;
    end else if (adv && bv_q[2]) begin
      dl_q[0] <= col_q;
      for (int k = 1; k < 8; k++) dl_q[k] <= dl_q[k-1];
      ls_q <= ls_q + W14'(col_q[80:70]) - W14'(old[80:70]);
      as_q <= as_q + W14'(col_q[69:59]) - W14'(old[69:59]);
      bs_q <= bs_q + W14'(col_q[58:48]) - W14'(old[58:48]);
      s1_q <= s1_q + W12'(col_q[47:39]) - W12'(old[47:39]);
      s2_q <= s2_q + W18'(col_q[38:24]) - W18'(old[38:24]);
      d2_q <= d2_q + W16'(col_q[23:11]) - W16'(old[23:11]);
      hs_q <= hs_q + W14'(col_q[10:0]) - W14'(old[10:0]);
    end
  end

  // b5: S1 = 64 h + l: 64 S2 - l^2, h^2 (squares from the table), h l in two halves of three
  // conditional adds each (no multiplier; six chained adds in one clock: ECP5 80 MHz), D2 << 6
  logic [23:0] s2s_q;
  logic [11:0] hh5_q;
  logic [8:0]  hlo5_q, hhi5_q;
  logic [8:0]  hlo, hhi;
  logic [5:0]  s1h, s1l;
  logic [21:0] d2s_q;
  assign s1h = s1_q[11:6];
  assign s1l = s1_q[5:0];
  always_comb begin
    hlo = (s1l[0] ? W9'(s1h) : 9'd0) + (s1l[1] ? W9'(s1h) << 1 : 9'd0) + (s1l[2] ? W9'(s1h) << 2 : 9'd0);
    hhi = (s1l[3] ? W9'(s1h) : 9'd0) + (s1l[4] ? W9'(s1h) << 1 : 9'd0) + (s1l[5] ? W9'(s1h) << 2 : 9'd0);
  end
  logic [13:0] ls5_q, as5_q, bs5_q, hs5_q;
  logic [11:0] s15_q;
  logic [15:0] d25_q;
  always_ff @(posedge clk) begin
    if (adv) begin
      s2s_q <= {s2_q, 6'd0} - W24'(SQ[12*s1l +: 12]);
      hh5_q <= SQ[12*s1h +: 12];
      hlo5_q <= hlo;
      hhi5_q <= hhi;
      d2s_q <= {d2_q, 6'd0};
      ls5_q <= ls_q;
      as5_q <= as_q;
      bs5_q <= bs_q;
      hs5_q <= hs_q;
      s15_q <= s1_q;
      d25_q <= d2_q;
    end
  end

  // b5b: 64 S2 - l^2 - 4096 h^2, h l = hlo + 8 hhi (one add each)
  logic [23:0] x5b_q;
  logic [11:0] hl5b_q;
  logic [21:0] d2s5b_q;
  logic [13:0] ls5b_q, as5b_q, bs5b_q, hs5b_q;
  logic [11:0] s15b_q;
  logic [15:0] d25b_q;
  always_ff @(posedge clk) begin
    if (adv) begin
      x5b_q   <= s2s_q - {hh5_q, 12'd0};
      hl5b_q  <= W12'(hlo5_q) + (W12'(hhi5_q) << 3);
      d2s5b_q <= d2s_q;
      ls5b_q  <= ls5_q;
      as5b_q  <= as5_q;
      bs5b_q  <= bs5_q;
      hs5b_q  <= hs5_q;
      s15b_q  <= s15_q;
      d25b_q  <= d25_q;
    end
  end

  // ---- cluster shade / prominence (CLUSTER = 1), beside b2 ... b7, same enables:
  // shade = (4096 S3 - 192 S1 S2 + 2 S1^3) >> 7 (modulo 2^34, |value| < 2^33),
  // prom  = (2^18 S4 - 2^14 S1 S3 + 384 S1^2 S2 - 3 S1^4) >> 18 (modulo 2^45, 0 ... < 2^44);
  // each product kept only to the bits its term needs modulo the result's width.
  logic signed [W27-1:0] featc_q [2];
  if (CLUSTER) begin : gen_cluster
    localparam logic [18*64-1:0] CUBE = tarmac_texture_pkg::CUBE;
    localparam logic [24*64-1:0] QUAD = tarmac_texture_pkg::QUAD;
    // b2: s^3, s^4 per row (tables), each straight into a register (with the row-pair add in
    // the same clock, table and adder after the window register were the ECP5 critical path
    // at a0b69a2: 6.83 ns into s4_q)
    logic [17:0] t3_q [8];
    logic [23:0] t4_q [8];
    always_ff @(posedge clk) begin
      if (adv) begin
        for (int r = 0; r < 8; r++) begin
          t3_q[r] <= CUBE[18*s_q[r] +: 18];
          t4_q[r] <= QUAD[24*s_q[r] +: 24];
        end
      end
    end
    // b2b: summed in row pairs (2r, 2r + 1): the column sums of b3 then add four operands,
    // not eight (the eight-operand S3 sum into c3_q was the critical path at 4f50773)
    logic [18:0] s3_q [4];
    logic [24:0] s4_q [4];
    always_ff @(posedge clk) begin
      if (adv) begin
        for (int r = 0; r < 4; r++) begin
          s3_q[r] <= 19'(t3_q[2*r]) + 19'(t3_q[2*r+1]);
          s4_q[r] <= 25'(t4_q[2*r]) + 25'(t4_q[2*r+1]);
        end
      end
    end
    // b3: column sums (one clock after the base pipeline's)
    logic [20:0] c3, c3_q;
    logic [26:0] c4, c4_q;
    always_comb begin
      c3 = '0;
      c4 = '0;
      for (int r = 0; r < 4; r++) begin
        c3 = c3 + 21'(s3_q[r]);
        c4 = c4 + 27'(s4_q[r]);
      end
    end
    always_ff @(posedge clk) begin
      if (adv) begin
        c3_q <= c3;
        c4_q <= c4;
      end
    end
    // b4: window sums S3, S4 (as the others: the column 8 valid columns older subtracted),
    // one clock after S1, S2: a column enters with its valid flag one stage further on
    logic [47:0] dlc_q [8];
    logic [23:0] w3_q;
    logic [29:0] w4_q;
    always_ff @(posedge clk) begin
      if (rst) begin
        for (int k = 0; k < 8; k++) dlc_q[k] <= '0;
        w3_q <= '0;
        w4_q <= '0;
      end else if (adv && bv_q[3]) begin
        dlc_q[0] <= {c3_q, c4_q};
        for (int k = 1; k < 8; k++) dlc_q[k] <= dlc_q[k-1];
        w3_q <= w3_q + 24'(c3_q) - 24'(dlc_q[7][47:27]);
        w4_q <= w4_q + 30'(c4_q) - 30'(dlc_q[7][26:0]);
      end
    end
    // S1, S2 one clock later (s15_q is S1 of the clock before; S2 likewise): the window
    // sums of the same columns as S3, S4
    logic [17:0] s2d_q;
    always_ff @(posedge clk) begin
      if (adv) s2d_q <= s2_q;
    end
    logic [11:0] s1d;
    assign s1d = s15_q;
    // b5: S1^2, S1 S2 (mod 2^28), S1 S3 as two partial products (S3 = 2^18 hi + lo)
    // Each product is one MULT18X18D (at most 18 x 18 bits). S1^2 and S1 S2 use the DSP's
    // own operand registers, loaded from s1_q and s2_q (the D of s15_q and s2d_q: each DSP
    // holds its own copy of S1, S2 of this stage); S1 S2 also its product register (= the
    // p12 register). At 782169e the products between fabric registers were the ECP5 critical
    // paths of xga_cluster (s15_q -> S1^2 -> the S1^2 registers 6.93 ns, 3.07 ns of it inside
    // the MULT18X18D: Yosys never moves a fabric register into the DSP).
    logic [29:0] m13l;
    logic [17:0] m13h;
    assign m13l = 30'(s1d) * 30'(w3_q[17:0]);
    assign m13h = 18'(s1d) * 18'(w3_q[23:18]);
    logic [23:0] p11;
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24), .OREG(1'b0)) u_p11 (
      .clk (clk), .en (adv), .a (s1_q), .b (s1_q), .p (p11)
    );
    logic [27:0] p12_q;
    tarmac_mult_reg #(.A_W(12), .B_W(18), .P_W(28), .OREG(1'b1)) u_p12 (
      .clk (clk), .en (adv), .a (s1_q), .b (s2_q), .p (p12_q)
    );
    logic [29:0] p13l_q;
    logic [12:0] p13h_q;
    logic [23:0] a3_q;
    logic [29:0] a4_q;
    always_ff @(posedge clk) begin
      if (adv) begin
        p13l_q <= m13l;
        p13h_q <= m13h[12:0];
        a3_q   <= w3_q;
        a4_q   <= w4_q;
      end
    end
    // b5b: with S1^2 = 2^12 H + L (H, L 12 bits), the partial products of
    //   S1^3     = 2^12 H S1 + L S1                      (mod 2^33)
    //   S1^2 S2  = 2^12 H S2 + L S2                      (mod 2^38)
    //   S1^4     = 2^24 H^2 + 2^13 H L + L^2             (mod 2^45)
    // and S1 S3 = 2^18 S1 hi + S1 lo (mod 2^31) summed. Each partial product is a MULT18X18D
    // with its operand and product registers (the b5 -> b5b and b5b -> b6 registers): its
    // operand registers are the per-DSP copies of H, L, S1, S2 (at e75e234 one register
    // fanning out to four DSPs was the critical path), and no multiplier delay is left
    // between fabric registers.
    logic [11:0] p11h, p11l;
    assign p11h = p11[23:12];
    assign p11l = p11[11:0];
    logic [23:0] qhh_q, qhl_q, qll_q, qha1_q, qla1_q;
    logic [29:0] qha2_q, qla2_q;
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24)) u_qhh (
      .clk (clk), .en (adv), .a (p11h), .b (p11h), .p (qhh_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24)) u_qhl (
      .clk (clk), .en (adv), .a (p11h), .b (p11l), .p (qhl_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24)) u_qll (
      .clk (clk), .en (adv), .a (p11l), .b (p11l), .p (qll_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24)) u_qha1 (
      .clk (clk), .en (adv), .a (p11h), .b (s1d), .p (qha1_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(12), .P_W(24)) u_qla1 (
      .clk (clk), .en (adv), .a (p11l), .b (s1d), .p (qla1_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(18), .P_W(30)) u_qha2 (
      .clk (clk), .en (adv), .a (p11h), .b (s2d_q), .p (qha2_q)
    );
    tarmac_mult_reg #(.A_W(12), .B_W(18), .P_W(30)) u_qla2 (
      .clk (clk), .en (adv), .a (p11l), .b (s2d_q), .p (qla2_q)
    );
    logic [27:0] p12b_q;
    logic [30:0] p13b_q;
    logic [23:0] a3b_q;
    logic [29:0] a4b_q;
    always_ff @(posedge clk) begin
      if (adv) begin
        p12b_q <= p12_q;
        p13b_q <= {p13h_q, 18'd0} + 31'(p13l_q);
        a3b_q  <= a3_q;
        a4b_q  <= a4_q;
      end
    end
    // b6: the terms in partial sums (constants as shifts):
    //   shade: sha = 4096 S3 - 192 S1 S2, shb = 2 S1^3
    //   prom:  pra = 2^18 S4 - 2^14 S1 S3 - 3 * 2^13 H L, prb = 384 S1^2 S2,
    //          prc = 3 (2^24 H^2 + L^2)
    logic [32:0] p111;
    logic [44:0] hhll;
    assign p111 = {qha1_q[20:0], 12'd0} + 33'(qla1_q);
    assign hhll = {qhh_q[20:0], qll_q};
    logic [33:0] sha_q, shb_q;
    logic [44:0] pra_q, prb_q, prc_q;
    always_ff @(posedge clk) begin
      if (adv) begin
        sha_q <= {a3b_q[21:0], 12'd0} - ({p12b_q, 6'd0} + {p12b_q[26:0], 7'd0});
        shb_q <= {p111, 1'b0};
        pra_q <= ({a4b_q[26:0], 18'd0} - {p13b_q, 14'd0})
               - (45'({qhl_q, 14'd0}) + 45'({qhl_q, 13'd0}));
        prb_q <= ({qha2_q[24:0], 20'd0} + {qha2_q[25:0], 19'd0})
               + (45'({qla2_q, 8'd0}) + 45'({qla2_q, 7'd0}));
        prc_q <= {hhll[43:0], 1'b0} + hhll;
      end
    end
    // b7: the features (floor shifts of the exact values)
    logic [33:0] sh;
    logic [44:0] pr;
    assign sh = sha_q + shb_q;
    assign pr = pra_q + prb_q - prc_q;
    always_ff @(posedge clk) begin
      if (adv) begin
        featc_q[0] <= $signed(sh[33:7]);
        featc_q[1] <= $signed(pr[44:18]);
      end
    end
    logic unused_c;
    assign unused_c = ^{m13h[17:13], qha1_q[23:21], qhh_q[23:21], qha2_q[29:25],
                        a3b_q[23:22], a4b_q[29:27], p12b_q[27], sh[6:0], pr[17:0]};
  end else begin : gen_no_cluster
    assign featc_q[0] = '0;
    assign featc_q[1] = '0;
  end

  // b6: C2; b7: features
  logic [23:0] c2_q;
  logic [21:0] d2s6_q;
  logic [13:0] ls6_q, as6_q, bs6_q, hs6_q;
  logic [11:0] s16_q;
  logic [15:0] d26_q;
  always_ff @(posedge clk) begin
    if (adv) begin
      c2_q   <= x5b_q - {5'd0, hl5b_q, 7'd0};   // 64 S2 - S1^2
      d2s6_q <= d2s5b_q;
      ls6_q  <= ls5b_q;
      as6_q  <= as5b_q;
      bs6_q  <= bs5b_q;
      hs6_q  <= hs5b_q;
      s16_q  <= s15b_q;
      d26_q  <= d25b_q;
    end
  end
  logic signed [W27-1:0] feat_q [8];
  always_ff @(posedge clk) begin
    if (adv) begin
      feat_q[0] <= W27'(ls6_q);
      feat_q[1] <= W27'(as6_q);
      feat_q[2] <= W27'(bs6_q);
      feat_q[3] <= W27'(s16_q);
      feat_q[4] <= W27'(d26_q);
      feat_q[5] <= W27'(hs6_q);
      feat_q[6] <= W27'(c2_q) + W27'(d2s6_q);
      feat_q[7] <= W27'(c2_q) - W27'(d2s6_q);
    end
  end
  // CLUSTER = 1: the base features one clock more, beside the cluster's b7
  logic signed [W27-1:0] featb [8];
  if (CLUSTER) begin : gen_feat_delay
    logic signed [W27-1:0] featd_q [8];
    always_ff @(posedge clk) begin
      if (adv) featd_q <= feat_q;
    end
    assign featb = featd_q;
  end else begin : gen_feat_direct
    assign featb = feat_q;
  end

  // b8: stumps (feature index and fields are constants: one compare and a 2:1 mux each)
  logic signed [15:0] sel_q [N_STUMPS];
  for (genvar m = 0; m < N_STUMPS; m++) begin : gen_stump
    localparam logic [63:0] St = STUMPS[64*m +: 64];
    localparam int K = int'(St[63:60]);
    if (K > 9 || (K > 7 && !CLUSTER)) begin : gen_bad_feature
      $fatal(1, "tarmac_texture: stump %0d reads feature %0d (0 ... 7; 8, 9 need CLUSTER = 1)", m, K);
    end
    logic signed [W27-1:0] fk;
    if (K < 8) begin : gen_base
      assign fk = featb[K];
    end else begin : gen_cl
      assign fk = (K == 8) ? featc_q[0] : featc_q[1];
    end
    logic signed [27:0] thr;
    logic signed [15:0] wle, wgt;
    assign thr = St[59:32];
    assign wle = St[31:16];
    assign wgt = St[15:0];
    always_ff @(posedge clk) begin
      if (adv) sel_q[m] <= ($signed({fk[W27-1], fk}) <= thr) ? wle : wgt;
    end
  end
  // b9: partial sums of 4; b10: sums of 4 partials; then the total (of 2) and the class into
  // the output slice (ECP5 131.5 MHz with 8 weights summed in one clock)
  localparam int NP = N_STUMPS / 4;
  logic signed [17:0] part_q [NP];
  logic signed [17:0] part   [NP];
  always_comb begin
    for (int g = 0; g < NP; g++) begin
      part[g] = '0;
      for (int m = 0; m < 4; m++) part[g] = part[g] + W18'(sel_q[4*g + m]);
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      for (int g = 0; g < NP; g++) part_q[g] <= part[g];
    end
  end
  logic signed [19:0] half_q [2];
  logic signed [19:0] half   [2];
  always_comb begin
    for (int h = 0; h < 2; h++) begin
      half[h] = '0;
      for (int g = 0; g < NP / 2; g++) half[h] = half[h] + W20'(part_q[NP / 2 * h + g]);
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      half_q[0] <= half[0];
      half_q[1] <= half[1];
    end
  end
  logic signed [20:0] total;
  assign total = W21'(half_q[0]) + W21'(half_q[1]);
  logic [7:0] cls;
  assign cls = (bf_q[NB-1][1] && total > 0) ? 8'd1 : 8'd0;

  logic [9:0] out_word;
  tarmac_skid_buffer #(
    .DATA_W (10)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({bf_q[NB-1][3], bf_q[NB-1][2], cls}),
    .s_axis_tvalid (bv_q[NB-1]),
    .s_axis_tready (adv),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata = out_word[7:0];
  assign m_axis_tlast = out_word[8];
  assign m_axis_tuser = out_word[9];

  logic unused;
  assign unused = ^{win_eof, win_w, win_h, win_y, win_cfg, bf_q[NB-1][0], win, featc_q[0], featc_q[1], tsum[0][11:0],
                   tsum[1][11:0], tsum[2][11:0], lsh[15:0], ash[11:0], bsh[11:0]};

endmodule

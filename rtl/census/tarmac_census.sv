// SPDX-License-Identifier: Apache-2.0
// Census-transform stereo disparity, one pixel pair per clock (thesis §2.8, §4.6, §5.6).
//
// Contract: docs/cores/census.md; golden model src/tarmac/models/census.py. In short:
//
// * The two rectified 8-bit streams are joined beat by beat and stored side by side in one
//   tarmac_line_buffer of WIN_H lines (16-bit words), so both windows come from one RAM.
// * Census code of each window (NB = WIN_W*WIN_H-1 bits, bit = neighbour < centre, raster
//   order MSB first). The right image's codes wait in a shift register of D-1 entries, so
//   every clock sees CR(x), CR(x-1) ... CR(x-D+1) and D Hamming costs are computed at once.
// * Winner-take-all tree (ties to the smaller disparity), then a second tree for the
//   uniqueness test (best cost with |d - dL| > 1), and the parabola sub-pixel offset from the
//   winner's neighbours in 1/16 px. Output: disparity x 16 (0 = invalid).
// * Windows are anchored at the newest pixel: output pixel (x, y) belongs to the window
//   centred at (x - WIN_W/2, y - WIN_H/2) (plus one more row and column with MEDIAN), so the
//   core never waits for rows after the frame and keeps one output beat per input beat.
// * The pipeline after the line buffer advances as one block (`adv`): when its last stage
//   is empty or is taken.
// * Per-frame settings (cfg_uniqueness, cfg_subpixel) are captured at the input start of
//   frame and travel with the frame (a small queue across the line buffer, then with every
//   stage). cfg_width/cfg_height check the framing.
// * Malformed input (tlast early or late, missing or early tuser, left/right framing that
//   disagrees, a size out of range) sets a sticky status_err bit and drops input until the
//   next start of frame; nothing hangs.
module tarmac_census #(
  parameter int MAX_W  = 1024,  // largest run-time width, 16 .. 4096
  parameter int MAX_H  = 1024,  // largest run-time height, 1 .. 4096
  parameter int D      = 64,    // disparities searched in parallel, multiple of 8, 16 .. 128
  parameter int WIN_W  = 9,     // census window width: 9 (default), 7 or 5
  parameter int WIN_H  = 7,     // census window height: 7 (default) or 5
  parameter int MEDIAN = 1,     // 1: 3x3 median post-filter
  parameter int AGG    = 0,     // cost aggregation: 0 none, 1 SGM along the left-to-right path
  parameter int LR     = 0      // 1: left-right consistency check (one more row of latency)
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic [$clog2(MAX_W+1)-1:0] cfg_width,
  input  logic [$clog2(MAX_H+1)-1:0] cfg_height,
  input  logic [6:0]                 cfg_uniqueness,  // percent, 0 = off (values > 100 act as 100)
  input  logic                       cfg_subpixel,
  input  logic [5:0]                 cfg_p1,          // SGM penalty of a 1-disparity step (AGG = 1)
  input  logic [5:0]                 cfg_p2,          // SGM penalty of a larger step, >= cfg_p1 (AGG = 1)
  input  logic [1:0]                 cfg_lr_max,      // largest accepted |dL - dR| (LR = 1)

  input  logic [7:0]                 s_axis_l_tdata,
  input  logic                       s_axis_l_tvalid,
  output logic                       s_axis_l_tready,
  input  logic                       s_axis_l_tuser,
  input  logic                       s_axis_l_tlast,

  input  logic [7:0]                 s_axis_r_tdata,
  input  logic                       s_axis_r_tvalid,
  output logic                       s_axis_r_tready,
  input  logic                       s_axis_r_tuser,
  input  logic                       s_axis_r_tlast,

  output logic [15:0]                m_axis_tdata,    // disparity x 16, 0 = invalid
  output logic                       m_axis_tvalid,
  input  logic                       m_axis_tready,
  output logic                       m_axis_tuser,
  output logic                       m_axis_tlast,

  input  logic                       err_clear,
  output logic [3:0]                 status_err       // [0] line length [1] start of frame
                                                      // [2] left/right framing [3] size
);

  // ------------------------------------------------------------------ parameters
  localparam int RX   = WIN_W / 2;
  localparam int NB   = WIN_W * WIN_H - 1;         // census bits
  localparam int CC   = $clog2(NB + 2);            // census cost width: 0 .. NB and a pad above NB
  // Width of the costs the trees compare: census costs, or SGM path costs (<= NB + 63 < 255).
  localparam int CW   = (AGG == 1) ? 8 : CC;
  localparam int DN   = 1 << $clog2(D);            // tree size (D padded to a power of two)
  localparam int DW   = $clog2(DN);                // disparity index bits
  localparam int OW   = 11;                        // 16*(D-1) + 8 < 2048 for D <= 128
  localparam int XW   = $clog2(MAX_W + 1);
  localparam int HW   = $clog2(MAX_H + 1);
  localparam int BORDER = 2 * RX + D - 1;          // first stream column with a valid result
  localparam int XE   = XW + 8;                    // column compares against constants up to 2^XE
  localparam logic [CW-1:0] PAD = '1;              // never wins, never a neighbour

  if (!((WIN_W == 5 && WIN_H == 5) || (WIN_W == 7 && WIN_H == 7) || (WIN_W == 9 && WIN_H == 7)))
  begin : gen_bad_window
    $fatal(1, "tarmac_census: window must be 5x5, 7x7 or 9x7 (got %0dx%0d)", WIN_W, WIN_H);
  end
  if (D < 16 || D > 128 || D % 8 != 0) begin : gen_bad_d
    $fatal(1, "tarmac_census: D must be a multiple of 8 within 16..128 (got %0d)", D);
  end
  if (MAX_W < 16 || MAX_W > 4096) begin : gen_bad_max_w
    $fatal(1, "tarmac_census: MAX_W must be within 16..4096 (got %0d)", MAX_W);
  end
  if (MAX_H < 1 || MAX_H > 4096) begin : gen_bad_max_h
    $fatal(1, "tarmac_census: MAX_H must be within 1..4096 (got %0d)", MAX_H);
  end
  if (AGG != 0 && AGG != 1) begin : gen_bad_agg
    $fatal(1, "tarmac_census: AGG must be 0 or 1 (got %0d)", AGG);
  end
  if (LR != 0 && LR != 1) begin : gen_bad_lr
    $fatal(1, "tarmac_census: LR must be 0 or 1 (got %0d)", LR);
  end
  if (MEDIAN != 0 && MEDIAN != 1) begin : gen_bad_median
    $fatal(1, "tarmac_census: MEDIAN must be 0 or 1 (got %0d)", MEDIAN);
  end

  // ================================================================== input: join + framing
  logic          lb_s_ready;
  logic          both, take, pass, sof;
  logic          sync_q, sync_d;
  logic [XW-1:0] cx_q, cx_d, w_q, w_d, fw;
  logic [HW-1:0] cy_q, cy_d, h_q, h_d, fh;
  logic          exp_last, at_start, size_ok;
  logic [3:0]    err_q, err_set;
  logic [1:0]    lb_long;

  assign both            = s_axis_l_tvalid && s_axis_r_tvalid;
  // An input register slice (in_ready a register) cuts the framing logic from the line buffer.
  logic          in_ready, in_valid;
  logic [17:0]   in_word;
  logic [XW-1:0] wm1_q;  // w_q - 1, registered (the compare below has no subtraction)
  assign take            = both && in_ready;
  assign s_axis_l_tready = s_axis_r_tvalid && in_ready;
  assign s_axis_r_tready = s_axis_l_tvalid && in_ready;
  assign sof             = s_axis_l_tuser;
  assign at_start        = (cx_q == '0) && (cy_q == '0);
  assign size_ok         = (cfg_width != '0) && (cfg_width <= XW'(MAX_W)) &&
                           (cfg_height != '0) && (cfg_height <= HW'(MAX_H));
  // The frame this beat belongs to: a start of frame opens a new one with the cfg values.
  assign fw       = sof ? cfg_width : w_q;
  assign fh       = sof ? cfg_height : h_q;
  assign exp_last = sof ? (cfg_width == XW'(1)) : (cx_q == wm1_q);

  always_comb begin
    sync_d  = sync_q;
    cx_d    = cx_q;
    cy_d    = cy_q;
    w_d     = w_q;
    h_d     = h_q;
    pass    = 1'b0;
    err_set = '0;
    if (sof) begin
      if (sync_q && !at_start) err_set[1] = 1'b1;  // the previous frame was cut short
      if (!size_ok) err_set[3] = 1'b1;
    end else if (sync_q && at_start) begin
      err_set[1] = 1'b1;                            // a beat where a start of frame was due
    end
    if ((sof || (sync_q && !at_start)) &&
        ((s_axis_r_tuser != s_axis_l_tuser) || (s_axis_r_tlast != s_axis_l_tlast))) begin
      err_set[2] = 1'b1;
    end else if ((sof || (sync_q && !at_start)) && (s_axis_l_tlast != exp_last)) begin
      err_set[0] = 1'b1;
    end
    if (err_set != '0) begin
      sync_d = 1'b0;                                // drop until the next start of frame
      cx_d   = '0;
      cy_d   = '0;
    end else if (sof || (sync_q && !at_start)) begin
      pass   = 1'b1;
      sync_d = 1'b1;
      w_d    = fw;
      h_d    = fh;
      if (exp_last) begin
        cx_d = '0;
        cy_d = (sof ? HW'(0) : cy_q) + 1'b1;
        if ((sof ? HW'(0) : cy_q) == fh - 1'b1) cy_d = '0;  // frame complete
      end else begin
        cx_d = (sof ? XW'(0) : cx_q) + 1'b1;
        cy_d = sof ? HW'(0) : cy_q;
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      sync_q <= 1'b0;
      cx_q   <= '0;
      cy_q   <= '0;
      w_q    <= XW'(1);
      wm1_q  <= '0;
      h_q    <= HW'(1);
      err_q  <= '0;
    end else begin
      if (take) begin
        sync_q <= sync_d;
        cx_q   <= cx_d;
        cy_q   <= cy_d;
        w_q    <= w_d;
        wm1_q  <= w_d - 1'b1;
        h_q    <= h_d;
      end
      err_q <= (err_clear ? 4'b0 : err_q) | (take ? err_set : 4'b0) | {|lb_long, 3'b000};
    end
  end
  assign status_err = err_q;

  // ---- per-frame settings queue across the input slice and the line buffer (at most 6
  // starts of frame inside them: 2 in the slice, 4 in the line buffer)
  localparam int QW = 22;  // {lr_max, p2, p1, subpixel, uniqueness}
  logic [7:0][QW-1:0] cfgq_q;
  logic [2:0]    cfgq_wr_q, cfgq_rd_q;
  logic [QW-1:0] cfg_head, cfg_cur_q;
  logic [6:0]    uniq_in;
  logic          lb_m_valid, lb_m_user, lb_m_last;
  logic [WIN_H*16-1:0] lb_m_data;
  logic [WIN_H-1:0]    lb_m_rows;
  logic          adv;

  assign uniq_in  = (cfg_uniqueness > 7'd100) ? 7'd100 : cfg_uniqueness;
  // entry selection by decoded compares (a variable index into the packed array becomes an
  // index-times-width multiplier in Yosys, mapped to a MULT18X18D on ECP5)
  always_comb begin : head
    cfg_head = '0;
    for (int i = 0; i < 8; i++) begin
      if (cfgq_rd_q == 3'(i)) cfg_head = cfgq_q[i];
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      cfgq_wr_q <= '0;
      cfgq_rd_q <= '0;
    end else begin
      if (take && pass && sof) cfgq_wr_q <= cfgq_wr_q + 1'b1;
      if (adv && lb_m_valid && lb_m_user) cfgq_rd_q <= cfgq_rd_q + 1'b1;
    end
  end
  always_ff @(posedge clk) begin
    for (int i = 0; i < 8; i++) begin
      if (take && pass && sof && cfgq_wr_q == 3'(i)) cfgq_q[i] <= {cfg_lr_max, cfg_p2, cfg_p1, cfg_subpixel, uniq_in};
    end
    if (adv && lb_m_valid && lb_m_user) cfg_cur_q <= cfg_head;
  end

  tarmac_skid_buffer #(
    .DATA_W (18)
  ) u_in (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({sof, exp_last, s_axis_r_tdata, s_axis_l_tdata}),
    .s_axis_tvalid (both && pass),
    .s_axis_tready (in_ready),
    .m_axis_tdata  (in_word),
    .m_axis_tvalid (in_valid),
    .m_axis_tready (lb_s_ready)
  );

  tarmac_line_buffer #(
    .DATA_W (16),
    .MAX_W  (MAX_W),
    .LINES  (WIN_H)
  ) u_lines (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  (in_word[15:0]),
    .s_axis_tvalid (in_valid),
    .s_axis_tready (lb_s_ready),
    .s_axis_tuser  (in_word[17]),
    .s_axis_tlast  (in_word[16]),
    .m_axis_tdata  (lb_m_data),
    .m_axis_tvalid (lb_m_valid),
    .m_axis_tready (adv),
    .m_axis_tuser  (lb_m_user),
    .m_axis_tlast  (lb_m_last),
    .m_rows_valid  (lb_m_rows),
    .err_clear     (err_clear),
    .err_long_line (lb_long[0])
  );

  // ================================================================== stage W: windows
  logic [WIN_W-1:0][WIN_H*8-1:0] wl_q;  // column 0 is the newest; slice r is row y - r
  logic [WIN_W-1:0][WIN_H*8-1:0] wr_q;
  logic [XW-1:0]      xnext_q, col;
  logic               w_user_q, w_last_q, w_rows_q;
  logic [XW-1:0]      w_x_q;
  logic [QW-1:0]      w_cfg_q;
  logic [WIN_H*8-1:0] col_l, col_r;

  assign col = lb_m_user ? '0 : xnext_q;
  for (genvar r = 0; r < WIN_H; r++) begin : gen_split
    assign col_l[8*r +: 8] = lb_m_data[16*r +: 8];
    assign col_r[8*r +: 8] = lb_m_data[16*r + 8 +: 8];
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      xnext_q <= '0;
    end else if (adv && lb_m_valid) begin
      xnext_q <= lb_m_last ? '0 : col + 1'b1;
    end
  end
  always_ff @(posedge clk) begin
    if (adv && lb_m_valid) begin
      wl_q     <= {wl_q[WIN_W-2:0], col_l};
      wr_q     <= {wr_q[WIN_W-2:0], col_r};
      w_x_q    <= col;
      w_user_q <= lb_m_user;
      w_last_q <= lb_m_last;
      w_rows_q <= &lb_m_rows;
      w_cfg_q  <= lb_m_user ? cfg_head : cfg_cur_q;
    end
  end

  // ================================================================== stage C: census codes
  logic [NB-1:0] code_l, code_r;
  localparam int CENTRE = NB / 2;  // raster index of the centre pixel

  for (genvar jj = 0; jj < WIN_H; jj++) begin : gen_cj
    for (genvar ii = 0; ii < WIN_W; ii++) begin : gen_ci
      localparam int KK = jj * WIN_W + ii;
      // raster (ii, jj) from the top-left is column WIN_W-1-ii, row WIN_H-1-jj of the window
      if (KK != CENTRE) begin : gen_bit
        localparam int K = (KK < CENTRE) ? KK : KK - 1;
        assign code_l[NB-1-K] = wl_q[WIN_W-1-ii][8*(WIN_H-1-jj) +: 8]
                                < wl_q[RX][8*(WIN_H/2) +: 8];
        assign code_r[NB-1-K] = wr_q[WIN_W-1-ii][8*(WIN_H-1-jj) +: 8]
                                < wr_q[RX][8*(WIN_H/2) +: 8];
      end
    end
  end

  logic [NB-1:0] c_l_q, c_r_q;
  logic          c_valid_q, c_user_q, c_last_q, c_rows_q;
  logic [XW-1:0] c_x_q;
  logic [QW-1:0] c_cfg_q;
  logic [D-2:0][NB-1:0] rsh_q;       // right codes of the previous D-1 beats, newest first

  always_ff @(posedge clk) begin
    if (adv) begin
      c_l_q    <= code_l;
      c_r_q    <= code_r;
      c_x_q    <= w_x_q;
      c_user_q <= w_user_q;
      c_last_q <= w_last_q;
      c_rows_q <= w_rows_q;
      c_cfg_q  <= w_cfg_q;
    end
    if (adv && c_valid_q) begin
      rsh_q <= {rsh_q[D-3:0], c_r_q};
    end
  end

  // ================================================================== stages P1-P3: D Hamming costs
  // popcount(CL ^ CR(x-d)) in three clocks: P1 counts the XOR bits in groups of three (one
  // 6-input function per sum bit), P2 adds the groups in chunks of four (two adder levels),
  // P3 adds the chunks (one level at 5x5, three at 9x7) and applies the border (C = NB
  // where the right code does not exist).
  localparam int NG  = (NB + 2) / 3;          // groups of three bits (2-bit counts)
  localparam int NCH = (NG + 3) / 4;          // chunks of four groups (sums <= 12, 4 bits)

  function automatic logic [2*NG-1:0] group_counts(input logic [NB-1:0] v);
    logic [3*NG-1:0] x;
    x = (3 * NG)'(v);
    for (int g = 0; g < NG; g++) begin
      // full adder of bits 3g .. 3g+2: {carry, sum}
      group_counts[2*g]   = x[3*g] ^ x[3*g+1] ^ x[3*g+2];
      group_counts[2*g+1] = (x[3*g] & x[3*g+1]) | (x[3*g] & x[3*g+2]) | (x[3*g+1] & x[3*g+2]);
    end
  endfunction

  function automatic logic [4*NCH-1:0] chunk_sums(input logic [2*NG-1:0] gc);
    logic [3:0] s [4];
    for (int c = 0; c < NCH; c++) begin
      for (int k = 0; k < 4; k++) s[k] = (4 * c + k < NG) ? 4'(gc[2*(4*c+k) +: 2]) : 4'd0;
      chunk_sums[4*c +: 4] = (s[0] + s[1]) + (s[2] + s[3]);
    end
  endfunction

  function automatic logic [CC-1:0] chunk_total(input logic [4*NCH-1:0] cs);
    // balanced sum of the NCH chunk sums (NCH <= 8)
    logic [CC-1:0] t [8];
    for (int i = 0; i < 8; i++) t[i] = (i < NCH) ? CC'(cs[4*i +: 4]) : '0;
    for (int n = 4; n >= 1; n = n / 2) begin
      for (int i = 0; i < n; i++) t[i] = t[2*i] + t[2*i+1];
    end
    chunk_total = t[0];
  endfunction

  logic [D-1:0][2*NG-1:0]  p1_g_q;
  logic [D-1:0]            p1_xv_q, p2_xv_q;
  logic [D-1:0][4*NCH-1:0] p2_s_q;
  logic [1:0]              p1_user_q, p1_last_q, p1_ok_q, p1_fresh_q;  // [0] P1, [1] P2
  logic [1:0][QW-1:0]      p1_cfg_q;

  always_ff @(posedge clk) begin
    if (adv) begin
      for (int d = 0; d < D; d++) begin
        p1_g_q[d]  <= group_counts(c_l_q ^ ((d == 0) ? c_r_q : rsh_q[(d == 0) ? 0 : d - 1]));
        p1_xv_q[d] <= XE'(c_x_q) >= XE'(WIN_W - 1 + d);
        p2_s_q[d]  <= chunk_sums(p1_g_q[d]);
      end
      p2_xv_q       <= p1_xv_q;
      p1_user_q     <= {p1_user_q[0], c_user_q};
      p1_last_q     <= {p1_last_q[0], c_last_q};
      p1_ok_q       <= {p1_ok_q[0], c_rows_q && (XE'(c_x_q) >= XE'(BORDER))};
      p1_fresh_q    <= {p1_fresh_q[0], c_x_q == XW'(WIN_W - 1)};
      p1_cfg_q      <= {p1_cfg_q[0], c_cfg_q};
    end
  end

  logic [DN*CW-1:0] cost_d, p_cost_q;
  logic             p_valid_q, p_user_q, p_last_q, p_ok_q, p_fresh_q;
  logic [D-1:0]     p_xv_q;             // the right code of each cost exists (LR check)
  logic [QW-1:0]    p_cfg_q;

  for (genvar d = 0; d < DN; d++) begin : gen_cost
    if (d >= D) begin : gen_pad
      assign cost_d[CW*d +: CW] = PAD;
    end else begin : gen_dk
      assign cost_d[CW*d +: CW] = p2_xv_q[d] ? CW'(chunk_total(p2_s_q[d])) : CW'(NB);
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      p_cost_q  <= cost_d;
      p_xv_q    <= p2_xv_q;
      p_user_q  <= p1_user_q[1];
      p_last_q  <= p1_last_q[1];
      p_ok_q    <= p1_ok_q[1];
      p_fresh_q <= p1_fresh_q[1];
      p_cfg_q   <= p1_cfg_q[1];
    end
  end

  // ================================================================== stage G: SGM path (AGG = 1)
  logic [DN*CW-1:0] a_cost;                // the costs the trees see
  logic             a_user, a_last, a_ok, a_valid;
  logic [D-1:0]     a_xv;
  logic [QW-1:0]    a_cfg;

  if (AGG == 1) begin : gen_sgm
    // L(x, d) = C(x, d) + min(L(x-1, d), L(x-1, d+-1) + P1, m + P2) - m, m = min_k L(x-1, k),
    // afresh (L = C) at the first column with a census code. L_q holds the path costs of the
    // previous valid pixel: the recurrence closes in one clock (the core's longest path).
    logic [DN*CW-1:0] l_q, l_d;
    logic             g_user_q, g_last_q, g_ok_q;
    logic [QW-1:0]    g_cfg_q;
    logic [D-1:0]     g_xv_q;
    logic [CW-1:0]    m, p1, p2;
    logic             fresh;

    function automatic logic [CW-1:0] vmin(input logic [DN*CW-1:0] v);
      // balanced min over the D real entries
      logic [CW-1:0] t [DN];
      for (int i = 0; i < DN; i++) t[i] = (i < D) ? v[CW*i +: CW] : '1;
      for (int n = DN / 2; n >= 1; n = n / 2) begin
        for (int i = 0; i < n; i++) t[i] = (t[2*i+1] < t[2*i]) ? t[2*i+1] : t[2*i];
      end
      vmin = t[0];
    endfunction

    assign m     = vmin(l_q);
    assign p1    = CW'(p_cfg_q[13:8]);
    assign p2    = CW'(p_cfg_q[19:14]);
    assign fresh = p_fresh_q;

    // Written so that little follows m inside the loop: with A = min(L(d), L(d+-1) + P1)
    // (independent of m), L = C + min(A - m, P2), i.e. C + A - m when A + 2^(CW+1) - P2 <
    // m + 2^(CW+1), else C + P2 -- one subtraction and one compare side by side after the
    // min tree, instead of an add, three compares and two adds in a row.
    always_comb begin : path
      logic [CW:0]   a, cand;
      logic [CW+1:0] ca, lhs, rhs, x, y;
      a    = '0;
      cand = '0;
      ca   = '0;
      lhs  = '0;
      rhs  = '0;
      x    = '0;
      y    = '0;
      for (int d = 0; d < DN; d++) begin
        if (d >= D) begin
          l_d[CW*d +: CW] = PAD;
        end else if (fresh) begin
          l_d[CW*d +: CW] = p_cost_q[CW*d +: CW];
        end else begin
          a = {1'b0, l_q[CW*d +: CW]};
          if (d > 0) begin
            cand = {1'b0, l_q[CW*(d-1) +: CW]} + {1'b0, p1};
            if (cand < a) a = cand;
          end
          if (d < D - 1) begin
            cand = {1'b0, l_q[CW*(d+1) +: CW]} + {1'b0, p1};
            if (cand < a) a = cand;
          end
          ca  = {2'b00, p_cost_q[CW*d +: CW]} + {1'b0, a};
          lhs = {1'b0, a} + {2'b10, {CW{1'b0}}} - {2'b00, p2};
          rhs = {2'b10, m};
          x   = ca - {2'b00, m};
          y   = {2'b00, p_cost_q[CW*d +: CW]} + {2'b00, p2};
          l_d[CW*d +: CW] = CW'((lhs < rhs) ? x : y);
        end
      end
    end

    always_ff @(posedge clk) begin
      if (adv && p_valid_q) l_q <= l_d;
      if (adv) begin
        g_user_q <= p_user_q;
        g_last_q <= p_last_q;
        g_ok_q   <= p_ok_q;
        g_cfg_q  <= p_cfg_q;
        g_xv_q   <= p_xv_q;
      end
    end
    assign a_cost = l_q;
    assign {a_user, a_last, a_ok, a_cfg, a_xv} = {g_user_q, g_last_q, g_ok_q, g_cfg_q, g_xv_q};
  end else begin : gen_no_agg
    assign a_cost = p_cost_q;
    assign {a_user, a_last, a_ok, a_cfg, a_xv} = {p_user_q, p_last_q, p_ok_q, p_cfg_q, p_xv_q};
  end

  // ================================================================== stage R: right winners (LR = 1)
  // The right image's winner dR(xr) = argmin_d S(xr + d, d) collects its costs along a
  // diagonal: S(xr + d, d) arrives d beats after xr. A systolic chain of D running minima
  // r[k] (the one for the right pixel k beats back) takes one cost each per beat, r[k] =
  // min(r[k-1], S(x, k)) with ties to the smaller d, so r[D-1] is final: the winner of the
  // right pixel D-1 beats back. A cost whose right code does not exist (the row's first
  // columns) is not taken, so the end of a row's chain (its last D-1 right pixels, whose
  // diagonals the row cuts short, as in the model) runs on through the next row's first
  // beats: r[D-1] is the winner of the beat D-1 beats back, always.
  logic [DW-1:0] r_win;                   // dR of the pixel D-1 valid beats back
  if (LR == 1) begin : gen_right
    // flat vectors, entry k at [W*k +: W] (Yosys cannot size a packed 2-D array assigned by
    // entry inside a generate block)
    logic [D*CW-1:0] rc_q, rc_d;
    logic [D*DW-1:0] ri_q, ri_d;
    always_comb begin : chain
      rc_d = '0;
      ri_d = '0;
      rc_d[0 +: CW] = a_cost[0 +: CW];
      for (int d = 1; d < D; d++) begin
        if (a_xv[d] && (a_cost[CW*d +: CW] < rc_q[CW*(d-1) +: CW])) begin
          rc_d[CW*d +: CW] = a_cost[CW*d +: CW];
          ri_d[DW*d +: DW] = DW'(d);
        end else begin
          rc_d[CW*d +: CW] = rc_q[CW*(d-1) +: CW];
          ri_d[DW*d +: DW] = ri_q[DW*(d-1) +: DW];
        end
      end
    end
    always_ff @(posedge clk) begin
      if (adv && a_valid) begin
        rc_q <= rc_d;
        ri_q <= ri_d;
      end
    end
    assign r_win = ri_d[DW*(D-1) +: DW];
  end else begin : gen_no_right
    assign r_win = '0;
  end

  // ================================================================== stage T: winner-take-all
  // Every candidate carries its neighbours' costs (its own at d = 0 and d = D-1, where the
  // sub-pixel step is off), so the winner's come out of the tree with it: no D-way
  // multiplexer after the tree.
  localparam int LV  = $clog2(DN);              // tree levels = clocks per tree
  localparam int S1W = DN * CW + DW + 3 + QW;
  logic [DN*2*CW-1:0] a_pay;
  logic [CW-1:0]      t_best;
  logic [DW-1:0]      t_idx;
  logic [2*CW-1:0]    t_pay;
  logic [S1W-1:0]     t_side;
  logic [DN*CW-1:0]   t_cost;
  logic [DW-1:0]      t_rwin;
  logic               t_user, t_last, t_ok;
  logic [QW-1:0]      t_cfg;

  for (genvar d = 0; d < DN; d++) begin : gen_pay
    if (d >= D) begin : gen_pad
      assign a_pay[2*CW*d +: 2*CW] = {PAD, PAD};
    end else if (d == 0 || d == D - 1) begin : gen_edge
      assign a_pay[2*CW*d +: 2*CW] = {2{a_cost[CW*d +: CW]}};
    end else begin : gen_inner
      // {cost(d + 1), cost(d - 1)}
      assign a_pay[2*CW*d +: 2*CW] = {a_cost[CW*(d+1) +: CW], a_cost[CW*(d-1) +: CW]};
    end
  end

  tarmac_census_tree #(
    .N      (DN),
    .COST_W (CW),
    .PAY_W  (2 * CW),
    .SIDE_W (S1W)
  ) u_wta (
    .clk       (clk),
    .en        (adv),
    .costs     (a_cost),
    .pay       (a_pay),
    .side      ({a_cost, r_win, a_user, a_last, a_ok, a_cfg}),
    .best_cost (t_best),
    .best_idx  (t_idx),
    .best_pay  (t_pay),
    .side_out  (t_side)
  );
  assign {t_cost, t_rwin, t_user, t_last, t_ok, t_cfg} = t_side;

  // ================================================================== stage M: mask
  // Candidates of the uniqueness test: |d - dL| > 1, decoded from dL directly (d is a
  // constant per entry: three 6-input compares and an AND per cost bit).
  logic [DN*CW-1:0] masked;
  for (genvar d = 0; d < DN; d++) begin : gen_mask
    logic near;
    assign near = (t_idx == DW'(d)) || ((d > 0) && (t_idx == DW'(d - 1))) ||
                  ((d < DN - 1) && (t_idx == DW'(d + 1)));
    assign masked[CW*d +: CW] = near ? PAD : t_cost[CW*d +: CW];
  end

  logic [DN*CW-1:0] m_masked_q;
  logic [CW-1:0]    m_best_q, m_nbm_q, m_nbp_q;
  logic [DW-1:0]    m_idx_q, m_rwin_q;
  logic             m_user_q, m_last_q, m_ok_q;
  logic [QW-1:0]    m_cfg_q;

  always_ff @(posedge clk) begin
    if (adv) begin
      m_masked_q <= masked;
      m_best_q   <= t_best;
      m_idx_q    <= t_idx;
      m_rwin_q   <= t_rwin;
      {m_nbp_q, m_nbm_q} <= t_pay;
      m_user_q   <= t_user;
      m_last_q   <= t_last;
      m_ok_q     <= t_ok;
      m_cfg_q    <= t_cfg;
    end
  end

  // ================================================================== stage U: uniqueness tree
  localparam int S2W = DW + DW + 2 + 3 + 8;
  logic [CW-1:0]  u_c2;
  logic [DW-1:0]  u_idx_unused;
  logic           u_pay_unused;
  logic [S2W-1:0] u_side;
  logic [DW-1:0]  u_dl, u_rwin;
  logic [1:0]     u_lr;
  logic           u_user, u_last, u_ok, u_sp;
  logic [6:0]     u_pct;

  tarmac_census_tree #(
    .N      (DN),
    .COST_W (CW),
    .PAY_W  (1),
    .SIDE_W (S2W)
  ) u_second (
    .clk       (clk),
    .en        (adv),
    .costs     (m_masked_q),
    .pay       ('0),
    .side      ({m_idx_q, m_rwin_q, m_cfg_q[21:20], m_user_q, m_last_q, m_ok_q, m_cfg_q[7:0]}),
    .best_cost (u_c2),
    .best_idx  (u_idx_unused),
    .best_pay  (u_pay_unused),
    .side_out  (u_side)
  );
  assign {u_dl, u_rwin, u_lr, u_user, u_last, u_ok, u_sp, u_pct} = u_side;

  // ---- beside the second tree (LV clocks, LV >= 4): the sub-pixel offset and (100+U)*C(dL)
  // Sub-pixel: q = (16|m - p| + den) div (2 den), den = m + p - 2 C(dL) >= |m - p|, so
  // q = #{k = 1 .. 8 : (2k - 1) den <= 16 |m - p|} (0 when den = 0): eight compares
  // against constant multiples of den instead of a four-step division.
  // Uniqueness product: (100 + U) * C(dL) as shifted partial products added in three clocks
  // (no multiplier block, no long carry path).
  localparam int DNW = CW + 2;            // den <= 2 * (2^CW - 1)
  localparam int MW  = DNW + 4;           // 15 * den, 16 * |m - p|
  localparam int RW  = CW + 8;            // (100 + U) * C(dL) < 200 * 2^CW
  logic [DNW-1:0]      s0_den_q;
  logic [CW-1:0]       s0_num_q;
  logic                s0_pos_q;
  logic [3:0][RW-1:0]  s0_pp_q;
  logic [7:0][MW-1:0]  s1_mul_q;
  logic [MW-1:0]       s1_num16_q;
  logic                s1_pos_q, s1_dz_q;
  logic [1:0][RW-1:0]  s1_pp_q;
  logic [3:0]          s2_q_q;
  logic                s2_pos_q;
  logic [RW-1:0]       s2_rhs_q;

  logic [7:0]          fac;                // 100 + U, at most 200
  logic [7:0][RW-1:0]  rows;
  assign fac = 8'd100 + {1'b0, m_cfg_q[6:0]};
  for (genvar j = 0; j < 8; j++) begin : gen_rows
    assign rows[j] = fac[j] ? (RW'(m_best_q) << j) : '0;
  end

  logic [MW-1:0] dn;
  logic [3:0]    q_count;
  assign dn = MW'(s0_den_q);
  always_comb begin : count
    // the compares are monotone in k (the multiples grow): the last one that holds is q
    q_count = '0;
    for (int k = 0; k < 8; k++) begin
      if (s1_num16_q >= s1_mul_q[k]) q_count = 4'(k + 1);
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      // stage 0: den, |m - p|, sign; partial products in pairs
      s0_den_q <= {2'b00, m_nbm_q} + {2'b00, m_nbp_q} - {1'b0, m_best_q, 1'b0};
      s0_pos_q <= m_nbm_q > m_nbp_q;
      s0_num_q <= (m_nbm_q > m_nbp_q) ? m_nbm_q - m_nbp_q : m_nbp_q - m_nbm_q;
      for (int i = 0; i < 4; i++) s0_pp_q[i] <= rows[2*i] + rows[2*i+1];
      // stage 1: (2k - 1) * den for k = 1 .. 8, 16 |m - p|
      s1_mul_q[0] <= dn;
      s1_mul_q[1] <= (dn << 1) + dn;
      s1_mul_q[2] <= (dn << 2) + dn;
      s1_mul_q[3] <= (dn << 3) - dn;
      s1_mul_q[4] <= (dn << 3) + dn;
      s1_mul_q[5] <= (dn << 3) + ((dn << 1) + dn);
      s1_mul_q[6] <= (dn << 3) + ((dn << 2) + dn);
      s1_mul_q[7] <= (dn << 4) - dn;
      s1_num16_q  <= MW'(s0_num_q) << 4;
      s1_pos_q    <= s0_pos_q;
      s1_dz_q     <= s0_den_q == '0;
      s1_pp_q[0]  <= s0_pp_q[0] + s0_pp_q[1];
      s1_pp_q[1]  <= s0_pp_q[2] + s0_pp_q[3];
      // stage 2: the count, the product
      s2_q_q   <= s1_dz_q ? 4'd0 : q_count;
      s2_pos_q <= s1_pos_q;
      s2_rhs_q <= s1_pp_q[0] + s1_pp_q[1];
    end
  end

  // the offset and the product wait for the tree (LV - 3 more clocks)
  for (genvar k = 0; k <= LV - 3; k++) begin : gen_sdelay
    logic [RW+4:0] q;
    if (k == 0) begin : gen_src
      assign q = {s2_pos_q, s2_q_q, s2_rhs_q};
    end else begin : gen_reg
      always_ff @(posedge clk) begin
        if (adv) q <= gen_sdelay[k-1].q;
      end
    end
  end
  logic          u_pos;
  logic [3:0]    u_q;
  logic [RW-1:0] u_rhs;
  assign {u_pos, u_q, u_rhs} = gen_sdelay[LV-3].q;

  // ================================================================== stages F1, F2: decision
  // F1: 100 * C2 (shifts and adds), the output value 16 dL +- q; F2: the uniqueness compare.
  logic [RW-1:0] f1_lhs_q, f1_rhs_q;
  logic [OW-1:0] f1_val_q;
  logic          f1_ok_q, f1_uoff_q, f1_user_q, f1_last_q;
  logic [DW-1:0] f1_dl_q, f1_rwin_q;
  logic [1:0]    f1_lr_q;
  logic [OW-1:0] val;

  always_comb begin : value
    val = OW'(u_dl) << 4;
    if (u_sp) begin
      val = u_pos ? val + OW'(u_q) : val - OW'(u_q);
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      f1_lhs_q  <= (RW'(u_c2) << 6) + ((RW'(u_c2) << 5) + (RW'(u_c2) << 2));
      f1_rhs_q  <= u_rhs;
      f1_val_q  <= (val == '0) ? OW'(1) : val;
      f1_ok_q   <= u_ok;
      f1_uoff_q <= u_pct == '0;
      f1_user_q <= u_user;
      f1_last_q <= u_last;
      f1_dl_q   <= u_dl;
      f1_rwin_q <= u_rwin;
      f1_lr_q   <= u_lr;
    end
  end

  logic          f_valid_q, f_user_q, f_last_q;
  logic [OW-1:0] f_data_q;
  logic [DW-1:0] f_dl_q, f_rwin_q;
  logic [1:0]    f_lr_q;
  logic          seg_ready;

  always_ff @(posedge clk) begin
    if (adv) begin
      f_data_q <= (f1_ok_q && (f1_uoff_q || f1_lhs_q > f1_rhs_q)) ? f1_val_q : '0;
      f_user_q <= f1_user_q;
      f_last_q <= f1_last_q;
      f_dl_q   <= f1_dl_q;
      f_rwin_q <= f1_rwin_q;
      f_lr_q   <= f1_lr_q;
    end
  end

  // ---- valid bits of the whole block: W, C, P1, P2, P (G), tree 1, M, tree 2, F1, F (L1,
  // L2, L3) (v_q[0]: stage W)
  localparam int DF    = 5 + AGG + LV + 1 + LV + 2;   // stage F is v_q[DF-1]
  localparam int DEPTH = DF + 3 * LR;
  logic [DEPTH-1:0] v_q;
  logic [OW-1:0]    e_data;                            // what leaves the block
  logic             e_valid, e_user, e_last;

  always_ff @(posedge clk) begin
    if (rst) begin
      v_q <= '0;
    end else if (adv) begin
      v_q <= {v_q[DEPTH-2:0], lb_m_valid};
    end
  end
  assign c_valid_q = v_q[1];
  assign p_valid_q = v_q[4];
  assign a_valid   = v_q[4 + AGG];
  assign f_valid_q = v_q[DF-1];
  assign e_valid   = v_q[DEPTH-1];
  assign adv       = !e_valid || seg_ready;

  // ================================================================== stages L1-L3: left-right check
  // The check of the left pixel of beat n needs the right winners of its D candidates,
  // dR(x - dL) for dL = 0 .. D-1, the last of which is final D-1 beats later: each left
  // decision waits in a D-deep shift register (LD) next to the right winners of the same
  // beats (Q, newest first), so when it leaves, Q[dL] is dR(x - dL). The checked value is
  // written into a row memory at its column and read back one row later at the same column:
  // the output is the map one row later (the model's shift_y is one more). Nothing in the
  // memory is read before it is written: a column that can hold a valid disparity (x >=
  // BORDER, so w > D + 2) is written D-1 beats after its own beat and read w beats after.
  if (LR == 1) begin : gen_lr
    localparam int LDW = OW + DW;
    // flat vectors as in the chain above, newest first
    logic [D*LDW-1:0] ld_q;                // {value, dL}
    logic [2*D-1:0]   lf_q;                // their {tuser, tlast}
    logic [D*DW-1:0]  q_q;                 // right winners
    logic [LDW-1:0]   ld_out;              // the decision leaving LD
    logic [1:0]       lf_out;
    logic [XW-1:0] rcol_q, rcol, wcol_q, wcol;
    logic          row1_q, row1;
    logic [OW-1:0] rd_data, wr_data;
    logic          l1_keep_q, l1_user_q, l1_last_q;
    logic [1:0]    l1_lr_q;
    logic [DW-1:0] l2_sel_q, l2_dl_q, sel, diff;
    logic [OW-1:0] l2_val_q, l2_rd_q;
    logic [XW-1:0] l2_wa_q;
    logic          l2_we_q, l2_user_q, l2_last_q;
    logic [1:0]    l2_lr_q;
    logic [OW-1:0] l3_data_q;
    logic          l3_user_q, l3_last_q;

    // the position of the beat at stage F (the read side) and of the decision leaving LD
    assign rcol = f_user_q ? '0 : rcol_q;
    assign row1 = f_user_q ? 1'b0 : row1_q;      // row >= 1
    assign ld_out = ld_q[LDW*(D-1) +: LDW];
    assign lf_out = lf_q[2*(D-1) +: 2];
    assign wcol   = lf_out[1] ? '0 : wcol_q;

    always_comb begin : pick
      // Q[dL] by decoded compares (no index multiplier, see the settings queue)
      sel = '0;
      for (int k = 0; k < D; k++) begin
        if (ld_out[DW-1:0] == DW'(k)) sel = q_q[DW*k +: DW];
      end
    end
    assign diff    = (l2_sel_q >= l2_dl_q) ? l2_sel_q - l2_dl_q : l2_dl_q - l2_sel_q;
    assign wr_data = (diff <= DW'(l2_lr_q)) ? l2_val_q : '0;

    always_ff @(posedge clk) begin
      if (rst) begin
        rcol_q <= '0;
        row1_q <= 1'b0;
        wcol_q <= '0;
        lf_q   <= {D{2'b10}};  // tuser: what leaves LD before the first frame goes to column 0
      end else if (adv) begin
        if (f_valid_q) begin
          rcol_q <= f_last_q ? '0 : rcol + 1'b1;
          row1_q <= f_last_q ? 1'b1 : row1;
          lf_q   <= {lf_q[2*D-3:0], f_user_q, f_last_q};
        end
        if (v_q[DF]) wcol_q <= lf_out[0] ? '0 : wcol + 1'b1;
      end
    end

    always_ff @(posedge clk) begin
      if (adv && f_valid_q) begin
        ld_q <= {ld_q[(D-1)*LDW-1:0], f_data_q, f_dl_q};
        q_q  <= {q_q[(D-1)*DW-1:0], f_rwin_q};
      end
      if (adv) begin
        // L1: the read of the row memory is under way
        l1_keep_q <= row1 && (XE'(rcol) >= XE'(BORDER));
        l1_user_q <= f_user_q;
        l1_last_q <= f_last_q;
        l1_lr_q   <= f_lr_q;
        // L2: the decision leaving LD and its right winner; the value read one row back
        l2_sel_q  <= sel;
        l2_dl_q   <= ld_out[DW-1:0];
        l2_val_q  <= ld_out[DW +: OW];
        l2_wa_q   <= wcol;
        l2_we_q   <= v_q[DF];
        l2_rd_q   <= l1_keep_q ? rd_data : '0;
        l2_user_q <= l1_user_q;
        l2_last_q <= l1_last_q;
        l2_lr_q   <= l1_lr_q;
        // L3
        l3_data_q <= l2_rd_q;
        l3_user_q <= l2_user_q;
        l3_last_q <= l2_last_q;
      end
    end

    tarmac_sdp_ram #(
      .DATA_W   (OW),
      .DEPTH    (MAX_W),
      .ADDR_W   (XW),
      .RW_CHECK (1'b0)   // a colliding read is of a column that cannot be valid (see above)
    ) u_row (
      .clk     (clk),
      .wr_en   (adv && l2_we_q),
      .wr_addr (l2_wa_q),
      .wr_data (wr_data),
      .rd_en   (adv),
      .rd_addr (rcol),
      .rd_data (rd_data)
    );
    assign {e_data, e_user, e_last} = {l3_data_q, l3_user_q, l3_last_q};
  end else begin : gen_no_lr
    assign {e_data, e_user, e_last} = {f_data_q, f_user_q, f_last_q};
    logic unused_lr;
    assign unused_lr = ^{f_dl_q, f_rwin_q, f_lr_q, a_xv, a_valid, f_valid_q};
  end

  // ================================================================== output
  logic [OW-1:0] o_data;
  logic          o_valid, o_user, o_last;

  if (MEDIAN == 1) begin : gen_median
    tarmac_census_median #(
      .DATA_W (OW),
      .MAX_W  (MAX_W)
    ) u_median (
      .clk           (clk),
      .rst           (rst),
      .s_axis_tdata  (e_data),
      .s_axis_tvalid (e_valid),
      .s_axis_tready (seg_ready),
      .s_axis_tuser  (e_user),
      .s_axis_tlast  (e_last),
      .m_axis_tdata  (o_data),
      .m_axis_tvalid (o_valid),
      .m_axis_tready (m_axis_tready),
      .m_axis_tuser  (o_user),
      .m_axis_tlast  (o_last),
      .err_clear     (err_clear),
      .err_long_line (lb_long[1])
    );
  end else begin : gen_direct
    logic [OW+1:0] skid_out;
    tarmac_skid_buffer #(
      .DATA_W (OW + 2)
    ) u_out (
      .clk           (clk),
      .rst           (rst),
      .s_axis_tdata  ({e_user, e_last, e_data}),
      .s_axis_tvalid (e_valid),
      .s_axis_tready (seg_ready),
      .m_axis_tdata  (skid_out),
      .m_axis_tvalid (o_valid),
      .m_axis_tready (m_axis_tready)
    );
    assign {o_user, o_last, o_data} = skid_out;
    assign lb_long[1] = 1'b0;
  end

  assign m_axis_tdata  = {{(16 - OW){1'b0}}, o_data};
  assign m_axis_tvalid = o_valid;
  assign m_axis_tuser  = o_user;
  assign m_axis_tlast  = o_last;

  // The second tree's index is not needed (only its cost); without AGG the path's inputs
  // (stage P's valid bit and column, the penalties) are not either.
  logic unused;
  assign unused = ^{u_idx_unused, u_pay_unused, m_cfg_q[QW-3:8], p_valid_q, p_fresh_q, a_xv[0]};

endmodule

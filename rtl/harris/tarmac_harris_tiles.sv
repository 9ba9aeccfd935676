// SPDX-License-Identifier: Apache-2.0
// Harris sort unit (thesis §4.7.3, Algorithm 1): best response per power-of-two tile, results
// in two banks used ping-pong.
//
// Per valid centre (cx, cy): the best point of the current row segment of its tile (the
// pixels of one row inside one tile) is kept in a register: the segment's first pixel loads
// it, a later one replaces it only with a strictly greater response. At the segment's end
// the segment best is merged (over two clocks: the tie compare and the threshold compares of
// both candidates, each from registers into a flag, then the select; with the compares and
// the select in one clock ECP5 reached 100.8 / 140.3 MHz) with the tile's running best of the
// rows above (one register per tile column),
// the earlier point winning a tie: together that is Algorithm 1 in raster order. The tile's
// first row starts a fresh running best (its first pixel initialises the point). On the
// tile's last row the merged point is written into the write bank at tile index
// ty * TILES_X + tx with its valid bit (response above INT32_MIN, and >= the frame's
// threshold); at the frame's last pixel the frame is complete (m_eof). The banks themselves,
// shared with tarmac_harris_tiles_k: tarmac_harris_banks.
module tarmac_harris_tiles #(
  parameter int XW        = 11,  // coordinate bits
  parameter int YW        = 10,
  parameter int TILE_LOG2 = 7,   // tile side 2^TILE_LOG2
  parameter int TILES_X   = 8,   // tile columns of the index (MAX_W)
  parameter int TILES_Y   = 6,
  localparam int NT  = TILES_X * TILES_Y,
  localparam int TAW = (NT > 1) ? $clog2(NT) : 1,
  localparam int EW  = 1 + 32 + XW + YW,            // bank entry: valid, R, x, y
  localparam int TXW = (TILES_X > 1) ? $clog2(TILES_X) : 1,
  localparam int TYW = (TILES_Y > 1) ? $clog2(TILES_Y) : 1,
  localparam int CANDW = 32 + 6 + XW + YW + 32 + XW + YW,
  localparam int WDW   = 1 * EW
) (
  input  logic                 clk,
  input  logic                 rst,
  input  logic                 s_valid,      // one beat (centre or not) this clock
  input  logic [CANDW-1:0]     s_cand,
  input  logic signed [31:0]   s_next_r,     // the response s_cand carries next clock (s_cand
                                             // must be a register loaded every clock)
  output logic                 m_wr_en,      // the bank write of a tile (its last row)
  output logic [TAW-1:0]       m_wr_tile,
  output logic [WDW-1:0]       m_wr_data,    // K entries {valid, R, x, y}, best first
  output logic                 m_eof,        // the frame's last write is done
  output logic [XW-1:0]        m_ntx,        // with m_eof: the frame's tile grid
  output logic [YW-1:0]        m_nty,
  output logic                 m_new_best    // a clock after s_valid: that centre became its
                                             // tile's running best (Algorithm 1 so far)
);

  if (TILE_LOG2 < 2 || TILE_LOG2 >= XW || TILE_LOG2 >= YW) begin : gen_bad_tile
    $fatal(1, "tarmac_harris_tiles: TILE_LOG2 must be 2 ... %0d (got %0d)", XW - 1, TILE_LOG2);
  end

  // Size casts go through named widths: Yosys 0.70 reads 11'(x) as a malformed literal.
  localparam int W32 = 32;

  // the candidate (tarmac_harris packs it): response (INT32_MIN: border / no candidate),
  // placement (tarmac_harris_place), frame end, the frame's threshold and tile grid
  logic signed [31:0] s_r, s_thr;
  logic               s_c_ok, s_seg_start, s_seg_end, s_row0, s_row_end, s_eof;
  logic [XW-1:0]      s_cx, s_ntx;
  logic [YW-1:0]      s_cy, s_nty;
  assign {s_r, s_c_ok, s_cx, s_cy, s_seg_start, s_seg_end, s_row0, s_row_end, s_eof, s_thr,
          s_ntx, s_nty} = s_cand;

  localparam logic signed [31:0] RMin = 32'sh8000_0000;

  // ---- segment best
  logic signed [31:0] seg_r_q, seg_r_d;
  logic [XW-1:0]      seg_x_q, seg_x_d;
  logic [YW-1:0]      seg_y_q, seg_y_d;
  logic               live;

  assign live = s_valid && s_c_ok;

  // seg_lt = (seg_r_q < s_r), computed a beat ahead: this compare closes the segment loop
  // (seg_r_q -> compare -> select -> seg_*_q), the ECP5 critical path as one 32-bit carry
  // chain (7.3 ns, 137.1 MHz) and as two 16-bit halves (6.95 ns, 143.8 MHz). The next beat's
  // response (s_next_r) is compared with both values the segment best can take at this
  // clock's edge, the current beat's response and the held best, and the select of this
  // clock picks one: seg_lt_q is then seg_r_q < s_r at every clock (s_cand is reloaded every
  // clock), and the loop is one register and a select.
  logic seg_lt, seg_take, lt_cur_next, lt_seg_next;
  logic seg_lt_q;
  assign seg_lt      = seg_lt_q;
  assign seg_take    = live && (s_seg_start || seg_lt);
  assign lt_cur_next = s_r < s_next_r;
  assign lt_seg_next = seg_r_q < s_next_r;
  always_ff @(posedge clk) begin
    seg_lt_q <= seg_take ? lt_cur_next : lt_seg_next;
  end
  always_comb begin
    seg_r_d = seg_r_q;
    seg_x_d = seg_x_q;
    seg_y_d = seg_y_q;
    if (s_seg_start || seg_lt) begin
      seg_r_d = s_r;
      seg_x_d = s_cx;
      seg_y_d = s_cy;
    end
  end
  always_ff @(posedge clk) begin
    if (live) begin
      seg_r_q <= seg_r_d;
      seg_x_q <= seg_x_d;
      seg_y_q <= seg_y_d;
    end
  end

  // ---- running best per tile column (rows above in this tile row)
  logic signed [31:0] acc_r [TILES_X];
  logic [XW-1:0]      acc_x [TILES_X];
  logic [YW-1:0]      acc_y [TILES_X];

  // ---- new running best of the tile (for BRIEF's capture): the centre beats the segment's
  // best so far (or starts it) and, below the tile's first row, the rows above (which win
  // ties). The rows above are final here: a segment's merge lands in acc three clocks after
  // its end, and the next segment of that tile column starts a row (>= 3 beats) later.
  logic               nb_live_q, nb_seg_q, nb_row0_q;
  logic signed [31:0] nb_r_q, nb_acc_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      nb_live_q <= 1'b0;
    end else begin
      nb_live_q <= live;
    end
  end
  always_ff @(posedge clk) begin
    nb_seg_q  <= s_seg_start || seg_lt;
    nb_row0_q <= s_row0;
    nb_r_q    <= s_r;
    nb_acc_q  <= acc_r[TXW'(s_cx >> TILE_LOG2)];
  end
  assign m_new_best = nb_live_q && nb_seg_q && (nb_row0_q || nb_acc_q < nb_r_q);

  // ---- merge request (t1), merge and write (t2)
  logic               t1_q, t1_merge_q, t1_row0_q, t1_rend_q, t1_eof_q;
  logic signed [31:0] t1_r_q, t1_ar_q, t1_thr_q;
  logic [XW-1:0]      t1_x_q, t1_ax_q, t1_ntx_q;
  logic [YW-1:0]      t1_y_q, t1_ay_q, t1_nty_q;
  logic [TXW-1:0]     t1_tx_q, tx;
  logic [TYW-1:0]     t1_ty_q;

  // cx <= MAX_W - 3, so the tile column fits TXW bits (the bits above are zero)
  assign tx = TXW'(s_cx >> TILE_LOG2);

  always_ff @(posedge clk) begin
    if (rst) begin
      t1_q <= 1'b0;
    end else begin
      t1_q <= s_valid && ((s_c_ok && s_seg_end) || s_eof);
    end
  end
  always_ff @(posedge clk) begin
    if (s_valid) begin
      t1_merge_q <= s_c_ok && s_seg_end;
      t1_row0_q  <= s_row0;
      t1_rend_q  <= s_row_end;
      t1_eof_q   <= s_eof;
      t1_r_q     <= seg_r_d;
      t1_x_q     <= seg_x_d;
      t1_y_q     <= seg_y_d;
      t1_tx_q    <= tx;
      t1_ty_q    <= TYW'(s_cy >> TILE_LOG2);
      t1_ar_q    <= acc_r[tx];
      t1_ax_q    <= acc_x[tx];
      t1_ay_q    <= acc_y[tx];
      t1_thr_q   <= s_thr;
      t1_ntx_q   <= s_ntx;
      t1_nty_q   <= s_nty;
    end
  end

  // t2: the three compares, each from t1's registers into one flag: the merge (the rows above
  // win a tie) and the threshold of both candidates. The select of the merged point and its
  // valid bit follows in t2, from registers (with the merge's 32-bit compare and the select of
  // 53 bits in one clock, ECP5 reached 140.3 MHz). The point still reaches the running best
  // and the bank two clocks after the segment end.
  logic               t2_q, t2_merge_q, t2_rend_q, t2_eof_q, t2_keep_q, t2_sv_q, t2_av_q;
  logic signed [31:0] t2_sr_q, t2_ar_q;
  logic [XW-1:0]      t2_sx_q, t2_ax_q, t2_ntx_q;
  logic [YW-1:0]      t2_sy_q, t2_ay_q, t2_nty_q;
  logic [TXW-1:0]     t2_tx_q;
  logic [TYW-1:0]     t2_ty_q;

  always_ff @(posedge clk) begin
    if (rst) t2_q <= 1'b0;
    else     t2_q <= t1_q;
  end
  always_ff @(posedge clk) begin
    t2_merge_q <= t1_merge_q;
    t2_rend_q  <= t1_rend_q;
    t2_eof_q   <= t1_eof_q;
    t2_keep_q  <= !t1_row0_q && !(t1_ar_q < t1_r_q);
    t2_sv_q    <= (t1_r_q != RMin) && (t1_r_q >= t1_thr_q);
    t2_av_q    <= (t1_ar_q != RMin) && (t1_ar_q >= t1_thr_q);
    t2_sr_q    <= t1_r_q;
    t2_sx_q    <= t1_x_q;
    t2_sy_q    <= t1_y_q;
    t2_ar_q    <= t1_ar_q;
    t2_ax_q    <= t1_ax_q;
    t2_ay_q    <= t1_ay_q;
    t2_tx_q    <= t1_tx_q;
    t2_ty_q    <= t1_ty_q;
    t2_ntx_q   <= t1_ntx_q;
    t2_nty_q   <= t1_nty_q;
  end

  // the merged point and its valid bit (response above INT32_MIN and >= the threshold), into
  // the running best and the bank
  logic signed [31:0] mg_r;
  logic [XW-1:0]      mg_x;
  logic [YW-1:0]      mg_y;
  logic               f_valid;
  logic               wr_en;
  logic [TAW-1:0]     wr_tile;

  assign mg_r     = t2_keep_q ? t2_ar_q : t2_sr_q;
  assign mg_x     = t2_keep_q ? t2_ax_q : t2_sx_q;
  assign mg_y     = t2_keep_q ? t2_ay_q : t2_sy_q;
  assign f_valid  = t2_keep_q ? t2_av_q : t2_sv_q;
  assign wr_en    = t2_q && t2_merge_q && t2_rend_q;
  assign wr_tile  = TAW'(W32'(t2_ty_q) * TILES_X + W32'(t2_tx_q));

  always_ff @(posedge clk) begin
    if (t2_q && t2_merge_q) begin
      acc_r[t2_tx_q] <= mg_r;
      acc_x[t2_tx_q] <= mg_x;
      acc_y[t2_tx_q] <= mg_y;
    end
  end

  // ---- into the banks (tarmac_harris_banks)
  assign m_wr_en   = wr_en;
  assign m_wr_tile = wr_tile;
  assign m_wr_data = {f_valid, mg_r, mg_x, mg_y};
  assign m_eof     = t2_q && t2_eof_q;
  assign m_ntx     = t2_ntx_q;
  assign m_nty     = t2_nty_q;

  logic unused;
  assign unused = ^{s_cx[TILE_LOG2-1:0], s_cy[TILE_LOG2-1:0]};

endmodule

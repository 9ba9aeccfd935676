// SPDX-License-Identifier: Apache-2.0
// Table-driven remap (lens undistortion, rectification): bilinear, one pixel per clock.
//
// Contract: docs/cores/remap.md (thesis §2.3 eq. 2.3-2.8, §4.2.1). In short:
//
// * Input lines go into a circular buffer of N_LINES lines split into four block-RAM banks by
//   (global row parity, column parity), so the four neighbours A, B, C, D of a source point are
//   always in four different banks and are read in the same clock.
// * Rows are numbered globally (modulo 2^GW) across frames, so the input of frame k+1 can fill
//   the buffer while the output of frame k drains. Two counters arbitrate the buffer:
//   `rows_done_q` (input rows fully written) gates the output, `rel_q` (output rows whose reads
//   have all been issued to the RAM) gates the input.
// * The output pipeline advances as one block whenever the output register slice has room
//   (`adv`, a register), so no combinational path runs from m_axis_tready into the datapath.
// * Per-frame settings travel in a two-entry descriptor table written at the input start of
//   frame and read by the output side; an entry is freed when its last pixel leaves.
module tarmac_remap #(
  parameter int DATA_W  = 8,     // pixel width: 8 (mono8) or 24 (RGB888); any multiple of 8 works
  parameter int MAX_W   = 1024,  // largest run-time width; even, 4 .. 2048
  parameter int MAX_H   = 1024,  // largest run-time height; 1 .. 4096
  parameter int N_LINES = 256    // lines in the circular buffer; power of two, 8 .. 512
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic [$clog2(MAX_W+1)-1:0] cfg_width,
  input  logic [$clog2(MAX_H+1)-1:0] cfg_height,
  input  logic [DATA_W-1:0]          cfg_fill,

  input  logic [DATA_W-1:0]          s_axis_tdata,
  input  logic                       s_axis_tvalid,
  output logic                       s_axis_tready,
  input  logic                       s_axis_tuser,
  input  logic                       s_axis_tlast,

  input  logic [31:0]                s_coef_tdata,
  input  logic                       s_coef_tvalid,
  output logic                       s_coef_tready,
  input  logic                       s_coef_tuser,

  output logic [DATA_W-1:0]          m_axis_tdata,
  output logic                       m_axis_tvalid,
  input  logic                       m_axis_tready,
  output logic                       m_axis_tuser,
  output logic                       m_axis_tlast,

  input  logic                       err_clear,
  output logic [3:0]                 status_err
);

  // ------------------------------------------------------------------ parameters
  localparam int WW      = $clog2(MAX_W + 1);        // width of cfg_width
  localparam int HW      = $clog2(MAX_H + 1);        // width of cfg_height
  localparam int YW      = (HW + 2 > 10) ? HW + 2 : 10;  // signed row arithmetic (y, H-1-y, s9 dy)
  localparam int NCH     = DATA_W / 8;               // 8-bit channels, each interpolated alone
  localparam int LW      = $clog2(N_LINES);          // buffer slot index
  localparam int NP      = N_LINES / 2;              // slot pairs = words per column per bank
  localparam int PW      = LW - 1;                   // slot-pair index
  localparam int HALF_W  = MAX_W / 2;                // columns per bank (column parity split)
  localparam int CW      = $clog2(HALF_W);           // bank column index
  localparam int DEPTH   = NP * HALF_W;              // words per bank
  localparam int AW      = $clog2(DEPTH);            // bank address
  // Banks are built of sub-RAMs of SUB_DEPTH words (2048: one DP16KD / RAMB18 at 9 bits).
  localparam int SUB_AW    = (AW < 11) ? AW : 11;
  localparam int SUB_DEPTH = 1 << SUB_AW;
  localparam int NSUB      = (DEPTH + SUB_DEPTH - 1) / SUB_DEPTH;
  localparam int NGRP      = (NSUB + 3) / 4;             // first multiplexer level: 4 to 1
  localparam int SW        = (NSUB > 4) ? $clog2(NSUB) : 2;
  localparam int REACH_UP   = N_LINES / 2 - 1;       // datasheet "Parameters"
  localparam int REACH_DOWN = N_LINES / 2 - 2;
  // Global row counters: differences stay within MAX_H + N_LINES (see rows_done_q / rel_q).
  localparam int GW      = $clog2(MAX_H + N_LINES) + 2;

  if (DATA_W < 8 || DATA_W % 8 != 0) begin : gen_bad_data_w
    $fatal(1, "tarmac_remap: DATA_W must be a multiple of 8 (got %0d)", DATA_W);
  end
  if (MAX_W < 4 || MAX_W > 2048 || MAX_W % 2 != 0) begin : gen_bad_max_w
    $fatal(1, "tarmac_remap: MAX_W must be even and within 4..2048 (got %0d)", MAX_W);
  end
  if (MAX_H < 1 || MAX_H > 4096) begin : gen_bad_max_h
    $fatal(1, "tarmac_remap: MAX_H must be within 1..4096 (got %0d)", MAX_H);
  end
  if (N_LINES < 8 || N_LINES > 512 || (N_LINES & (N_LINES - 1)) != 0) begin : gen_bad_n_lines
    $fatal(1, "tarmac_remap: N_LINES must be a power of two within 8..512 (got %0d)", N_LINES);
  end

  // (pair * HALF_W) as a sum of shifted copies: a constant multiply that synthesis turns into
  // at most popcount(HALF_W) - 1 adders (one for 640 pixels, none for powers of two).
  function automatic logic [AW-1:0] pair_base(input logic [PW-1:0] pair);
    logic [AW-1:0] acc;
    acc = '0;
    for (int i = 0; i < 12; i++) begin
      if (((HALF_W >> i) & 1) != 0) begin
        acc = acc + (AW'(pair) << i);
      end
    end
    pair_base = acc;
  endfunction

  // ------------------------------------------------------------------ shared state
  logic [GW-1:0] rows_done_q;  // input rows complete (global count)
  logic [GW-1:0] rel_q;        // output rows whose buffer reads are all issued (global count)
  logic          adv;          // the output pipeline moves this clock

  // Frame descriptors: written at the input SOF, consumed by the output side.
  logic [1:0]          desc_full_q;   // entry holds a frame not yet fully output
  logic [1:0]          desc_ready_q;  // entry complete and not yet picked up by the output
  logic [1:0]          desc_prep_q;   // entry written last clock: derived values pending
  logic [1:0][WW-1:0] desc_w_q;
  logic [1:0][HW-1:0] desc_h_q;
  logic [1:0][DATA_W-1:0] desc_fill_q;
  logic [1:0][GW-1:0] desc_base_q;  // global index of the frame's row 0
  logic [1:0][GW-1:0] desc_need_q;  // rows_done needed before output row 0
  logic [1:0][GW-1:0] desc_end_q;  // base + H

  logic [3:0] err_set;
  logic [1:0] err_in;      // input-side flags (bits 1:0)
  logic [3:0] err_q;

  // ================================================================== input side
  logic [DATA_W+1:0] in_beat;
  logic              in_valid;
  logic              in_take;
  logic [DATA_W-1:0] in_data;
  logic              in_user, in_last;

  tarmac_skid_buffer #(
    .DATA_W(DATA_W + 2)
  ) u_in_skid (
    .clk     (clk),
    .rst     (rst),
    .s_axis_tdata  ({s_axis_tuser, s_axis_tlast, s_axis_tdata}),
    .s_axis_tvalid (s_axis_tvalid),
    .s_axis_tready (s_axis_tready),
    .m_axis_tdata  (in_beat),
    .m_axis_tvalid (in_valid),
    .m_axis_tready (in_take)
  );

  assign {in_user, in_last, in_data} = in_beat;

  // Settings are registered first (timing) and clamped: a size outside 1..MAX becomes the
  // nearest valid one. The start of frame takes the registered copy, so cfg_* must be
  // stable from the clock before the SOF beat is taken.
  logic [WW-1:0]     cfg_w_q, cfg_wm1_q;
  logic [HW-1:0]     cfg_h_q, cfg_hm1_q;
  logic [DATA_W-1:0] cfg_fill_q;
  logic              cfg_w1_q, cfg_h1_q;     // width / height is 1

  always_ff @(posedge clk) begin
    cfg_w_q    <= (cfg_width == '0) ? WW'(1) : (cfg_width > WW'(MAX_W)) ? WW'(MAX_W) : cfg_width;
    cfg_h_q    <= (cfg_height == '0) ? HW'(1) : (cfg_height > HW'(MAX_H)) ? HW'(MAX_H) : cfg_height;
    cfg_fill_q <= cfg_fill;
    cfg_wm1_q  <= cfg_w_q - WW'(1);
    cfg_hm1_q  <= cfg_h_q - HW'(1);
    cfg_w1_q   <= (cfg_w_q == WW'(1));
    cfg_h1_q   <= (cfg_h_q == HW'(1));
  end

  logic              in_run_q, in_run_d;     // inside a frame (after its SOF)
  logic [WW-1:0]     in_x_q, in_x_d;         // next column
  logic [WW-1:0]     in_left_q, in_left_d;   // columns after it in the line (W - 1 - x)
  logic [HW-1:0]     in_rows_q, in_rows_d;   // rows after the current one (H - 1 - y)
  logic [WW-1:0]     in_wm1_q, in_wm1_d;     // W - 1 of the frame being written
  logic [GW-1:0]     in_end_q, in_end_d;     // global index one past its last row
  logic [GW-1:0]     rows_done_d;
  logic              drop_q, drop_d;         // dropping the tail of an over-long line
  logic              stale_q, stale_d;       // one idle clock after a row jump
  logic              in_ptr_q, in_ptr_d;     // descriptor entry of the next SOF
  logic              desc_wr;
  logic              wr_ok;
  logic [GW-1:0]     in_lead;
  logic              lead_ok0_q, lead_ok1_q;  // lead <= N/2, lead <= N/2 - 1, a clock late
  logic              row_inc_q, row_inc_d;    // rows_done_q went up by one last clock
  logic              px_write, px_sof, px_eol, px_lastrow;
  logic [WW-1:0]     px_col;

  // Write pipeline: A = bank, slot pair, column, data; B = address (constant multiply).
  logic [3:0]        wa_en_q;
  logic [PW-1:0]     wa_pair_q;
  logic [CW-1:0]     wa_col_q;
  logic [DATA_W-1:0] wa_data_q;
  logic [3:0]        wr_en_q;
  logic [AW-1:0]     wr_addr_q;
  logic [DATA_W-1:0] wr_data_q;
  // C = one registered write enable per sub-RAM (placed next to it), address and data.
  logic [SUB_AW-1:0] wc_addr_q;
  logic [DATA_W-1:0] wc_data_q;

  // Row g (= rows_done_q) may be written once every output row up to g - N_LINES/2 - 1 has
  // been read: its slot then holds no row any pending output row can reach (REACH_UP).
  // The test runs on registered copies (timing): rel_q only grows, so a late copy errs on the
  // safe side, and when rows_done_q has just gone up by one the stricter copy applies.
  // After a row jump the idle clock (stale_q) lets both copies catch up.
  assign in_lead = rows_done_q - rel_q;
  assign wr_ok   = row_inc_q ? lead_ok1_q : lead_ok0_q;

  always_ff @(posedge clk) begin
    lead_ok0_q <= (in_lead <= GW'(NP));
    lead_ok1_q <= (in_lead <= GW'(NP - 1));
  end

  always_comb begin
    in_run_d    = in_run_q;
    in_x_d      = in_x_q;
    in_left_d   = in_left_q;
    in_rows_d   = in_rows_q;
    in_wm1_d    = in_wm1_q;
    in_end_d    = in_end_q;
    rows_done_d = rows_done_q;
    drop_d      = drop_q;
    stale_d     = 1'b0;
    in_ptr_d    = in_ptr_q;
    row_inc_d   = 1'b0;
    desc_wr     = 1'b0;
    in_take     = 1'b0;
    px_write    = 1'b0;
    px_sof      = 1'b0;
    err_in      = 2'b00;

    if (in_valid) begin
      if (drop_q && !in_user) begin
        // Tail of a line that had no tlast at column W-1: drop up to and including its tlast.
        in_take = 1'b1;
        if (in_last) begin
          drop_d = 1'b0;
        end
      end else if (!in_run_q) begin
        if (!in_user) begin
          in_take   = 1'b1;  // pixel before a start of frame
          err_in[1] = 1'b1;
        end else if (!desc_full_q[in_ptr_q] && !stale_q && wr_ok) begin
          in_take   = 1'b1;
          px_write  = 1'b1;
          px_sof    = 1'b1;
          desc_wr   = 1'b1;
          drop_d    = 1'b0;
          in_run_d  = 1'b1;
          in_wm1_d  = cfg_wm1_q;
          in_end_d  = rows_done_q + GW'(cfg_h_q);
          in_ptr_d  = ~in_ptr_q;
        end
      end else if (in_user) begin
        // SOF in mid-frame: end this frame (its missing rows count as complete, with stale
        // contents) and leave the beat for the idle state to start the next one.
        err_in[1]   = 1'b1;
        in_run_d    = 1'b0;
        drop_d      = 1'b0;
        rows_done_d = in_end_q;
        stale_d     = 1'b1;
      end else if (wr_ok) begin
        in_take  = 1'b1;
        px_write = 1'b1;
      end
    end

    px_col     = px_sof ? '0 : in_x_q;
    px_eol     = px_sof ? cfg_w1_q : (in_left_q == '0);
    px_lastrow = px_sof ? cfg_h1_q : (in_rows_q == '0);

    if (px_write) begin
      if (px_sof) begin
        in_rows_d = cfg_hm1_q;
      end
      if (in_last || px_eol) begin
        // Row complete: normal end, early tlast (rest padded with stale pixels), or cut.
        if (in_last != px_eol) begin
          err_in[0] = 1'b1;
        end
        if (!in_last) begin
          drop_d = 1'b1;
        end
        in_x_d      = '0;
        in_left_d   = px_sof ? cfg_wm1_q : in_wm1_q;
        row_inc_d   = 1'b1;
        rows_done_d = rows_done_q + GW'(1);
        if (px_lastrow) begin
          in_run_d = 1'b0;
        end else begin
          in_rows_d = (px_sof ? cfg_hm1_q : in_rows_q) - HW'(1);
        end
      end else begin
        in_x_d     = px_col + WW'(1);
        in_left_d  = (px_sof ? cfg_wm1_q : in_left_q) - WW'(1);
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_run_q    <= 1'b0;
      in_x_q      <= '0;
      in_left_q   <= '0;
      in_rows_q   <= '0;
      in_wm1_q    <= '0;
      in_end_q    <= '0;
      rows_done_q <= '0;
      drop_q      <= 1'b0;
      stale_q     <= 1'b0;
      in_ptr_q    <= 1'b0;
      row_inc_q   <= 1'b0;
      wa_en_q     <= '0;
      wr_en_q     <= '0;
    end else begin
      in_run_q    <= in_run_d;
      in_x_q      <= in_x_d;
      in_left_q   <= in_left_d;
      in_rows_q   <= in_rows_d;
      in_wm1_q    <= in_wm1_d;
      in_end_q    <= in_end_d;
      rows_done_q <= rows_done_d;
      drop_q      <= drop_d;
      stale_q     <= stale_d;
      in_ptr_q    <= in_ptr_d;
      row_inc_q   <= row_inc_d;
      for (int k = 0; k < 4; k++) begin
        // bank k = {row parity, column parity}
        wa_en_q[k] <= px_write && (k == {30'd0, rows_done_q[0], px_col[0]});
      end
      wr_en_q <= wa_en_q;
    end
  end

  // The row counts as done in the clock its last pixel is taken; the RAM write lands three
  // clocks later, still before the earliest read it enables (take -> read is five clocks).
  always_ff @(posedge clk) begin
    wa_pair_q <= rows_done_q[LW-1:1];
    wa_col_q  <= CW'(px_col >> 1);
    wa_data_q <= in_data;
    wr_addr_q <= pair_base(wa_pair_q) + AW'(wa_col_q);
    wr_data_q <= wa_data_q;
    wc_addr_q <= SUB_AW'(wr_addr_q);
    wc_data_q <= wr_data_q;
  end

  // ================================================================== descriptors
  always_ff @(posedge clk) begin
    for (int e = 0; e < 2; e++) begin
      if (desc_wr && in_ptr_q == e[0]) begin
        desc_w_q[e]    <= cfg_w_q;
        desc_h_q[e]    <= cfg_h_q;
        desc_fill_q[e] <= cfg_fill_q;
        desc_base_q[e] <= rows_done_q;
      end
      if (desc_prep_q[e]) begin
        // Output row 0 needs input rows 0 .. min(REACH_DOWN + 1, H - 1).
        desc_need_q[e] <= desc_base_q[e] +
                          ((GW'(desc_h_q[e]) < GW'(NP)) ? GW'(desc_h_q[e]) : GW'(NP));
        desc_end_q[e]  <= desc_base_q[e] + GW'(desc_h_q[e]);
      end
    end
  end

  logic       out_load;      // the output side picks up descriptor entry out_ptr_q
  logic       out_ptr_q;
  logic       exit_eof;      // last pixel of a frame leaves the pipeline
  logic       exit_tag;

  always_ff @(posedge clk) begin
    if (rst) begin
      desc_full_q  <= '0;
      desc_ready_q <= '0;
      desc_prep_q  <= '0;
    end else begin
      for (int e = 0; e < 2; e++) begin
        desc_prep_q[e] <= desc_wr && in_ptr_q == e[0];
        if (desc_wr && in_ptr_q == e[0]) begin
          desc_full_q[e] <= 1'b1;
        end else if (exit_eof && exit_tag == e[0]) begin
          desc_full_q[e] <= 1'b0;
        end
        if (desc_prep_q[e]) begin
          desc_ready_q[e] <= 1'b1;
        end else if (out_load && out_ptr_q == e[0]) begin
          desc_ready_q[e] <= 1'b0;
        end
      end
    end
  end

  // ================================================================== output issue
  logic [32:0] coef_beat;
  logic        coef_valid;
  logic        coef_take;
  logic [31:0] coef_word;
  logic        coef_user;

  tarmac_skid_buffer #(
    .DATA_W(33)
  ) u_coef_skid (
    .clk     (clk),
    .rst     (rst),
    .s_axis_tdata  ({s_coef_tuser, s_coef_tdata}),
    .s_axis_tvalid (s_coef_tvalid),
    .s_axis_tready (s_coef_tready),
    .m_axis_tdata  (coef_beat),
    .m_axis_tvalid (coef_valid),
    .m_axis_tready (coef_take)
  );

  assign {coef_user, coef_word} = coef_beat;

  // Word fields (datasheet "Coefficient word").
  logic [10:0]   c_x0;
  logic [8:0]    c_dy;
  logic [5:0]    c_fx, c_fy;
  logic [YW-1:0] c_dy_s;
  assign c_x0   = coef_word[31:21];
  assign c_dy   = coef_word[20:12];
  assign c_fx   = coef_word[11:6];
  assign c_fy   = coef_word[5:0];
  assign c_dy_s = YW'(signed'(c_dy));

  logic          run_q;            // a frame is being issued
  logic          tag_q;            // its descriptor entry
  logic [WW-1:0] cur_w_q;
  logic [WW-1:0] cur_wm1_q;
  logic [WW-1:0] ox_q;             // output column
  logic [YW-1:0] hy_q;             // H - 1 - y
  logic [YW-1:0] ny_q;             // -y
  logic [LW-1:0] oslot_q;          // buffer slot of output row y (global row mod N_LINES)
  logic [YW-1:0] hym1_q;           // H - 2 - y
  logic [GW-1:0] need_q;           // rows_done once the farthest row output row y reaches is in
  logic [GW-1:0] end_q;            // base + H
  logic          pad_q;            // rest of the frame is fill (coefficient tuser came early)
  logic [GW-1:0] margin;           // rows_done - need
  logic          m_ge0_q, m_ge1_q, m_gem1_q;  // margin >= 0, >= 1, >= -1, a clock late
  logic          need_inc_q;       // need_q went up by one last clock
  logic          load_q;           // a frame was loaded last clock: the copies are stale
  logic          row_full;         // every row output row y can reach is in the buffer
  logic          row_lo;           // all but the farthest, which is being written
  logic          far_px;           // the pixel reads that farthest row
  logic          clipped;          // the farthest row is the frame's last
  logic          first_px, eol_px, eof_px;
  logic          fire;             // a pixel enters the pipeline
  logic          fire_fill;        // ... forced to fill
  logic          err_coef;

  // Registered copies of the row tests (timing); rows_done_q only grows, so late copies err
  // on the safe side, and when need_q has just gone up the next-stricter copy applies.
  assign margin   = rows_done_q - need_q;
  assign row_full = need_inc_q ? m_ge1_q : m_ge0_q;
  assign row_lo   = need_inc_q ? m_ge0_q : m_gem1_q;

  always_ff @(posedge clk) begin
    m_ge0_q  <= !margin[GW-1];
    m_ge1_q  <= !margin[GW-1] && (margin != '0);
    m_gem1_q <= !margin[GW-1] || (margin == '1);
  end
  assign clipped    = (need_q == end_q);
  assign first_px   = (ox_q == '0) && (ny_q == '0);
  assign eol_px     = (ox_q == cur_wm1_q);
  assign eof_px     = eol_px && (hy_q == '0);
  assign out_load   = !run_q && desc_ready_q[out_ptr_q];

  always_comb begin
    fire      = 1'b0;
    fire_fill = 1'b0;
    coef_take = 1'b0;
    err_coef  = 1'b0;
    if (run_q && adv && pad_q) begin
      fire      = 1'b1;  // no buffer read: needs no row
      fire_fill = 1'b1;
    end else if (run_q && !load_q && adv && row_lo && (row_full || !far_px)) begin
      if (coef_valid) begin
        if (first_px && !coef_user) begin
          coef_take = 1'b1;  // stray word before the frame's first: drop it
          err_coef  = 1'b1;
        end else if (!first_px && coef_user) begin
          fire      = 1'b1;  // next frame's first word: keep it, fill the rest of this frame
          fire_fill = 1'b1;
          err_coef  = 1'b1;
        end else begin
          coef_take = 1'b1;
          fire      = 1'b1;
        end
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      run_q     <= 1'b0;
      tag_q     <= 1'b0;
      out_ptr_q <= 1'b0;
      pad_q     <= 1'b0;
    end else if (out_load) begin
      run_q <= 1'b1;
      tag_q <= out_ptr_q;
      pad_q <= 1'b0;
    end else if (fire) begin
      if (fire_fill) begin
        pad_q <= 1'b1;
      end
      if (eof_px) begin
        run_q     <= 1'b0;
        pad_q     <= 1'b0;
        out_ptr_q <= ~out_ptr_q;
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      load_q     <= 1'b0;
      need_inc_q <= 1'b0;
    end else begin
      load_q     <= out_load;
      need_inc_q <= !out_load && fire && eol_px && (need_q != end_q);
    end
  end

  always_ff @(posedge clk) begin
    if (out_load) begin
      cur_w_q   <= desc_w_q[out_ptr_q];
      cur_wm1_q <= desc_w_q[out_ptr_q] - WW'(1);
      ox_q      <= '0;
      hy_q      <= YW'(desc_h_q[out_ptr_q]) - YW'(1);
      hym1_q    <= YW'(desc_h_q[out_ptr_q]) - YW'(2);
      ny_q      <= '0;
      oslot_q   <= desc_base_q[out_ptr_q][LW-1:0];
      need_q    <= desc_need_q[out_ptr_q];
      end_q     <= desc_end_q[out_ptr_q];
    end else if (fire) begin
      if (eol_px) begin
        ox_q    <= '0;
        hy_q    <= hy_q - YW'(1);
        hym1_q  <= hym1_q - YW'(1);
        ny_q    <= ny_q - YW'(1);
        oslot_q <= oslot_q + LW'(1);
        // Row y + 1 needs rows up to min(y + REACH_DOWN + 2, H - 1): one more, or the end.
        if (need_q != end_q) begin
          need_q <= need_q + GW'(1);
        end
      end else begin
        ox_q <= ox_q + WW'(1);
      end
    end
  end

  // ---- decode (issue -> q1): fill tests against registered row bounds, no adder in front
  logic          reach_bad, x_out, y_out, x_last, y_last;
  assign reach_bad = (signed'(c_dy_s) < signed'(YW'(-REACH_UP))) ||
                     (signed'(c_dy_s) > signed'(YW'(REACH_DOWN)));
  assign x_out     = ({1'b0, c_x0} >= 12'(cur_w_q));
  assign x_last    = ({1'b0, c_x0} == 12'(cur_wm1_q));
  assign y_out     = (signed'(c_dy_s) < signed'(ny_q)) || (signed'(c_dy_s) > signed'(hy_q));
  assign y_last    = (c_dy_s == hy_q);
  // Farthest row: y + REACH_DOWN + 1 (read as B at dy = REACH_DOWN), or, when that is past
  // the frame, row H - 1 (read at dy = H-1-y as A, at dy = H-2-y as B). A pixel reading it
  // waits until it is complete. Filled pixels are not exempt: the path stays short (equality
  // tests only), and smooth tables never come that close to the reach.
  assign far_px    = clipped ? ((c_dy_s == hy_q) || (c_dy_s == hym1_q))
                             : (c_dy_s == YW'(REACH_DOWN));
  assign err_set = {fire && !fire_fill && reach_bad, err_coef, err_in};

  // Pipeline flags carried with every pixel: {tag, sof, eol, eof}.
  localparam int FW = 4;

  logic          q1_v, q2_v, q3_v, q4_v, q5_v, q6_v, q7_v, q8_v, q9_v, q10_v, q11_v;
  logic [FW-1:0] q1_f, q2_f, q3_f, q4_f, q5_f, q6_f, q7_f, q8_f, q9_f, q10_f, q11_f;
  logic          q1_fill, q2_fill, q3_fill, q4_fill, q5_fill, q6_fill, q7_fill, q8_fill, q9_fill, q10_fill;
  logic          q1_xb, q1_yb;
  logic [5:0]    q1_fx, q1_fy;
  logic [10:0]   q1_x0;
  logic [LW-1:0] q1_slot;

  always_ff @(posedge clk) begin
    if (rst) begin
      q1_v <= 1'b0;
    end else if (adv) begin
      q1_v <= fire;
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      q1_f    <= {tag_q, first_px, eol_px, eof_px};
      q1_fill <= fire_fill || reach_bad || x_out || y_out;
      q1_xb   <= x_last;
      q1_yb   <= y_last;
      q1_fx   <= c_fx;
      q1_fy   <= c_fy;
      q1_x0   <= c_x0;
      q1_slot <= oslot_q + c_dy[LW-1:0];
    end
  end

  // ---- q1 -> q2: borders, the one weight product V = fx*fy, bank row bases and columns
  // Bank {r, c}: r = slot parity, c = column parity. A sits in bank {slot[0], x0[0]}; the bank
  // of the other parity holds the neighbour row (B) or column (C), so each bank just takes the
  // weight of whichever role it plays: no data multiplexer after the RAM.
  logic [5:0]    q2_fx, q2_fy;
  logic [11:0]   q2_vw;              // V = fx*fy (eq. 2.7)
  logic          q2_pa, q2_px;       // parities of A's slot and column
  logic [1:0][AW-1:0] q2_base;       // (slot pair) * HALF_W per row parity
  logic [1:0][CW-1:0] q2_col;
  logic [5:0]    fx_e, fy_e;
  logic [PW-1:0] pair_b;  // slot pair of row y0 + 1
  logic [10:0]   col_c;   // column index of x0 + 1 in its bank (1024 for x0 = 2047)

  assign fx_e   = q1_xb ? 6'd0 : q1_fx;   // border: no right neighbour (replicate)
  assign fy_e   = q1_yb ? 6'd0 : q1_fy;   // border: no lower neighbour
  assign pair_b = PW'((q1_slot + LW'(1)) >> 1);
  assign col_c  = 11'((12'(q1_x0) + 12'd1) >> 1);

  always_ff @(posedge clk) begin
    if (rst) begin
      q2_v <= 1'b0;
    end else if (adv) begin
      q2_v <= q1_v;
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      q2_f    <= q1_f;
      q2_fill <= q1_fill;
      q2_fx   <= fx_e;
      q2_fy   <= fy_e;
      q2_vw   <= 12'(fx_e) * 12'(fy_e);
      q2_pa   <= q1_slot[0];
      q2_px   <= q1_x0[0];
      // Even-slot bank: row y0 if its slot is even, else row y0 + 1 (wraps modulo N_LINES).
      q2_base[0] <= pair_base(pair_b);
      q2_base[1] <= pair_base(q1_slot[LW-1:1]);
      // Reads of filled pixels, and the absent right neighbour of column MAX_W - 1, use
      // column 0: in range, and weighted 0 or discarded.
      q2_col[0] <= (q1_fill || (col_c >= 11'(HALF_W))) ? '0 : CW'(col_c);
      q2_col[1] <= (q1_fill || ({1'b0, q1_x0[10:1]} >= 11'(HALF_W))) ? '0 : CW'(q1_x0[10:1]);
    end
  end

  // ---- q2 -> q3: 2-D weights (eq. 2.4-2.7) from V alone: U = 64fx - V, T = 64fy - V,
  //      S = 4096 - 64fx - 64fy + V (one 6x6 product instead of four 7x7); bank addresses
  logic [3:0][12:0] q3_w;
  logic [3:0][AW-1:0] q3_addr;
  logic [12:0]      w_s, w_t, w_u, w_v;

  assign w_v = 13'(q2_vw);
  assign w_u = {1'b0, q2_fx, 6'd0} - w_v;
  assign w_t = {1'b0, q2_fy, 6'd0} - w_v;
  assign w_s = 13'd4096 - {1'b0, q2_fx, 6'd0} - {1'b0, q2_fy, 6'd0} + w_v;

  always_ff @(posedge clk) begin
    if (rst) begin
      q3_v <= 1'b0;
    end else if (adv) begin
      q3_v <= q2_v;
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      q3_f    <= q2_f;
      q3_fill <= q2_fill;
      for (int k = 0; k < 4; k++) begin
        // bank k = {r, c}: top row when r is A's slot parity, left column when c is x0's
        if ((k / 2 == 32'(q2_pa)) && (k % 2 == 32'(q2_px))) begin
          q3_w[k] <= w_s;  // A
        end else if (k % 2 == 32'(q2_px)) begin
          q3_w[k] <= w_t;  // B: lower row, same column
        end else if (k / 2 == 32'(q2_pa)) begin
          q3_w[k] <= w_u;  // C: same row, right column
        end else begin
          q3_w[k] <= w_v;  // D
        end
        q3_addr[k] <= q2_base[k / 2] + AW'(q2_col[k % 2]);
      end
    end
  end

  // ---- q3: read the four banks; q4: block-RAM read latches; q5: the block RAMs' own output
  //      registers; q6: one of each four sub-RAMs; q7: one word per bank. A bank is built of
  //      sub-RAMs of SUB_DEPTH words (one ECP5 DP16KD in 9-bit mode, one RAMB18) spread over
  //      the die: the slow read latch (4.3 ns clock to output on ECP5) drives only the
  //      output register inside the same block RAM (0.7 ns), and the multiplexer tree that
  //      gathers the words is pipelined. The latches read every clock (rd_en high); during a
  //      stall they re-read the address of the pixel in q4, whose rows cannot be overwritten
  //      yet (released only after q4), and the output registers hold (out_en = adv).
  logic [3:0][12:0] q4_w, q5_w, q6_w, q7_w;
  logic [3:0][DATA_W-1:0] q7_d;
  logic [3:0][AW-1:0] q4_addr, ram_addr;

  always_ff @(posedge clk) begin
    if (adv) begin
      q4_addr <= q3_addr;
    end
  end

  assign ram_addr = adv ? q3_addr : q4_addr;

  for (genvar k = 0; k < 4; k++) begin : gen_bank
    logic [NSUB*DATA_W-1:0] q5_sub;     // flat: Yosys cannot size packed arrays declared here
    logic [NGRP*DATA_W-1:0] q6_grp;
    logic [SW-1:0]          q4_sel, q5_sel, q6_sel;
    logic [SW-1:0]          wr_sel;
    logic [SW-1:0]          rd_sel;

    logic [NSUB-1:0]        wc_en_q;

    assign wr_sel = SW'(wr_addr_q >> SUB_AW);

    always_ff @(posedge clk) begin
      if (rst) begin
        wc_en_q <= '0;
      end else begin
        for (int s = 0; s < NSUB; s++) begin
          wc_en_q[s] <= wr_en_q[k] && (NSUB == 1 || wr_sel == SW'(s));
        end
      end
    end
    assign rd_sel = SW'(q3_addr[k] >> SUB_AW);  // of the pixel moving into q4

    // The row being written is never in reach, so a read colliding with a write (whose
    // word the RAM leaves undefined) is never used.
    for (genvar s = 0; s < NSUB; s++) begin : gen_sub
      tarmac_sdp_ram_oreg #(
        .DATA_W (DATA_W),
        .DEPTH  ((s == NSUB - 1) ? DEPTH - s * SUB_DEPTH : SUB_DEPTH),
        .ADDR_W (SUB_AW)
      ) u_ram (
        .clk     (clk),
        .wr_en   (wc_en_q[s]),
        .wr_addr (wc_addr_q),
        .wr_data (wc_data_q),
        .rd_en   (1'b1),
        .rd_addr (SUB_AW'(ram_addr[k])),
        .out_en  (adv),
        .rd_data (q5_sub[s*DATA_W +: DATA_W])
      );
    end

    always_ff @(posedge clk) begin
      if (adv) begin
        q4_sel <= rd_sel;
        q5_sel <= q4_sel;
        q6_sel <= q5_sel >> 2;
        for (int g = 0; g < NGRP; g++) begin
          q6_grp[g*DATA_W +: DATA_W] <= q5_sub[(4*g)*DATA_W +: DATA_W];
          for (int j = 1; j < 4; j++) begin
            if (4 * g + j < NSUB && q5_sel[1:0] == 2'(j)) begin
              q6_grp[g*DATA_W +: DATA_W] <= q5_sub[(4*g+j)*DATA_W +: DATA_W];
            end
          end
        end
        q7_d[k] <= q6_grp[32'(q6_sel)*DATA_W +: DATA_W];
      end
    end
  end

  // An output row is released when its last pixel leaves q4: from then on no stalled pixel
  // re-reads its rows. The sdp RAM is read-first, so a write in that same edge is harmless.
  always_ff @(posedge clk) begin
    if (rst) begin
      rel_q <= '0;
    end else if (adv && q4_v && q4_f[1]) begin
      rel_q <= rel_q + GW'(1);
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      q4_v  <= 1'b0;
      q5_v  <= 1'b0;
      q6_v  <= 1'b0;
      q7_v  <= 1'b0;
      q8_v  <= 1'b0;
      q9_v  <= 1'b0;
      q10_v <= 1'b0;
      q11_v <= 1'b0;
    end else if (adv) begin
      q4_v  <= q3_v;
      q5_v  <= q4_v;
      q6_v  <= q5_v;
      q7_v  <= q6_v;
      q8_v  <= q7_v;
      q9_v  <= q8_v;
      q10_v <= q9_v;
      q11_v <= q10_v;
    end
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      q4_f    <= q3_f;
      q4_fill <= q3_fill;
      q4_w    <= q3_w;
      q5_f    <= q4_f;
      q5_fill <= q4_fill;
      q5_w    <= q4_w;
      q6_f    <= q5_f;
      q6_fill <= q5_fill;
      q6_w    <= q5_w;
      q7_f    <= q6_f;
      q7_fill <= q6_fill;
      q7_w    <= q6_w;
      q8_f    <= q7_f;
      q8_fill <= q7_fill;
      q9_f    <= q8_f;
      q9_fill <= q8_fill;
      q10_f   <= q9_f;
      q10_fill <= q9_fill;
      q11_f   <= q10_f;
    end
  end

  // ---- q8: multiplier inputs registered again (placed next to the DSPs), q9: products,
  //      q10: pair sums, q11: P = (sum + 2048) >> 12 (eq. 2.3, round half up) or the fill
  logic [DATA_W-1:0] q11_pix;

  for (genvar ch = 0; ch < NCH; ch++) begin : gen_ch
    logic [7:0]  q8_d [4];  // unpacked: Yosys cannot size packed arrays declared here
    logic [12:0] q8_w [4];
    logic [20:0] q9_p [4];
    logic [21:0] q10_s [2];

    always_ff @(posedge clk) begin
      if (adv) begin
        for (int k = 0; k < 4; k++) begin
          q8_d[k] <= q7_d[k][8*ch +: 8];
          q8_w[k] <= q7_w[k];
          q9_p[k] <= 21'(q8_d[k]) * 21'(q8_w[k]);
        end
        q10_s[0] <= 22'(q9_p[0]) + 22'(q9_p[1]);
        q10_s[1] <= 22'(q9_p[2]) + 22'(q9_p[3]) + 22'd2048;
        q11_pix[8*ch +: 8] <= q10_fill ? desc_fill_q[q10_f[3]][8*ch +: 8]
                                       : 8'((q10_s[0] + q10_s[1]) >> 12);
      end
    end
  end

  assign exit_eof = adv && q11_v && q11_f[0];
  assign exit_tag = q11_f[3];

  // ---- output slice: its registered ready is the pipeline's advance
  logic [DATA_W+1:0] m_beat;

  tarmac_skid_buffer #(
    .DATA_W(DATA_W + 2)
  ) u_out_skid (
    .clk     (clk),
    .rst     (rst),
    .s_axis_tdata  ({q11_f[2], q11_f[1], q11_pix}),
    .s_axis_tvalid (q11_v),
    .s_axis_tready (adv),
    .m_axis_tdata  (m_beat),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign {m_axis_tuser, m_axis_tlast, m_axis_tdata} = m_beat;

  // ================================================================== status
  // A flag raised in the clock of err_clear survives it.
  always_ff @(posedge clk) begin
    if (rst) begin
      err_q <= '0;
    end else begin
      err_q <= (err_clear ? 4'b0000 : err_q) | err_set;
    end
  end

  assign status_err = err_q;

endmodule

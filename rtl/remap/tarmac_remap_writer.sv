// SPDX-License-Identifier: Apache-2.0
// tarmac_remap input side: takes the pixel stream and writes its rows into the line buffer.
//
// Rows are numbered globally (modulo 2^GW) across frames; `rows_done` counts the rows fully
// written and row g goes to buffer slot g mod N_LINES, i.e. bank {g[0], x[0]}, slot pair
// g[LW-1:1], column x/2. Row g may be written once every output row up to
// g - N_LINES/2 - 1 has been released (`rel`): its slot then holds no row a pending output row
// can reach. Malformed lines are repaired here (datasheet "Malformed input"): an early
// tlast ends the row, a missing one drops the rest of the line, a SOF in mid-frame completes
// the frame with stale rows and starts the next one.
//
// Per-frame settings: cfg_width/cfg_height/cfg_fill are captured at the s_axis start-of-frame
// handshake and travel with the SOF beat through the input slice (docs/cores/common.md,
// "Per-frame settings"); the frame descriptor takes them from the beat.
module tarmac_remap_writer #(
  parameter int DATA_W  = 8,     // pixel width
  parameter int MAX_W   = 1024,  // largest run-time width
  parameter int MAX_H   = 1024,  // largest run-time height
  parameter int N_LINES = 256    // lines in the circular buffer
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

  input  logic [$clog2(MAX_H+N_LINES)+1:0] rel,        // output rows released (global)
  output logic [$clog2(MAX_H+N_LINES)+1:0] rows_done,  // input rows complete (global)

  // frame descriptor write, at the start of each frame
  input  logic [1:0]                 desc_full,   // entry holds a frame not yet fully output
  output logic                       desc_wr,
  output logic                       desc_ptr,    // entry written
  output logic [$clog2(MAX_W+1)-1:0] desc_w,
  output logic [$clog2(MAX_H+1)-1:0] desc_h,
  output logic [DATA_W-1:0]          desc_fill,

  // write stage A: one pixel, its bank (one-hot), slot pair and bank column
  output logic [3:0]                 wa_en,
  output logic [$clog2(N_LINES)-2:0] wa_pair,
  output logic [$clog2(MAX_W/2)-1:0] wa_col,
  output logic [DATA_W-1:0]          wa_data,

  output logic [1:0]                 err_in   // {SOF error, line length error}, one clock each
);

  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  localparam int LW = $clog2(N_LINES);
  localparam int NP = N_LINES / 2;
  localparam int PW = LW - 1;
  localparam int CW = $clog2(MAX_W / 2);
  localparam int GW = $clog2(MAX_H + N_LINES) + 2;

  // Per-frame settings are captured at the s_axis SOF handshake: they enter the input slice
  // with every beat (only the SOF beat's copy is used), clamped on the way in (a size outside
  // 1..MAX becomes the nearest valid one), so a frame waiting in the slice keeps its own
  // settings whatever cfg_* does meanwhile.
  // With them go four flags, w == 1, w == 2, h == 1, h == 2, so the row-end tests below start
  // from flip-flops.
  localparam int BW = WW + HW + 4 + DATA_W + 2 + DATA_W;  // {w, h, flags, fill, tuser, tlast, data}

  logic [WW-1:0]     cap_w;
  logic [HW-1:0]     cap_h;
  logic [BW-1:0]     in_beat;
  logic              in_valid;
  logic              in_take;
  logic [DATA_W-1:0] in_data;
  logic              in_user, in_last;
  logic [WW-1:0]     sof_w;      // settings of the frame whose SOF is at the slice output
  logic [HW-1:0]     sof_h;
  logic [DATA_W-1:0] sof_fill;
  logic              sof_w1, sof_w2, sof_h1, sof_h2;   // sof_w == 1, == 2, sof_h == 1, == 2

  assign cap_w = (cfg_width == '0) ? WW'(1) : (cfg_width > WW'(MAX_W)) ? WW'(MAX_W) : cfg_width;
  assign cap_h = (cfg_height == '0) ? HW'(1) : (cfg_height > HW'(MAX_H)) ? HW'(MAX_H) : cfg_height;

  tarmac_skid_buffer #(
    .DATA_W(BW)
  ) u_in_skid (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({cap_w, cap_h, cap_w == WW'(1), cap_w == WW'(2), cap_h == HW'(1),
                     cap_h == HW'(2), cfg_fill, s_axis_tuser, s_axis_tlast, s_axis_tdata}),
    .s_axis_tvalid (s_axis_tvalid),
    .s_axis_tready (s_axis_tready),
    .m_axis_tdata  (in_beat),
    .m_axis_tvalid (in_valid),
    .m_axis_tready (in_take)
  );

  assign {sof_w, sof_h, sof_w1, sof_w2, sof_h1, sof_h2, sof_fill, in_user, in_last, in_data} = in_beat;

  logic [GW-1:0]     rows_done_q;            // input rows complete (global count)
  logic              in_run_q, in_run_d;     // inside a frame (after its SOF)
  logic [WW-1:0]     in_x_q, in_x_d;         // next column
  logic [WW-1:0]     in_left_q, in_left_d;   // columns after it in the line (W - 1 - x)
  logic [HW-1:0]     in_rows_q, in_rows_d;   // rows after the current one (H - 1 - y)
  logic [WW-1:0]     in_wm1_q, in_wm1_d;     // W - 1 of the frame being written
  // in_left_q == 0, in_rows_q == 0, in_wm1_q == 0 as registers, kept with them (the compares
  // after the take decision were the warp core's ECP5 critical path: in_ptr_q -> in_rows_q)
  logic              left0_q, left0_d, rows0_q, rows0_d, wm1z_q, wm1z_d;
  logic [GW-1:0]     in_end_q, in_end_d;     // global index one past its last row
  logic [GW-1:0]     rows_done_d;
  logic              drop_q, drop_d;         // dropping the tail of an over-long line
  logic              stale_q, stale_d;       // one idle clock after a row jump
  logic              in_ptr_q, in_ptr_d;     // descriptor entry of the next SOF
  logic              wr_ok;
  logic [GW-1:0]     in_lead;
  logic              lead_ok0_q, lead_ok1_q;  // lead <= N/2, lead <= N/2 - 1, a clock late
  logic              row_inc_q, row_inc_d;    // rows_done_q went up by one last clock
  logic              px_write, px_sof, px_eol, px_lastrow;
  logic [WW-1:0]     px_col;

  // Write stage A: bank, slot pair, column, data (the banks add the address stages).
  logic [3:0]        wa_en_q;
  logic [PW-1:0]     wa_pair_q;
  logic [CW-1:0]     wa_col_q;
  logic [DATA_W-1:0] wa_data_q;

  // Row g (= rows_done_q) may be written once every output row up to g - N_LINES/2 - 1 has
  // been read: its slot then holds no row any pending output row can reach (REACH_UP).
  // The test runs on registered copies (timing): rel only grows, so a late copy errs on the
  // safe side, and when rows_done_q has just gone up by one the stricter copy applies.
  // After a row jump the idle clock (stale_q) lets both copies catch up.
  assign in_lead = rows_done_q - rel;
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
    left0_d     = left0_q;
    rows0_d     = rows0_q;
    wm1z_d      = wm1z_q;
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
        end else if (!desc_full[in_ptr_q] && !stale_q && wr_ok) begin
          in_take   = 1'b1;
          px_write  = 1'b1;
          px_sof    = 1'b1;
          desc_wr   = 1'b1;
          drop_d    = 1'b0;
          in_run_d  = 1'b1;
          in_wm1_d  = sof_w - WW'(1);
          wm1z_d    = sof_w1;
          in_end_d  = rows_done_q + GW'(sof_h);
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
    px_eol     = px_sof ? sof_w1 : left0_q;
    px_lastrow = px_sof ? sof_h1 : rows0_q;

    if (px_write) begin
      if (px_sof) begin
        in_rows_d = sof_h - HW'(1);
        rows0_d   = sof_h1;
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
        in_left_d   = px_sof ? sof_w - WW'(1) : in_wm1_q;
        left0_d     = px_sof ? sof_w1 : wm1z_q;
        row_inc_d   = 1'b1;
        rows_done_d = rows_done_q + GW'(1);
        if (px_lastrow) begin
          in_run_d = 1'b0;
        end else begin
          in_rows_d = px_sof ? sof_h - HW'(2) : in_rows_q - HW'(1);
          rows0_d   = px_sof ? sof_h2 : (in_rows_q == HW'(1));
        end
      end else begin
        in_x_d     = px_col + WW'(1);
        in_left_d  = px_sof ? sof_w - WW'(2) : in_left_q - WW'(1);
        left0_d    = px_sof ? sof_w2 : (in_left_q == WW'(1));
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
      left0_q     <= 1'b1;
      rows0_q     <= 1'b1;
      wm1z_q      <= 1'b1;
      in_end_q    <= '0;
      rows_done_q <= '0;
      drop_q      <= 1'b0;
      stale_q     <= 1'b0;
      in_ptr_q    <= 1'b0;
      row_inc_q   <= 1'b0;
      wa_en_q     <= '0;
    end else begin
      in_run_q    <= in_run_d;
      in_x_q      <= in_x_d;
      in_left_q   <= in_left_d;
      in_rows_q   <= in_rows_d;
      in_wm1_q    <= in_wm1_d;
      left0_q     <= left0_d;
      rows0_q     <= rows0_d;
      wm1z_q      <= wm1z_d;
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
    end
  end

  // The row counts as done in the clock its last pixel is taken; the RAM write lands three
  // clocks later (stage A here, B and C in the banks), still before the earliest read it
  // enables (take -> read is five clocks).
  always_ff @(posedge clk) begin
    wa_pair_q <= rows_done_q[LW-1:1];
    wa_col_q  <= CW'(px_col >> 1);
    wa_data_q <= in_data;
  end

  assign rows_done = rows_done_q;
  assign desc_ptr  = in_ptr_q;
  assign desc_w    = sof_w;
  assign desc_h    = sof_h;
  assign desc_fill = sof_fill;
  assign wa_en     = wa_en_q;
  assign wa_pair   = wa_pair_q;
  assign wa_col    = wa_col_q;
  assign wa_data   = wa_data_q;

endmodule

// SPDX-License-Identifier: Apache-2.0
// tarmac_remap output issue: one coefficient word per output pixel, in raster order.
//
// Picks up the next frame descriptor, walks the output raster (x, y), and lets a pixel
// `fire` into the read pipeline when its word is there, the pipeline advances (`adv`) and
// every input row the pixel can reach is in the buffer (`rows_done` against the row bound
// `need_q`; the farthest row, still being written, only blocks the pixels that read it).
// The decode stage q1 applies the fill tests of the datasheet's step 1 against registered
// row bounds. Coefficient-frame errors (a word with tuser too early or too late) are
// repaired here: stray words are dropped, a short table fills the rest of its frame.
module tarmac_remap_issue #(
  parameter int MAX_W   = 1024,
  parameter int MAX_H   = 1024,
  parameter int N_LINES = 256
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic [31:0]                s_coef_tdata,
  input  logic                       s_coef_tvalid,
  output logic                       s_coef_tready,
  input  logic                       s_coef_tuser,

  input  logic                       adv,        // the read pipeline moves this clock
  input  logic [$clog2(MAX_H+N_LINES)+1:0] rows_done,

  input  logic [1:0]                 desc_ready,
  output logic                       out_load,   // take descriptor entry out_ptr_q
  output logic                       out_ptr_q,
  input  logic [$clog2(MAX_W+1)-1:0] rd_w,
  input  logic [$clog2(MAX_H+1)-1:0] rd_h,
  input  logic [$clog2(N_LINES)-1:0] rd_slot,    // buffer slot of the frame's row 0
  input  logic [$clog2(MAX_H+N_LINES)+1:0] rd_need,
  input  logic [$clog2(MAX_H+N_LINES)+1:0] rd_end,

  // decode stage q1
  output logic                       q1_v,
  output logic [3:0]                 q1_f,       // {entry tag, sof, eol, eof}
  output logic                       q1_fill,    // the pixel is filled
  output logic                       q1_xb,      // x0 = W - 1: no right neighbour
  output logic                       q1_yb,      // y0 = H - 1: no lower neighbour
  output logic [5:0]                 q1_fx,
  output logic [5:0]                 q1_fy,
  output logic [10:0]                q1_x0,
  output logic [$clog2(N_LINES)-1:0] q1_slot,    // buffer slot of row y0

  output logic                       err_coef,   // coefficient frame error, one clock
  output logic                       err_reach   // a word's dy beyond the reach, one clock
);

  localparam int WW         = $clog2(MAX_W + 1);
  localparam int HW         = $clog2(MAX_H + 1);
  localparam int YW         = (HW + 2 > 10) ? HW + 2 : 10;  // signed row arithmetic
  localparam int LW         = $clog2(N_LINES);
  localparam int REACH_UP   = N_LINES / 2 - 1;
  localparam int REACH_DOWN = N_LINES / 2 - 2;
  localparam int GW         = $clog2(MAX_H + N_LINES) + 2;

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

  // Registered copies of the row tests (timing); rows_done only grows, so late copies err
  // on the safe side, and when need_q has just gone up the next-stricter copy applies.
  assign margin   = rows_done - need_q;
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
  assign out_load   = !run_q && desc_ready[out_ptr_q];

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
      cur_w_q   <= rd_w;
      cur_wm1_q <= rd_w - WW'(1);
      ox_q      <= '0;
      hy_q      <= YW'(rd_h) - YW'(1);
      hym1_q    <= YW'(rd_h) - YW'(2);
      ny_q      <= '0;
      oslot_q   <= rd_slot;
      need_q    <= rd_need;
      end_q     <= rd_end;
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
  assign err_reach = fire && !fire_fill && reach_bad;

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


endmodule

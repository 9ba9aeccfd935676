// SPDX-License-Identifier: Apache-2.0
// 3x3 median post-filter of a disparity stream (the noise clean-up of thesis Fig. 5.24).
//
// For stream pixel (x, y) the output is the median of the 3x3 block whose newest pixel is
// (x, y) (so centred on (x-1, y-1)), or 0 when the block does not lie inside the frame
// (x < 2 or y < 2). Window columns come from tarmac_line_buffer (3 lines). Paeth's
// 19-exchange selection network in two register stages (column sorts, then the merge).
// Latency: line buffer (3) + window (1) + 2 = 6 clocks; one pixel per clock.
module tarmac_census_median #(
  parameter int DATA_W = 11,   // sample width
  parameter int MAX_W  = 1024  // longest line
) (
  input  logic              clk,
  input  logic              rst,
  input  logic [DATA_W-1:0] s_axis_tdata,
  input  logic              s_axis_tvalid,
  output logic              s_axis_tready,
  input  logic              s_axis_tuser,
  input  logic              s_axis_tlast,
  output logic [DATA_W-1:0] m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic              err_clear,
  output logic              err_long_line
);

  localparam int XW = $clog2(MAX_W + 1);

  logic [3*DATA_W-1:0] lb_data;
  logic                lb_valid, lb_user, lb_last;
  logic [2:0]          lb_rows;
  logic                adv;

  tarmac_line_buffer #(
    .DATA_W (DATA_W),
    .MAX_W  (MAX_W),
    .LINES  (3)
  ) u_lines (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  (s_axis_tdata),
    .s_axis_tvalid (s_axis_tvalid),
    .s_axis_tready (s_axis_tready),
    .s_axis_tuser  (s_axis_tuser),
    .s_axis_tlast  (s_axis_tlast),
    .m_axis_tdata  (lb_data),
    .m_axis_tvalid (lb_valid),
    .m_axis_tready (adv),
    .m_axis_tuser  (lb_user),
    .m_axis_tlast  (lb_last),
    .m_rows_valid  (lb_rows),
    .err_clear     (err_clear),
    .err_long_line (err_long_line)
  );

  // ---- window: three columns of three rows, column 0 the newest
  logic [2:0][3*DATA_W-1:0] win_q;  // column 0 the newest
  logic                w_valid_q, w_user_q, w_last_q, w_ok_q;
  logic [XW-1:0]       xnext_q, col;
  logic                s1_valid_q, s1_user_q, s1_last_q, s1_ok_q;
  logic [8:0][DATA_W-1:0] s1_q;
  logic                o_valid_q, o_user_q, o_last_q;
  logic [DATA_W-1:0]   o_data_q;
  logic                skid_ready;

  assign adv = !o_valid_q || skid_ready;
  assign col = lb_user ? '0 : xnext_q;

  always_ff @(posedge clk) begin
    if (rst) begin
      xnext_q    <= '0;
      w_valid_q  <= 1'b0;
      s1_valid_q <= 1'b0;
      o_valid_q  <= 1'b0;
    end else if (adv) begin
      w_valid_q  <= lb_valid;
      s1_valid_q <= w_valid_q;
      o_valid_q  <= s1_valid_q;
      if (lb_valid) begin
        xnext_q <= lb_last ? '0 : col + 1'b1;
      end
    end
  end

  always_ff @(posedge clk) begin
    if (adv && lb_valid) begin
      win_q[2] <= win_q[1];
      win_q[1] <= win_q[0];
      win_q[0] <= lb_data;
      w_user_q <= lb_user;
      w_last_q <= lb_last;
      w_ok_q   <= (&lb_rows) && (col >= XW'(2));
    end
  end

  // ---- stage 1: sort each column (three exchanges per column, depth 3)
  // {max, min} of two samples: one exchange of the network
  function automatic logic [2*DATA_W-1:0] mm(input logic [DATA_W-1:0] a, input logic [DATA_W-1:0] b);
    mm = (b < a) ? {a, b} : {b, a};
  endfunction

  logic [8:0][DATA_W-1:0] p;
  always_comb begin : col_sort
    for (int c = 0; c < 3; c++) begin
      for (int r = 0; r < 3; r++) begin
        p[3*c+r] = win_q[c][DATA_W*r +: DATA_W];
      end
    end
    {p[2], p[1]} = mm(p[1], p[2]); {p[5], p[4]} = mm(p[4], p[5]); {p[8], p[7]} = mm(p[7], p[8]);
    {p[1], p[0]} = mm(p[0], p[1]); {p[4], p[3]} = mm(p[3], p[4]); {p[7], p[6]} = mm(p[6], p[7]);
    {p[2], p[1]} = mm(p[1], p[2]); {p[5], p[4]} = mm(p[4], p[5]); {p[8], p[7]} = mm(p[7], p[8]);
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      s1_q      <= p;
      s1_user_q <= w_user_q;
      s1_last_q <= w_last_q;
      s1_ok_q   <= w_ok_q;
    end
  end

  // ---- stage 2: merge (ten exchanges); the median ends in q[4]
  logic [8:0][DATA_W-1:0] q;
  always_comb begin : merge
    q = s1_q;
    {q[3], q[0]} = mm(q[0], q[3]); {q[8], q[5]} = mm(q[5], q[8]); {q[7], q[4]} = mm(q[4], q[7]);
    {q[6], q[3]} = mm(q[3], q[6]); {q[4], q[1]} = mm(q[1], q[4]); {q[5], q[2]} = mm(q[2], q[5]);
    {q[7], q[4]} = mm(q[4], q[7]); {q[2], q[4]} = mm(q[4], q[2]); {q[4], q[6]} = mm(q[6], q[4]);
    {q[2], q[4]} = mm(q[4], q[2]);
  end

  always_ff @(posedge clk) begin
    if (adv) begin
      o_data_q <= s1_ok_q ? q[4] : '0;
      o_user_q <= s1_user_q;
      o_last_q <= s1_last_q;
    end
  end

  // ---- output register slice
  logic [DATA_W+1:0] skid_out;

  tarmac_skid_buffer #(
    .DATA_W (DATA_W + 2)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({o_user_q, o_last_q, o_data_q}),
    .s_axis_tvalid (o_valid_q),
    .s_axis_tready (skid_ready),
    .m_axis_tdata  (skid_out),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign {m_axis_tuser, m_axis_tlast, m_axis_tdata} = skid_out;

endmodule

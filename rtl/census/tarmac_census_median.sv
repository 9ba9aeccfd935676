// SPDX-License-Identifier: Apache-2.0
// 3x3 median post-filter of a disparity stream (the noise clean-up of thesis Fig. 5.24).
//
// For stream pixel (x, y) the output is the median of the 3x3 block whose newest pixel is
// (x, y) (so centred on (x-1, y-1)), or 0 when the block does not lie inside the frame
// (x < 2 or y < 2). Window columns come from tarmac_line_buffer (3 lines). Paeth's
// 19-exchange selection network, one exchange level per clock (nine levels).
// Latency: line buffer (3) + window (1) + 9 = 13 clocks to the output slice; one pixel per clock.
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
  logic [8:0]          lv_valid_q;  // the nine exchange levels
  logic                o_valid_q, o_user_q, o_last_q;
  logic [DATA_W-1:0]   o_data_q;
  logic                skid_ready;

  assign adv = !o_valid_q || skid_ready;
  assign col = lb_user ? '0 : xnext_q;

  always_ff @(posedge clk) begin
    if (rst) begin
      xnext_q    <= '0;
      w_valid_q  <= 1'b0;
      lv_valid_q <= '0;
    end else if (adv) begin
      w_valid_q  <= lb_valid;
      lv_valid_q <= {lv_valid_q[7:0], w_valid_q};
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

  // ---- Paeth's network, one exchange level per clock (nine levels: three sort the columns,
  // six merge; the median ends in element 4). Exchange (lo, hi) puts the smaller sample in
  // lo and the larger in hi. The last level also applies the frame border.
  localparam int NL = 9;

  // exchange k (0 .. 2) of level l as {lo, hi}; 15 = none
  function automatic logic [7:0] xchg(input int l, input int k);
    logic [23:0] t;
    case (l)
      0, 2:    t = {4'd1, 4'd2, 4'd4, 4'd5, 4'd7, 4'd8};
      1:       t = {4'd0, 4'd1, 4'd3, 4'd4, 4'd6, 4'd7};
      3:       t = {4'd0, 4'd3, 4'd5, 4'd8, 4'd4, 4'd7};
      4:       t = {4'd3, 4'd6, 4'd1, 4'd4, 4'd2, 4'd5};
      5:       t = {4'd4, 4'd7, 8'hff, 8'hff};
      6, 8:    t = {4'd4, 4'd2, 8'hff, 8'hff};
      default: t = {4'd6, 4'd4, 8'hff, 8'hff};  // level 7
    endcase
    xchg = t[8*(2-k) +: 8];
  endfunction

  // the partner of element i at level l (15: none) and whether i takes the smaller sample
  function automatic logic [4:0] role(input int l, input int i);
    logic [7:0] e;
    role = {1'b0, 4'd15};
    for (int k = 0; k < 3; k++) begin
      e = xchg(l, k);
      if (e != 8'hff && int'(e[7:4]) == i) role = {1'b1, e[3:0]};
      if (e != 8'hff && int'(e[3:0]) == i) role = {1'b0, e[7:4]};
    end
  endfunction

  logic [9*DATA_W-1:0] p0;
  for (genvar c = 0; c < 3; c++) begin : gen_p0c
    for (genvar r = 0; r < 3; r++) begin : gen_p0r
      assign p0[DATA_W*(3*c+r) +: DATA_W] = win_q[c][DATA_W*r +: DATA_W];
    end
  end

  for (genvar l = 0; l < NL; l++) begin : gen_lvl
    logic [9*DATA_W-1:0] in, nx, q;
    logic                in_user, in_last, in_ok, user_q, last_q, ok_q;
    if (l == 0) begin : gen_first
      assign in      = p0;
      assign in_user = w_user_q;
      assign in_last = w_last_q;
      assign in_ok   = w_ok_q;
    end else begin : gen_next
      assign in      = gen_lvl[l-1].q;
      assign in_user = gen_lvl[l-1].user_q;
      assign in_last = gen_lvl[l-1].last_q;
      assign in_ok   = gen_lvl[l-1].ok_q;
    end
    for (genvar i = 0; i < 9; i++) begin : gen_el
      localparam logic [4:0] R = role(l, i);
      localparam int         P = int'(R[3:0]);
      logic [DATA_W-1:0] a;
      assign a = in[DATA_W*i +: DATA_W];
      if (P == 15) begin : gen_pass
        assign nx[DATA_W*i +: DATA_W] = a;
      end else if (R[4]) begin : gen_lo
        logic [DATA_W-1:0] b;
        assign b = in[DATA_W*P +: DATA_W];
        assign nx[DATA_W*i +: DATA_W] = (b < a) ? b : a;
      end else begin : gen_hi
        logic [DATA_W-1:0] b;
        assign b = in[DATA_W*P +: DATA_W];
        assign nx[DATA_W*i +: DATA_W] = (a < b) ? b : a;
      end
    end
    always_ff @(posedge clk) begin
      if (adv) begin
        q      <= nx;
        user_q <= in_user;
        last_q <= in_last;
        ok_q   <= in_ok;
      end
    end
  end

  assign o_valid_q = lv_valid_q[NL-1];
  assign o_data_q = gen_lvl[NL-1].ok_q ? gen_lvl[NL-1].q[DATA_W*4 +: DATA_W] : '0;
  assign o_user_q = gen_lvl[NL-1].user_q;
  assign o_last_q = gen_lvl[NL-1].last_q;
  // only the median (element 4) of the last level is used
  logic unused_lvl;
  assign unused_lvl = ^gen_lvl[NL-1].q;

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

// SPDX-License-Identifier: Apache-2.0
// Pipelined arg-min tree: the smallest of N costs and its index, ties to the lower index.
//
// A register after every comparison level (log2(N) clocks, all enabled by `en`): one
// compare of COST_W bits and one 2:1 selection per clock, so the tree is never the long
// path at 150 MHz. Each candidate may carry a payload `pay` (e.g. its neighbours' costs)
// that travels with it and comes out as the winner's. The side-band word `side` is
// delayed with the tree, so the caller keeps other data in step. At each node the right
// (higher-index) candidate wins only when it is strictly smaller: the result is the lowest
// index among the minima, as the model's min of (cost << 8 | d) gives.
module tarmac_census_tree #(
  parameter int N      = 64,  // candidates, a power of two >= 2
  parameter int COST_W = 7,   // cost width
  parameter int PAY_W  = 1,   // payload width per candidate
  parameter int SIDE_W = 1    // side-band width (delayed with the tree)
) (
  input  logic                    clk,
  input  logic                    en,          // the pipeline advances
  input  logic [N*COST_W-1:0]     costs,       // candidate i at [COST_W*i +: COST_W]
  input  logic [N*PAY_W-1:0]      pay,         // candidate i's payload at [PAY_W*i +: PAY_W]
  input  logic [SIDE_W-1:0]       side,
  output logic [COST_W-1:0]       best_cost,
  output logic [$clog2(N)-1:0]    best_idx,
  output logic [PAY_W-1:0]        best_pay,
  output logic [SIDE_W-1:0]       side_out
);

  localparam int LEVELS = $clog2(N);
  localparam int IW     = (LEVELS > 0) ? LEVELS : 1;
  localparam int EW     = PAY_W + COST_W + IW;  // one candidate: {payload, index, cost}

  if (N < 2 || (N & (N - 1)) != 0) begin : gen_bad_n
    $fatal(1, "tarmac_census_tree: N must be a power of two >= 2 (got %0d)", N);
  end

  // Level l holds N >> l candidates, packed flat: candidate i at [EW*i +: EW]. Each level is
  // its own signal in its generate block (one array of all levels looks like a combinational
  // loop to Verilator).
  logic [N*EW-1:0] lv0;
  for (genvar i = 0; i < N; i++) begin : gen_in
    assign lv0[EW*i +: EW] = {pay[PAY_W*i +: PAY_W], IW'(i), costs[COST_W*i +: COST_W]};
  end

  for (genvar l = 1; l <= LEVELS; l++) begin : gen_level
    localparam int M = N >> l;
    logic [2*M*EW-1:0] in;
    logic [SIDE_W-1:0] in_sd;
    logic [M*EW-1:0]   nd, o;
    logic [SIDE_W-1:0] o_sd;
    if (l == 1) begin : gen_first
      assign in    = lv0;
      assign in_sd = side;
    end else begin : gen_next
      assign in    = gen_level[l-1].o;
      assign in_sd = gen_level[l-1].o_sd;
    end
    for (genvar i = 0; i < M; i++) begin : gen_node
      logic [EW-1:0] a, b;
      assign a = in[EW*(2*i) +: EW];
      assign b = in[EW*(2*i+1) +: EW];
      assign nd[EW*i +: EW] = (b[COST_W-1:0] < a[COST_W-1:0]) ? b : a;
    end
    logic [M*EW-1:0]   nd_q;
    logic [SIDE_W-1:0] sd_q;
    always_ff @(posedge clk) begin
      if (en) begin
        nd_q <= nd;
        sd_q <= in_sd;
      end
    end
    assign o    = nd_q;
    assign o_sd = sd_q;
  end

  assign best_cost = gen_level[LEVELS].o[COST_W-1:0];
  assign best_idx  = gen_level[LEVELS].o[COST_W +: IW];
  assign best_pay  = gen_level[LEVELS].o[EW-1 -: PAY_W];
  assign side_out  = gen_level[LEVELS].o_sd;

endmodule

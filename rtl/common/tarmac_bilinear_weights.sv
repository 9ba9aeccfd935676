// SPDX-License-Identifier: Apache-2.0
// Bilinear weights (thesis eq. 2.4-2.7) from the two fractions, in four-bank order.
//
// With ONE = 2^FRAC_W: S = (ONE-fx)(ONE-fy), T = (ONE-fx)fy, U = fx(ONE-fy), V = fx fy, the
// weights of the neighbours A = (x0, y0), B = (x0, y0+1), C = (x0+1, y0), D = (x0+1, y0+1);
// S + T + U + V = ONE^2. All four come from the one product V (U = ONE fx - V, T = ONE fy - V,
// S = ONE^2 - ONE fx - ONE fy + V): one FRAC_W x FRAC_W multiplier instead of four.
//
// Output order: w[k] belongs to the neighbour in row parity k/2 and column parity k%2, where
// A sits at parities (par_r, par_c). A core that reads the four neighbours from four RAM banks
// split by (row parity, column parity) feeds bank k with w[k] and needs no data multiplexer
// after its RAMs; with par_r = par_c = 0 the order is simply A, C, B, D.
//
// Latency 2 clocks (V registered, then the four weights), both stages load on `en`.
// Model: tarmac.models.bilinear.bilinear_weights.
module tarmac_bilinear_weights #(
  parameter int FRAC_W = 6              // fraction bits per axis (remap word: 6)
) (
  input  logic                    clk,
  input  logic                    en,   // advance
  input  logic [FRAC_W-1:0]       fx,
  input  logic [FRAC_W-1:0]       fy,
  input  logic                    par_r,  // row parity of A
  input  logic                    par_c,  // column parity of A
  output logic [3:0][2*FRAC_W:0]  w       // weights, bank order, each 0 .. ONE^2
);

  localparam int WW = 2 * FRAC_W + 1;  // ONE^2 needs 2*FRAC_W + 1 bits

  if (FRAC_W < 1 || FRAC_W > 15) begin : gen_bad_frac_w
    $fatal(1, "tarmac_bilinear_weights: FRAC_W must be within 1..15 (got %0d)", FRAC_W);
  end

  logic [FRAC_W-1:0]   fx_q, fy_q;
  logic [2*FRAC_W-1:0] v_q;          // V = fx*fy
  logic                pr_q, pc_q;
  logic [WW-1:0]       w_s, w_t, w_u, w_v;

  always_ff @(posedge clk) begin
    if (en) begin
      fx_q <= fx;
      fy_q <= fy;
      v_q  <= (2*FRAC_W)'(fx) * (2*FRAC_W)'(fy);
      pr_q <= par_r;
      pc_q <= par_c;
    end
  end

  assign w_v = WW'(v_q);
  assign w_u = {1'b0, fx_q, FRAC_W'(0)} - w_v;
  assign w_t = {1'b0, fy_q, FRAC_W'(0)} - w_v;
  assign w_s = (WW'(1) << (2 * FRAC_W)) - {1'b0, fx_q, FRAC_W'(0)} - {1'b0, fy_q, FRAC_W'(0)} + w_v;

  always_ff @(posedge clk) begin
    if (en) begin
      for (int k = 0; k < 4; k++) begin
        // bank k = {r, c}: top row when r is A's row parity, left column when c is A's
        if ((k / 2 == 32'(pr_q)) && (k % 2 == 32'(pc_q))) begin
          w[k] <= w_s;  // A
        end else if (k % 2 == 32'(pc_q)) begin
          w[k] <= w_t;  // B: lower row, same column
        end else if (k / 2 == 32'(pr_q)) begin
          w[k] <= w_u;  // C: same row, right column
        end else begin
          w[k] <= w_v;  // D
        end
      end
    end
  end

endmodule

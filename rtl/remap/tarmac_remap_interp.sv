// SPDX-License-Identifier: Apache-2.0
// tarmac_remap interpolation: border rule, weights, and the bilinear sum (datasheet
// "Arithmetic", thesis eq. 2.3-2.7), alongside the bank reads.
//
// q1 -> q2 -> q3: the border rule (fx := 0 at x0 = W-1, fy := 0 at y0 = H-1) and the four
// weights in bank order (tarmac_bilinear_weights), so bank k's word needs no multiplexer;
// q4 .. q7: the weights wait for the bank words (the RAM latency); q8 .. q11: the products,
// sums and rounding of tarmac_bilinear, or the frame's fill. Every stage loads on `adv`.
module tarmac_remap_interp #(
  parameter int DATA_W = 8
) (
  input  logic                   clk,
  input  logic                   adv,

  input  logic [5:0]             q1_fx,
  input  logic [5:0]             q1_fy,
  input  logic                   q1_xb,      // no right neighbour
  input  logic                   q1_yb,      // no lower neighbour
  input  logic                   q1_pr,      // row parity of A (its buffer slot)
  input  logic                   q1_pc,      // column parity of A

  input  logic [3:0][DATA_W-1:0] q7_d,       // bank words
  input  logic                   q7_fill,
  input  logic [DATA_W-1:0]      fill_data,  // fill of the pixel in q10 (see tarmac_bilinear)
  output logic [DATA_W-1:0]      q11_pix
);

  localparam int NCH = DATA_W / 8;  // 8-bit channels, each interpolated alone

  logic [5:0]       fx_e, fy_e;
  logic [3:0][12:0] q3_w, q7_w;

  assign fx_e = q1_xb ? 6'd0 : q1_fx;   // border: no right neighbour (replicate)
  assign fy_e = q1_yb ? 6'd0 : q1_fy;   // border: no lower neighbour

  tarmac_bilinear_weights #(
    .FRAC_W (6)
  ) u_weights (
    .clk   (clk),
    .en    (adv),
    .fx    (fx_e),
    .fy    (fy_e),
    .par_r (q1_pr),
    .par_c (q1_pc),
    .w     (q3_w)
  );

  // The bank reads take q3 -> q7: the weights wait alongside.
  tarmac_delay #(
    .DATA_W (4 * 13),
    .DEPTH  (4)
  ) u_w_delay (
    .clk (clk),
    .rst (1'b0),
    .en  (adv),
    .d   (q3_w),
    .q   (q7_w)
  );

  tarmac_bilinear #(
    .NCH    (NCH),
    .CH_W   (8),
    .FRAC_W (6)
  ) u_bilinear (
    .clk       (clk),
    .en        (adv),
    .d         (q7_d),
    .w         (q7_w),
    .s_fill    (q7_fill),
    .fill_data (fill_data),
    .p         (q11_pix)
  );

endmodule

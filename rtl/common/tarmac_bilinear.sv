// SPDX-License-Identifier: Apache-2.0
// Bilinear interpolator datapath (thesis eq. 2.3): four neighbours and their weights in,
// P = (sum_k d_k w_k + ONE^2/2) >> 2*FRAC_W out, per CH_W-bit channel, or a fill value.
//
// Weights come from tarmac_bilinear_weights (any order, as long as w[k] goes with d[k]); they
// sum to ONE^2 = 2^(2*FRAC_W), so P never exceeds the largest neighbour and needs no
// saturation. Rounding is half up; its bias rides in the second pair sum (no extra adder).
//
// Pipeline, every stage loading on `en`: 1 input registers (placed next to the multipliers:
// each channel has its own copy of the weights), 2 products (one DSP per neighbour and
// channel), 3 pair sums, 4 result. Latency 4. `s_fill` travels with its beat; `fill_data` is
// read in the clock the result register loads that beat (a per-frame setting may therefore
// be looked up from a tag carried 3 stages: the remap core does).
// Model: tarmac.models.bilinear.bilinear.
module tarmac_bilinear #(
  parameter int NCH    = 1,  // channels (each interpolated alone with the same weights)
  parameter int CH_W   = 8,  // bits per channel
  parameter int FRAC_W = 6   // fraction bits per axis: weights have 2*FRAC_W + 1 bits
) (
  input  logic                       clk,
  input  logic                       en,         // advance
  input  logic [3:0][NCH*CH_W-1:0]   d,          // neighbours, channel c in bits c*CH_W +: CH_W
  input  logic [3:0][2*FRAC_W:0]     w,          // weight of each neighbour
  input  logic                       s_fill,     // output fill_data instead of this beat's P
  input  logic [NCH*CH_W-1:0]        fill_data,  // see header: read at the last stage
  output logic [NCH*CH_W-1:0]        p
);

  localparam int WW = 2 * FRAC_W + 1;      // weight
  localparam int PW = CH_W + WW;           // product
  localparam int SW = PW + 1;              // pair sum (+ rounding bias: still fits)

  if (NCH < 1 || CH_W < 1 || FRAC_W < 1 || FRAC_W > 15) begin : gen_bad_param
    $fatal(1, "tarmac_bilinear: need NCH >= 1, CH_W >= 1, FRAC_W within 1..15 (got %0d, %0d, %0d)",
           NCH, CH_W, FRAC_W);
  end

  logic fill_1, fill_2, fill_3;  // s_fill in stages 1..3

  always_ff @(posedge clk) begin
    if (en) begin
      fill_1 <= s_fill;
      fill_2 <= fill_1;
      fill_3 <= fill_2;
    end
  end

  for (genvar ch = 0; ch < NCH; ch++) begin : gen_ch
    logic [CH_W-1:0] d_1 [4];  // unpacked: Yosys cannot size packed arrays declared here
    logic [WW-1:0]   w_1 [4];
    logic [PW-1:0]   p_2 [4];
    logic [SW-1:0]   s_3 [2];

    always_ff @(posedge clk) begin
      if (en) begin
        for (int k = 0; k < 4; k++) begin
          d_1[k] <= d[k][CH_W*ch +: CH_W];
          w_1[k] <= w[k];
          p_2[k] <= PW'(d_1[k]) * PW'(w_1[k]);
        end
        s_3[0] <= SW'(p_2[0]) + SW'(p_2[1]);
        s_3[1] <= SW'(p_2[2]) + SW'(p_2[3]) + SW'(tarmac_round_pkg::round_bias(2 * FRAC_W));
        p[CH_W*ch +: CH_W] <= fill_3 ? fill_data[CH_W*ch +: CH_W]
                                     : CH_W'((s_3[0] + s_3[1]) >> (2 * FRAC_W));
      end
    end
  end

endmodule

// SPDX-License-Identifier: Apache-2.0
// Synthesis-flow test fixture: a registered 16x16 multiply through a submodule (one DSP each).
module tarmac_fixture_mac (
  input  logic        clk,
  input  logic [15:0] a,
  input  logic [15:0] b,
  output logic [31:0] p
);

  logic [15:0] a_q, b_q;

  always_ff @(posedge clk) begin
    a_q <= a;
    b_q <= b;
  end

  tarmac_fixture_mul u_mul (
    .clk(clk),
    .a  (a_q),
    .b  (b_q),
    .p  (p)
  );

endmodule

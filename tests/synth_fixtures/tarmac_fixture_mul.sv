// SPDX-License-Identifier: Apache-2.0
// Synthesis-flow test fixture: registered unsigned 16x16 product (used by tarmac_fixture_mac).
module tarmac_fixture_mul (
  input  logic        clk,
  input  logic [15:0] a,
  input  logic [15:0] b,
  output logic [31:0] p
);

  always_ff @(posedge clk) begin
    p <= a * b;
  end

endmodule

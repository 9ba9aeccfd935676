// SPDX-License-Identifier: Apache-2.0
// Synthesis-flow test fixture: a two-stage register pipeline (exactly 2*DATA_W flip-flops).
module tarmac_fixture_pipe2 #(
  parameter int DATA_W = 8  // payload width
) (
  input  logic              clk,
  input  logic [DATA_W-1:0] d,
  output logic [DATA_W-1:0] q
);

  logic [DATA_W-1:0] stage_q;

  always_ff @(posedge clk) begin
    stage_q <= d;
    q       <= stage_q;
  end

endmodule

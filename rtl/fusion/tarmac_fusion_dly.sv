// SPDX-License-Identifier: Apache-2.0
// Delay line in distributed RAM for the fusion pipeline's carried fields: DEPTH enabled clocks.
//
// Behaves as DEPTH registers in a row that all load on `en` (q is the last one), but holds the
// words in a 16-entry RAM with an asynchronous read (ECP5 TRELLIS_DPR16X4, Virtex-6 LUT RAM)
// instead of DEPTH x DATA_W flip-flops: each enabled clock writes d at the write pointer `wa`
// (which the caller advances by one on every `en`, one pointer shared by all its delay lines);
// q reads the word written DEPTH - 1 enabled clocks before the last one, at `wa` minus DEPTH.
// Nothing of the middle stages can be tapped. Like an unreset register row the words hold
// whatever the RAM held until DEPTH words have been written (callers carry validity
// separately).
module tarmac_fusion_dly #(
  parameter int DATA_W = 8,
  parameter int DEPTH  = 4   // 1..16
) (
  input  logic              clk,
  input  logic              en,
  input  logic [3:0]        wa,  // write pointer: +1 on every en
  input  logic [DATA_W-1:0] d,
  output logic [DATA_W-1:0] q
);

  if (DEPTH < 1 || DEPTH > 16) begin : gen_bad_depth
    $fatal(1, "tarmac_fusion_dly: DEPTH must be 1..16 (got %0d)", DEPTH);
  end

  logic [DATA_W-1:0] mem_q [16];

  always_ff @(posedge clk) begin
    if (en) mem_q[wa] <= d;
  end
  assign q = mem_q[wa - 4'(DEPTH)];

endmodule

// SPDX-License-Identifier: Apache-2.0
// Rounding helpers for fixed-point datapaths: round half up on a right shift, saturation.
//
// Functions on 64-bit words: callers zero- (or sign-) extend their operand and truncate the
// result to their own width; synthesis trims the unused upper bits (Yosys wreduce, Verilator
// constant widths), so the helper costs what the written-out expression would.
// Model: tarmac.models.fixed (round_shift, round_bias, saturate_u, saturate_s).
package tarmac_round_pkg;

  // The bias that makes a right shift by `sh` round half up: 2^(sh-1), 0 for sh = 0.
  // A pipeline can add it early (in a partial sum) and shift later, saving an adder.
  function automatic logic [63:0] round_bias(input int sh);
    round_bias = (sh > 0) ? (64'd1 << (sh - 1)) : 64'd0;
  endfunction

  // floor((x + 2^(sh-1)) / 2^sh) for an unsigned x: round half up.
  function automatic logic [63:0] round_shift_u(input logic [63:0] x, input int sh);
    round_shift_u = (x + round_bias(sh)) >> sh;
  endfunction

  // floor((x + 2^(sh-1)) / 2^sh) for a signed x (half up, towards +infinity: -2.5 -> -2).
  function automatic logic signed [63:0] round_shift_s(input logic signed [63:0] x,
                                                        input int sh);
    round_shift_s = (x + signed'(round_bias(sh))) >>> sh;
  endfunction

  // min(x, 2^bits - 1) for an unsigned x (bits 1..63).
  function automatic logic [63:0] saturate_u(input logic [63:0] x, input int bits);
    logic [63:0] hi;
    hi = (64'd1 << bits) - 64'd1;
    saturate_u = (x > hi) ? hi : x;
  endfunction

  // x clamped to -2^(bits-1) .. 2^(bits-1) - 1 for a signed x (bits 2..63).
  function automatic logic signed [63:0] saturate_s(input logic signed [63:0] x,
                                                     input int bits);
    logic signed [63:0] hi, lo;
    hi = signed'((64'd1 << (bits - 1)) - 64'd1);
    lo = -hi - 64'sd1;
    saturate_s = (x > hi) ? hi : (x < lo) ? lo : x;
  endfunction

endpackage

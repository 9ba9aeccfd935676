// SPDX-License-Identifier: Apache-2.0
// Delay line for a pipeline's side-band signals (valid, flags, tags): DEPTH registers.
//
// The line moves only in clocks with `en` high, so it stays aligned with a stalled pipeline
// whose stages all load on the same enable. RESET = 1 clears every stage on `rst` (for
// valid bits); RESET = 0 leaves the registers without reset (data: cheaper, and SRL-able
// on Xilinx when nothing taps the middle stages).
module tarmac_delay #(
  parameter int DATA_W = 1,   // width of the delayed word
  parameter int DEPTH  = 1,   // clocks (enabled ones) from d to q; 0 = a wire
  parameter bit RESET  = 1'b0 // 1: stages reset to 0 on rst
) (
  input  logic              clk,
  input  logic              rst,  // synchronous, active high; used only with RESET = 1
  input  logic              en,   // advance the line this clock
  input  logic [DATA_W-1:0] d,
  output logic [DATA_W-1:0] q
);

  if (DATA_W < 1) begin : gen_bad_data_w
    $fatal(1, "tarmac_delay: DATA_W must be >= 1 (got %0d)", DATA_W);
  end
  if (DEPTH < 0) begin : gen_bad_depth
    $fatal(1, "tarmac_delay: DEPTH must be >= 0 (got %0d)", DEPTH);
  end

  // Flat, and declared outside the generate blocks: Yosys cannot size packed arrays there.
  localparam int NS = (DEPTH > 0) ? DEPTH : 1;
  logic [NS*DATA_W-1:0] stage_q;  // stage i in bits i*DATA_W +: DATA_W

  if (DEPTH == 0) begin : gen_wire
    assign q = d;
    logic unused;  // clk, rst, en and the stage are unused by definition
    assign unused = ^{clk, rst, en, stage_q};
    assign stage_q = '0;
  end else begin : gen_line
    if (RESET) begin : gen_rst
      always_ff @(posedge clk) begin
        if (rst) begin
          stage_q <= '0;
        end else if (en) begin
          stage_q <= (NS*DATA_W)'({stage_q, d});  // shift by one stage, oldest out
        end
      end
    end else begin : gen_norst
      always_ff @(posedge clk) begin
        if (en) begin
          stage_q <= (NS*DATA_W)'({stage_q, d});  // shift by one stage, oldest out
        end
      end
      logic unused;
      assign unused = rst;
    end

    assign q = stage_q[NS*DATA_W-1 -: DATA_W];
  end

endmodule

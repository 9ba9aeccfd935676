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

  if (DEPTH == 0) begin : gen_wire
    assign q = d;
    // rst, en are unused here by definition
    logic unused;
    assign unused = ^{rst, en};
  end else begin : gen_line
    logic [DEPTH-1:0][DATA_W-1:0] stage_q;

    if (RESET) begin : gen_rst
      always_ff @(posedge clk) begin
        if (rst) begin
          stage_q <= '0;
        end else if (en) begin
          stage_q[0] <= d;
          for (int i = 1; i < DEPTH; i++) begin
            stage_q[i] <= stage_q[i-1];
          end
        end
      end
    end else begin : gen_norst
      always_ff @(posedge clk) begin
        if (en) begin
          stage_q[0] <= d;
          for (int i = 1; i < DEPTH; i++) begin
            stage_q[i] <= stage_q[i-1];
          end
        end
      end
      logic unused;
      assign unused = rst;
    end

    assign q = stage_q[DEPTH-1];
  end

endmodule

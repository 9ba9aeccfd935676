// SPDX-License-Identifier: Apache-2.0
// A part of the top that a fast-path build holds in its reset (rtl/sart/tarmac_sart_top.sv,
// src/tarmac/sart/host.py): with HOLD = 0, gclk is clk; with HOLD = 1, gclk ticks only while rst
// is high, so the part takes its reset and keeps it, and Verilator no longer evaluates it on
// every clock. That is only equivalent while nothing ever enters the part: `beat` is whatever
// would (a push, a valid input beat), and the run stops if it comes after the reset (%m names
// the instance: u_ipm_clk, u_search_clk).
module tarmac_sart_hold_clk #(
    parameter bit HOLD = 1'b0
) (
    input  logic clk,
    /* verilator lint_off UNUSEDSIGNAL */  // HOLD = 0 reads neither
    input  logic rst,
    input  logic beat,
    /* verilator lint_on UNUSEDSIGNAL */
    output logic gclk
);
  if (!HOLD) begin : g_free
    assign gclk = clk;
  end else begin : g_held
    assign gclk = clk && rst;
    always_ff @(posedge clk) begin
      if (!rst && beat)
        $fatal(1, "%m: this fast-path build holds the part in reset, but a beat for it came");
    end
  end
endmodule

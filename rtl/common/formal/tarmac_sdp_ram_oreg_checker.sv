// SPDX-License-Identifier: Apache-2.0
// Read contract of tarmac_sdp_ram_oreg, bound into every instance (tarmac_sdp_ram_oreg.formal.yaml).
//
// At an edge with rd_en the read latch takes the word last written to rd_addr; at an edge
// with out_en the output register takes the latch; rd_data is the output register. A read
// colliding with a write is unknown (the collision rule is waived) and not checked. The
// portable (inferred) branch is the one proven; the vendor primitives are compared with it by
// tests/test_sdp_ram_oreg_synth.py.
module tarmac_sdp_ram_oreg_checker #(
  parameter int DATA_W = 8,      // as the bound instance
  parameter int DEPTH  = 2048,
  parameter int ADDR_W = $clog2(DEPTH)
) (
  input logic              clk,
  input logic              wr_en,
  input logic [ADDR_W-1:0] wr_addr,
  input logic [DATA_W-1:0] wr_data,
  input logic              rd_en,
  input logic [ADDR_W-1:0] rd_addr,
  input logic              out_en,
  input logic [DATA_W-1:0] rd_data,
  input logic [DATA_W-1:0] f_lat,
  /* verilator lint_off UNUSEDSIGNAL */  // read by the proof-only array invariant
  input logic [DATA_W-1:0] f_mem [DEPTH]
  /* verilator lint_on UNUSEDSIGNAL */
);

  localparam int IdxW = $clog2(DEPTH);

  logic [DATA_W-1:0] f_shadow_q [DEPTH];
  logic [DEPTH-1:0]  f_known_q;
  logic [DATA_W-1:0] f_lat_q, f_out_q;
  logic              f_lat_known_q, f_out_known_q;
  logic [IdxW-1:0]   wr_idx, rd_idx;

  // A RAM of more than 8192 words makes this fill a wide replication, which is what it is.
  /* verilator lint_off WIDTHCONCAT */
  initial f_known_q = '0;
  /* verilator lint_on WIDTHCONCAT */
  initial f_lat_known_q = 1'b0;
  initial f_out_known_q = 1'b0;

  assign wr_idx = wr_addr[IdxW-1:0];
  assign rd_idx = rd_addr[IdxW-1:0];

  always_ff @(posedge clk) begin
    if (wr_en && 32'(wr_idx) < DEPTH) begin
      f_shadow_q[wr_idx] <= wr_data;
      f_known_q[wr_idx]  <= 1'b1;
    end
    if (rd_en) begin
      f_lat_q       <= f_shadow_q[rd_idx];
      f_lat_known_q <= 32'(rd_idx) < DEPTH && f_known_q[rd_idx] && !(wr_en && wr_idx == rd_idx);
    end
    if (out_en) begin
      f_out_q       <= f_lat_q;
      f_out_known_q <= f_lat_known_q;
    end
  end

  // One assertion over the whole array (a labelled assertion inside a loop would repeat its name).
  // Proofs only: a loop over every word in every clock would slow a simulation of remap's
  // 128 sub-RAMs down by orders of magnitude, and the invariant is a proof aid.
`ifdef FORMAL
  logic f_array_ok;
  always_comb begin
    f_array_ok = 1'b1;
    for (int a = 0; a < DEPTH; a++) begin
      if (f_known_q[a] && f_mem[a] != f_shadow_q[a]) begin
        f_array_ok = 1'b0;
      end
    end
  end
`endif

  always_ff @(posedge clk) begin
    ram_read: assert (!f_out_known_q || rd_data == f_out_q);
`ifndef TARMAC_FORMAL_NO_INV
    inv_latch: assert (!f_lat_known_q || f_lat == f_lat_q);
`endif
`ifdef FORMAL
`ifndef TARMAC_FORMAL_NO_INV
    inv_array: assert (f_array_ok);
`endif
`endif
  end

endmodule

// SPDX-License-Identifier: Apache-2.0
// Read contract of tarmac_sdp_ram, bound into every instance (tarmac_sdp_ram.formal.yaml).
//
// No stream port here: the block's promise is that rd_data shows, one clock after rd_en, the
// word last written to rd_addr, the old word when the write lands in the same clock
// (read-first), and holds while rd_en is low. Where RW_CHECK = 0 waives the collision rule
// the colliding read is unknown (simulation poisons it) and not checked. A shadow copy of
// every word written (DEPTH is small in a proof; in simulation it is the RAM's size again)
// gives the expected word; a word never written, or read beyond DEPTH, is unknown.
module tarmac_sdp_ram_checker #(
  parameter int DATA_W   = 8,      // as the bound instance
  parameter int DEPTH    = 1024,
  parameter int ADDR_W   = $clog2(DEPTH),
  parameter bit RW_CHECK = 1'b1
) (
  input logic              clk,
  input logic              wr_en,
  input logic [ADDR_W-1:0] wr_addr,
  input logic [DATA_W-1:0] wr_data,
  input logic              rd_en,
  input logic [ADDR_W-1:0] rd_addr,
  input logic [DATA_W-1:0] rd_data,
  /* verilator lint_off UNUSEDSIGNAL */  // read by the proof-only array invariant
  input logic [DATA_W-1:0] f_mem [DEPTH]
  /* verilator lint_on UNUSEDSIGNAL */
);

  localparam int IdxW = $clog2(DEPTH);

  logic [DATA_W-1:0] f_shadow_q [DEPTH];
  logic [DEPTH-1:0]  f_known_q;
  logic [DATA_W-1:0] f_exp_q;
  logic              f_exp_known_q;
  logic [IdxW-1:0]   wr_idx, rd_idx;
  logic              collide;

  // A RAM of more than 8192 words makes this fill a wide replication, which is what it is.
  /* verilator lint_off WIDTHCONCAT */
  initial f_known_q = '0;      // nothing written at power-up
  /* verilator lint_on WIDTHCONCAT */
  initial f_exp_known_q = 1'b0;

  assign wr_idx  = wr_addr[IdxW-1:0];
  assign rd_idx  = rd_addr[IdxW-1:0];
  assign collide = wr_en && (wr_idx == rd_idx);

  always_ff @(posedge clk) begin
    if (wr_en && 32'(wr_idx) < DEPTH) begin
      f_shadow_q[wr_idx] <= wr_data;
      f_known_q[wr_idx]  <= 1'b1;
    end
    if (rd_en) begin
      f_exp_q       <= f_shadow_q[rd_idx];   // the word before this clock's write: read-first
      f_exp_known_q <= 32'(rd_idx) < DEPTH && f_known_q[rd_idx] && (RW_CHECK || !collide);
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
    ram_read: assert (!f_exp_known_q || rd_data == f_exp_q);
`ifdef FORMAL
`ifndef TARMAC_FORMAL_NO_INV
    inv_array: assert (f_array_ok);
`endif
`endif
  end

endmodule

// SPDX-License-Identifier: Apache-2.0
// Simple dual-port RAM: one write port, one registered read port, one clock; infers block RAM.
//
// Read latency is one clock: rd_data shows mem[rd_addr] one cycle after rd_en is high, and
// holds its value while rd_en is low (the output register is enabled by rd_en, which maps to
// the block RAM's output-register enable / clock enable).
//
// Read-during-write to the same address returns the OLD data (read-first). Both always_ff
// blocks sample the array before the non-blocking write lands, so simulation behaves this way,
// and Yosys maps a non-transparent read port onto RAMB18E1/RAMB36E1 (xc6v) and DP16KD (ECP5)
// natively. Callers that need the new data must bypass it themselves.
//
// RW_CHECK = 0 waives that rule for callers that never use the data of a read
// that collides with a write (the remap core: the row being written is never in reach). The
// array then carries Yosys's no_rw_check, which lets ECP5 use a bare DP16KD instead of a
// bypass register and multiplexer on the read path (measured: remap VGA 127 -> 151 MHz).
// Hardware may then return the old word or the new one; simulation returns neither but the
// inverse of the word being written, so a caller that does use such a read fails its
// bit-exact tests instead of passing on the simulator's luck.
//
// The array has no reset and no initial value (block RAM cannot be reset) unless HAS_INIT = 1:
// then it starts as INIT, word i in INIT[DATA_W*i +: DATA_W] (tables: tarmac_sdp_ram_oreg).
// rd_data is not reset either, so callers track validity separately.
module tarmac_sdp_ram #(
  parameter int DATA_W = 8,               // word width in bits
  parameter int DEPTH  = 1024,            // number of words (need not be a power of two)
  parameter int ADDR_W = $clog2(DEPTH),   // address width; derived, override only to widen
  parameter bit RW_CHECK = 1'b1,         // 1: a read colliding with a write returns the old word; 0: undefined (caller never uses it)
  parameter bit HAS_INIT = 1'b0,          // 1: the array starts as INIT
  /* verilator lint_off WIDTHCONCAT */    // (a '0 wider than Verilator's replication limit)
  parameter logic [DATA_W*DEPTH-1:0] INIT = '0
  /* verilator lint_on WIDTHCONCAT */
) (
  input  logic              clk,
  input  logic              wr_en,
  /* verilator lint_off UNUSEDSIGNAL */  // high address bits are unused when ADDR_W is widened
  input  logic [ADDR_W-1:0] wr_addr,
  input  logic [DATA_W-1:0] wr_data,
  input  logic              rd_en,
  input  logic [ADDR_W-1:0] rd_addr,
  /* verilator lint_on UNUSEDSIGNAL */
  output logic [DATA_W-1:0] rd_data
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_sdp_ram: DATA_W must be >= 1 (got %0d)", DATA_W);
  end
  if (DEPTH < 2) begin : gen_bad_depth
    $fatal(1, "tarmac_sdp_ram: DEPTH must be >= 2 (got %0d)", DEPTH);
  end
  if ((64'd1 << ADDR_W) < 64'(DEPTH)) begin : gen_bad_addr
    $fatal(1, "tarmac_sdp_ram: ADDR_W=%0d cannot address DEPTH=%0d words", ADDR_W, DEPTH);
  end

  localparam int IdxW = (DEPTH > 1) ? $clog2(DEPTH) : 1;  // bits that select a word

  logic [IdxW-1:0]   wr_idx, rd_idx;

  // A widened ADDR_W only adds high bits that are zero for every valid address.
  assign wr_idx = wr_addr[IdxW-1:0];
  assign rd_idx = rd_addr[IdxW-1:0];

  // The two alternatives differ only in the attribute on the array (attributes cannot be
  // parameterised); they share the block name, so the ports below reach either one.
  if (!RW_CHECK) begin : gen_mem
    (* no_rw_check *) logic [DATA_W-1:0] mem_q [DEPTH];
    if (HAS_INIT) begin : gen_init
      initial for (int i = 0; i < DEPTH; i++) mem_q[i] = INIT[DATA_W*i +: DATA_W];
    end
  end else begin : gen_mem
    logic [DATA_W-1:0] mem_q [DEPTH];
    if (HAS_INIT) begin : gen_init
      initial for (int i = 0; i < DEPTH; i++) mem_q[i] = INIT[DATA_W*i +: DATA_W];
    end
  end

  always_ff @(posedge clk) begin
    if (wr_en) begin
      gen_mem.mem_q[wr_idx] <= wr_data;
    end
  end

  always_ff @(posedge clk) begin
    if (rd_en) begin
      rd_data <= gen_mem.mem_q[rd_idx];
`ifndef SYNTHESIS
      if (!RW_CHECK && wr_en && wr_idx == rd_idx) begin
        rd_data <= ~wr_data;  // undefined in hardware: poison it (see the header)
      end
`endif
    end
  end

endmodule

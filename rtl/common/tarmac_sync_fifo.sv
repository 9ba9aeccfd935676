// SPDX-License-Identifier: Apache-2.0
// Synchronous first-word-fall-through FIFO with AXI-Stream handshakes, storage in tarmac_sdp_ram.
//
// Words are written into a simple dual-port RAM (block RAM for large DEPTH*DATA_W, LUT RAM or
// flip-flops for small ones: Yosys chooses) and prefetched into a two-word output queue, so
// m_axis_tdata/m_axis_tvalid come from registers and one word per clock flows when neither side stalls.
// s_axis_tready is a register (count of the next cycle < DEPTH); m_axis_tvalid is "output queue not empty",
// decoded from a register. No combinational path runs from m_axis_tready to s_axis_tready or back.
//
// count is the number of words held (RAM + in-flight read + output queue), 0 ... DEPTH; exactly
// DEPTH words are accepted while m_axis_tready stays low. Latency from s to m on an empty FIFO is
// three clocks (RAM write, RAM read, output register).
module tarmac_sync_fifo #(
  parameter int DATA_W = 8,   // word width in bits
  parameter int DEPTH  = 512  // capacity in words, >= 4 (the prefetch path holds up to 3 in flight)
) (
  input  logic                       clk,
  input  logic                       rst,      // synchronous, active high; empties the FIFO
  input  logic [DATA_W-1:0]          s_axis_tdata,
  input  logic                       s_axis_tvalid,
  output logic                       s_axis_tready,
  output logic [DATA_W-1:0]          m_axis_tdata,
  output logic                       m_axis_tvalid,
  input  logic                       m_axis_tready,
  output logic [$clog2(DEPTH+1)-1:0] count
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_sync_fifo: DATA_W must be >= 1 (got %0d)", DATA_W);
  end
  // Below 4 words the three words in flight in a steady stream would not fit, and throughput
  // would fall under one word per clock.
  if (DEPTH < 4) begin : gen_bad_depth
    $fatal(1, "tarmac_sync_fifo: DEPTH must be >= 4 (got %0d)", DEPTH);
  end

  localparam int AddrW  = $clog2(DEPTH);    // RAM address bits
  localparam int CountW = $clog2(DEPTH + 1);  // 0 ... DEPTH

  localparam logic [AddrW-1:0]  LastAddr = AddrW'(DEPTH - 1);
  localparam logic [CountW-1:0] DepthC   = CountW'(DEPTH);

  logic [AddrW-1:0]  wr_ptr_q, wr_ptr_d;
  logic [AddrW-1:0]  rd_ptr_q, rd_ptr_d;
  logic [CountW-1:0] ram_count_q, ram_count_d;  // words in the RAM not yet read
  logic [CountW-1:0] count_q, count_d;          // all words held
  logic              rd_pending_q;              // a RAM read was issued last cycle
  logic [1:0]        q_count_q, q_count_d;      // words in the output queue (0..2)
  logic [DATA_W-1:0] out0_q, out0_d;            // head of the queue (m_axis_tdata)
  logic [DATA_W-1:0] out1_q, out1_d;
  logic              ready_q;

  logic              push, pop, issue;
  logic [DATA_W-1:0] rd_data;
  logic [1:0]        q_after_pop;

  assign push = s_axis_tvalid && ready_q;
  assign pop  = (q_count_q != 2'd0) && m_axis_tready;

  // Issue a read only when its word is sure to find room in the queue next cycle:
  // after this cycle's pop and the arrival of the read in flight, at most one word may remain.
  always_comb begin
    logic [2:0] occupied;
    occupied = {1'b0, q_count_q} + {2'b00, rd_pending_q} - {2'b00, pop};
    issue = (ram_count_q != '0) && (occupied <= 3'd1);
  end

  // A read never meets a write to its address: a word is read only once it is in the RAM
  // (ram_count > 0), and the write pointer reaches the read pointer only when the RAM is full,
  // when s_axis_tready is low. So the read-first rule can be waived (no bypass after the RAM).
  tarmac_sdp_ram #(
    .DATA_W   (DATA_W),
    .DEPTH    (DEPTH),
    .RW_CHECK (1'b0)
  ) u_ram (
    .clk     (clk),
    .wr_en   (push),
    .wr_addr (wr_ptr_q),
    .wr_data (s_axis_tdata),
    .rd_en   (issue),
    .rd_addr (rd_ptr_q),
    .rd_data (rd_data)
  );

  always_comb begin
    wr_ptr_d    = wr_ptr_q;
    rd_ptr_d    = rd_ptr_q;
    out0_d      = out0_q;
    out1_d      = out1_q;
    q_after_pop = q_count_q;

    if (push) begin
      wr_ptr_d = (wr_ptr_q == LastAddr) ? '0 : wr_ptr_q + 1'b1;
    end
    if (issue) begin
      rd_ptr_d = (rd_ptr_q == LastAddr) ? '0 : rd_ptr_q + 1'b1;
    end

    if (pop) begin
      out0_d      = out1_q;
      q_after_pop = q_count_q - 2'd1;
    end
    q_count_d = q_after_pop;
    if (rd_pending_q) begin
      // The word read last cycle joins the tail of the queue.
      if (q_after_pop == 2'd0) begin
        out0_d = rd_data;
      end else begin
        out1_d = rd_data;
      end
      q_count_d = q_after_pop + 2'd1;
    end

    ram_count_d = ram_count_q + CountW'(push) - CountW'(issue);
    count_d     = count_q + CountW'(push) - CountW'(pop);
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      wr_ptr_q     <= '0;
      rd_ptr_q     <= '0;
      ram_count_q  <= '0;
      count_q      <= '0;
      rd_pending_q <= 1'b0;
      q_count_q    <= 2'd0;
      ready_q      <= 1'b0;
    end else begin
      wr_ptr_q     <= wr_ptr_d;
      rd_ptr_q     <= rd_ptr_d;
      ram_count_q  <= ram_count_d;
      count_q      <= count_d;
      rd_pending_q <= issue;
      q_count_q    <= q_count_d;
      ready_q      <= count_d < DepthC;
    end
  end

  always_ff @(posedge clk) begin
    out0_q <= out0_d;
    out1_q <= out1_d;
  end

  assign s_axis_tready = ready_q;
  assign m_axis_tvalid = q_count_q != 2'd0;
  assign m_axis_tdata  = out0_q;
  assign count   = count_q;

endmodule

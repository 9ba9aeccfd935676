// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_sync_fifo, bound into every instance (tarmac_sync_fifo.formal.yaml).
//
// The contract is on the ports: handshake rules on both, beats in = beats out + count,
// count <= DEPTH, order and payload of a tracked word, bounded response. The FIFO's registers
// (by name through the bind) and its RAM array (f_mem, connected explicitly) only feed the
// invariants that tell k-induction where a tracked word sits.
module tarmac_sync_fifo_checker #(
  parameter int DATA_W = 8,   // as the bound instance
  parameter int DEPTH  = 512
) (
  input logic                       clk,
  input logic                       rst,
  input logic [DATA_W-1:0]          s_axis_tdata,
  input logic                       s_axis_tvalid,
  input logic                       s_axis_tready,
  input logic [DATA_W-1:0]          m_axis_tdata,
  input logic                       m_axis_tvalid,
  input logic                       m_axis_tready,
  input logic [$clog2(DEPTH+1)-1:0] count,
  input logic [$clog2(DEPTH)-1:0]   wr_ptr_q,
  input logic [$clog2(DEPTH)-1:0]   rd_ptr_q,
  input logic [$clog2(DEPTH+1)-1:0] ram_count_q,
  input logic                       rd_pending_q,
  input logic [1:0]                 q_count_q,
  input logic [DATA_W-1:0]          out1_q,
  input logic [DATA_W-1:0]          rd_data,
  input logic [DATA_W-1:0]          f_mem [DEPTH]
);

  localparam int CountW = $clog2(DEPTH + 1);
  localparam int AddrW  = $clog2(DEPTH);
  localparam int OccW   = CountW + 1;
  // Response bound: ready one clock after reset, then RAM write, RAM read, output register.
  localparam int Resp = 5;

`ifdef FORMAL
  (* anyseq *) logic f_pick;
`else
  logic f_pick;
  assign f_pick = 1'b1;
`endif

  logic s_beat, m_beat, s_end, m_end;
  logic f_track;
  logic [OccW-1:0] f_ahead, f_inside;
  logic [DATA_W-1:0] f_key;

  tarmac_axis_props #(.DATA_W(DATA_W), .INPUT(1'b1)) u_s (
    .clk (clk), .rst (rst), .tdata (s_axis_tdata), .tvalid (s_axis_tvalid),
    .tready (s_axis_tready), .tuser (1'b0), .tlast (1'b0), .frame_w ('0), .frame_h ('0),
    .beat (s_beat), .frame_end (s_end)
  );

  tarmac_axis_props #(.DATA_W(DATA_W), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (1'b0), .tlast (1'b0), .frame_w ('0), .frame_h ('0),
    .beat (m_beat), .frame_end (m_end)
  );

  tarmac_axis_flow_props #(
    .KEY_W (DATA_W), .CAP (DEPTH), .OCC_W (OccW), .RESP (Resp), .RESP_IN (3)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (s_beat), .in_key (s_axis_tdata), .in_valid (s_axis_tvalid), .in_ready (s_axis_tready),
    .out_beat (m_beat), .out_key (m_axis_tdata), .out_ready (m_axis_tready),
    .occupancy (OccW'(count)),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // ---- invariants for induction
  logic [OccW-1:0]   q_n;        // words in the output queue and the read in flight
  logic [AddrW:0]    ram_pos;    // tracked word's place in the RAM, counted from rd_ptr
  logic [AddrW:0]    ram_idx;
  logic [AddrW-1:0]  wr_expect;
  logic unused;

  assign q_n     = OccW'(q_count_q) + OccW'(rd_pending_q);
  assign ram_pos = (AddrW + 1)'(f_ahead - q_n);
  assign ram_idx = (AddrW + 1)'(rd_ptr_q) + (AddrW + 1)'(ram_pos);
  assign wr_expect = AddrW'(((AddrW + 1)'(rd_ptr_q) + (AddrW + 1)'(ram_count_q)) % (AddrW + 1)'(DEPTH));
  assign unused  = ^{s_end, m_end, f_inside};

`ifndef TARMAC_FORMAL_NO_INV  // broken variants are shown to fail the contract alone
  always_ff @(posedge clk) begin
    if (!rst) begin
      inv_split:  assert (OccW'(count) == OccW'(ram_count_q) + q_n);
      inv_queue:  assert (q_count_q <= 2'd2 && q_n <= OccW'(2));
      inv_wr_ptr: assert (wr_ptr_q == wr_expect);
      inv_rd_ptr: assert (32'(rd_ptr_q) < DEPTH && 32'(wr_ptr_q) < DEPTH);
      if (f_track) begin
        if (f_ahead == '0 && q_count_q != 2'd0) begin
          inv_track_out0: assert (m_axis_tdata == f_key);
        end else if (f_ahead == OccW'(1) && q_count_q == 2'd2) begin
          inv_track_out1: assert (out1_q == f_key);
        end else if (f_ahead == OccW'(q_count_q) && rd_pending_q) begin
          inv_track_read: assert (rd_data == f_key);
        end else begin
          inv_track_ram: assert (f_mem[AddrW'(ram_idx % (AddrW + 1)'(DEPTH))] == f_key);
        end
      end
    end
  end
`endif

endmodule

// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_skid_buffer, bound into every instance (tarmac_skid_buffer.formal.yaml).
//
// Ports are named as the skid buffer's own ports and registers, so the bind connects them
// with `.*`. The registers are read only for the invariants that make the k-induction proof
// go through (where a tracked beat sits); the contract itself is on the two ports.
module tarmac_skid_buffer_checker #(
  parameter int DATA_W = 8  // as the bound instance
) (
  input logic              clk,
  input logic              rst,
  input logic [DATA_W-1:0] s_axis_tdata,
  input logic              s_axis_tvalid,
  input logic              s_axis_tready,
  input logic [DATA_W-1:0] m_axis_tdata,
  input logic              m_axis_tvalid,
  input logic              m_axis_tready,
  input logic              out_valid_q,
  input logic              skid_valid_q,
  input logic [DATA_W-1:0] skid_data_q
);

  // Response bound: after a reset the slice is ready one clock late, then a beat takes one clock.
  localparam int Resp = 3;

`ifdef FORMAL
  (* anyseq *) logic f_pick;  // the proof chooses which beat to follow
`else
  logic f_pick;
  assign f_pick = 1'b1;       // simulation follows every other beat
`endif

  logic s_beat, m_beat, s_end, m_end;
  logic f_track;
  logic [2:0] f_ahead, f_inside;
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
    .KEY_W (DATA_W), .CAP (2), .OCC_W (3), .RESP (Resp), .RESP_IN (2)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (s_beat), .in_key (s_axis_tdata), .in_valid (s_axis_tvalid), .in_ready (s_axis_tready),
    .out_beat (m_beat), .out_key (m_axis_tdata), .out_ready (m_axis_tready),
    .occupancy (3'(out_valid_q) + 3'(skid_valid_q)),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // Invariants for induction: the skid register fills only behind a full output register, and
  // a tracked beat is in the output register (none ahead) or the skid register (one ahead).
  logic unused;
  assign unused = ^{s_end, m_end};

`ifndef TARMAC_FORMAL_NO_INV  // broken variants are shown to fail the contract alone
  always_ff @(posedge clk) begin
    if (!rst) begin
      inv_order: assert (!skid_valid_q || out_valid_q);
      inv_track_out:  assert (!(f_track && f_ahead == 3'd0) || m_axis_tdata == f_key);
      inv_track_skid: assert (!(f_track && f_ahead == 3'd1) || skid_data_q == f_key);
      inv_inside: assert (f_inside <= 3'd2);
    end
  end
`endif

endmodule

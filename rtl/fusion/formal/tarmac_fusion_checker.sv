// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_fusion, bound into every instance (tarmac_fusion.formal.yaml).
//
// * s_ir_axis, s_vis_axis: handshake rules assumed, framing free (the join must resynchronise
//   any pair of streams); m_axis: handshake rules asserted.
// * count/order: one output beat per joined pair (`take`), in order, carrying the IR beat's
//   tuser/tlast: the output keeps the IR stream's framing. Occupancy = the pipeline's valid
//   bits plus the output slice (through the bind).
// * resp: while both heads are valid and agree on tuser (a pair can be joined) and the output
//   is ready, an output beat at least every Resp clocks.
module tarmac_fusion_checker #(
  parameter int MAX_W  = 1024,  // as the bound instance
  parameter int MAX_H  = 768,
  parameter int Stages = 11     // the core's pipeline depth (its localparam, forwarded by the bind)
) (
  input logic        clk,
  input logic        rst,
  input logic [7:0]  s_ir_axis_tdata,
  input logic        s_ir_axis_tvalid,
  input logic        s_ir_axis_tready,
  input logic        s_ir_axis_tuser,
  input logic        s_ir_axis_tlast,
  input logic [23:0] s_vis_axis_tdata,
  input logic        s_vis_axis_tvalid,
  input logic        s_vis_axis_tready,
  input logic        s_vis_axis_tuser,
  input logic        s_vis_axis_tlast,
  input logic [23:0] m_axis_tdata,
  input logic        m_axis_tvalid,
  input logic        m_axis_tready,
  input logic        m_axis_tuser,
  input logic        m_axis_tlast,
  input logic        take,          // a pair is joined this clock
  input logic [Stages-1:0] v_q,     // pipeline valid bits
  input logic        f_out_valid,   // u_out.out_valid_q
  input logic        f_skid_valid   // u_out.skid_valid_q
);

  // Response bound: the pipeline registers and the output slice (ready a clock after reset).
  localparam int Resp = Stages + 4;
  localparam int Unused = MAX_W + MAX_H;  // the contract does not depend on the frame size

`ifdef FORMAL
  (* anyseq *) logic f_pick;
`else
  logic f_pick;
  assign f_pick = 1'b1;
`endif

  logic ir_beat, vis_beat, m_beat, e0, e1, e2;
  logic f_track;
  logic [5:0] f_ahead, f_inside, occ;
  logic [1:0] f_key;
  logic unused;

  tarmac_axis_props #(.DATA_W(8), .INPUT(1'b1)) u_ir (
    .clk (clk), .rst (rst), .tdata (s_ir_axis_tdata), .tvalid (s_ir_axis_tvalid),
    .tready (s_ir_axis_tready), .tuser (s_ir_axis_tuser), .tlast (s_ir_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (ir_beat), .frame_end (e0)
  );

  tarmac_axis_props #(.DATA_W(24), .INPUT(1'b1)) u_vis (
    .clk (clk), .rst (rst), .tdata (s_vis_axis_tdata), .tvalid (s_vis_axis_tvalid),
    .tready (s_vis_axis_tready), .tuser (s_vis_axis_tuser), .tlast (s_vis_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (vis_beat), .frame_end (e1)
  );

  tarmac_axis_props #(.DATA_W(24), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (m_beat), .frame_end (e2)
  );

  always_comb begin
    occ = 6'(f_out_valid) + 6'(f_skid_valid);
    for (int k = 0; k < Stages; k++) begin
      occ = occ + 6'(v_q[k]);
    end
  end

  tarmac_axis_flow_props #(
    .KEY_W (2), .CAP (Stages + 2), .OCC_W (6), .RESP (Resp), .RESP_IN (0)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (take && !rst), .in_key ({s_ir_axis_tuser, s_ir_axis_tlast}),
    .in_valid (s_ir_axis_tvalid && s_vis_axis_tvalid && (s_ir_axis_tuser == s_vis_axis_tuser)),
    .in_ready (1'b1),
    .out_beat (m_beat), .out_key ({m_axis_tuser, m_axis_tlast}), .out_ready (m_axis_tready),
    .occupancy (occ),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  assign unused = ^{e0, e1, e2, ir_beat, vis_beat, f_track, f_ahead, f_inside, f_key, Unused};

  // A joined pair is a handshake on both inputs.
  always_ff @(posedge clk) begin
    if (!rst) begin
      count_join: assert (!take || (ir_beat && vis_beat));
    end
  end

endmodule

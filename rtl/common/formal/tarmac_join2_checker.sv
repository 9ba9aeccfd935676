// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of a pixel core that joins two streams beat by beat
// (tarmac_ipm_diff, tarmac_belt_accum, both through tarmac_join2) and of the join block
// tarmac_join2 itself (STAGES = 0), bound by their *.formal.yaml; a core whose ports have
// other names maps them onto s_a_* / s_b_* with the manifest's `connect`.
//
// * STAGES = 0 (the join alone, no register on its data path): the output beat is the pair
//   of the same clock, so instead of the flow properties (a beat inside the block) the checker
//   asserts the pass-through directly: an output beat exactly when a pair is taken inside a
//   frame (count_pass), carrying {b, a} and a's tuser / tlast (order_pass), offered whenever
//   both inputs are valid inside a frame (resp_pass).
//
// * s_a_axis, s_b_axis: handshake rules assumed, framing free (the core joins any two streams
//   beat by beat); m_axis: handshake rules asserted.
// * count/order: one output beat per joined pair taken inside a frame (`acc && keep`: pairs
//   before the first SOF are dropped, datasheet "Malformed input"), in order, carrying a's
//   tuser/tlast. Occupancy = the STAGES stage valid bits plus the output slice (through the bind).
// * join: a's and b's ready are one signal, so a pair is taken on both inputs in one clock.
// * resp: while both inputs are valid inside a frame and the output is ready, an output beat
//   at least every Resp clocks; the join ready (`adv`: each input's tready is `adv` and the
//   other's tvalid) within RespIn clocks of a ready output.
module tarmac_join2_checker #(
  parameter int STAGES = 4,     // pipeline registers between the join and the output slice
  parameter int A_W    = 8,     // input widths
  parameter int B_W    = 8,
  parameter int M_W    = 8      // output width (A_W + B_W for the join block: {b, a})
) (
  input logic       clk,
  input logic       rst,
  input logic [A_W-1:0] s_a_axis_tdata,
  input logic       s_a_axis_tvalid,
  input logic       s_a_axis_tready,
  input logic       s_a_axis_tuser,
  input logic       s_a_axis_tlast,
  input logic [B_W-1:0] s_b_axis_tdata,
  input logic       s_b_axis_tvalid,
  input logic       s_b_axis_tready,
  input logic       s_b_axis_tuser,
  input logic       s_b_axis_tlast,
  input logic [M_W-1:0] m_axis_tdata,
  input logic       m_axis_tvalid,
  input logic       m_axis_tready,
  input logic       m_axis_tuser,
  input logic       m_axis_tlast,
  input logic       acc,           // a pair is taken this clock
  input logic       keep,          // ... and it belongs to a frame (SOF or a frame is open)
  input logic       adv,           // the pipeline moves: both inputs ready when both are valid
  input logic [(STAGES > 0 ? STAGES : 1)-1:0] f_v,  // stage valid bits (STAGES = 0: 1'b0)
  input logic       f_out_valid,   // u_out.out_valid_q
  input logic       f_skid_valid   // u_out.skid_valid_q
);

  // The stages and the output slice (ready a clock after reset).
  localparam int Resp   = STAGES + 4;
  localparam int RespIn = 3;

`ifdef FORMAL
  (* anyseq *) logic f_pick;
`else
  logic f_pick;
  assign f_pick = 1'b1;
`endif

  logic a_beat, b_beat, m_beat, e0, e1, e2;
  logic f_track;
  logic [3:0] f_ahead, f_inside, occ;
  logic [1:0] f_key;
  logic unused;

  tarmac_axis_props #(.DATA_W(A_W), .INPUT(1'b1)) u_a (
    .clk (clk), .rst (rst), .tdata (s_a_axis_tdata), .tvalid (s_a_axis_tvalid),
    .tready (s_a_axis_tready), .tuser (s_a_axis_tuser), .tlast (s_a_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (a_beat), .frame_end (e0)
  );

  tarmac_axis_props #(.DATA_W(B_W), .INPUT(1'b1)) u_b (
    .clk (clk), .rst (rst), .tdata (s_b_axis_tdata), .tvalid (s_b_axis_tvalid),
    .tready (s_b_axis_tready), .tuser (s_b_axis_tuser), .tlast (s_b_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (b_beat), .frame_end (e1)
  );

  tarmac_axis_props #(.DATA_W(M_W), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (m_beat), .frame_end (e2)
  );

  if (STAGES > 0) begin : gen_flow
    always_comb begin
      occ = 4'(f_out_valid) + 4'(f_skid_valid);
      for (int k = 0; k < STAGES; k++) begin
        occ = occ + 4'(f_v[k]);
      end
    end

    tarmac_axis_flow_props #(
      .KEY_W (2), .CAP (STAGES + 2), .OCC_W (4), .RESP (Resp), .RESP_IN (RespIn)
    ) u_flow (
      .clk (clk), .rst (rst), .pick (f_pick),
      .in_beat (acc && keep && !rst), .in_key ({s_a_axis_tuser, s_a_axis_tlast}),
      .in_valid (s_a_axis_tvalid && s_b_axis_tvalid && keep),
      .in_ready (adv),
      .out_beat (m_beat), .out_key ({m_axis_tuser, m_axis_tlast}), .out_ready (m_axis_tready),
      .occupancy (occ),
      .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
    );
  end else begin : gen_pass
    // The join alone: the pair of this clock is the output beat of this clock.
    assign occ = 4'(f_out_valid) + 4'(f_skid_valid) + 4'(f_v[0]);
    assign {f_track, f_ahead, f_key, f_inside} = '0;
    always_ff @(posedge clk) begin
      if (!rst) begin
        count_pass: assert (m_beat == (acc && keep) && occ == 4'd0);
        order_pass: assert (!m_axis_tvalid
                            || (m_axis_tdata == M_W'({s_b_axis_tdata, s_a_axis_tdata})
                                && m_axis_tuser == s_a_axis_tuser
                                && m_axis_tlast == s_a_axis_tlast));
        resp_pass:  assert (m_axis_tvalid == (s_a_axis_tvalid && s_b_axis_tvalid && keep));
      end
    end
    logic unused_pass;
    assign unused_pass = ^{f_pick};
  end

  assign unused = ^{e0, e1, e2, f_track, f_ahead, f_inside, f_key, s_b_axis_tuser,
                    s_b_axis_tlast};

  always_ff @(posedge clk) begin
    if (!rst) begin
      // The join: both inputs are handshaken together, or neither.
      count_join: assert (a_beat == b_beat);
      count_take: assert (acc == a_beat);
    end
  end

endmodule

// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_belt_rigid, bound into every instance
// (tarmac_belt_rigid.formal.yaml, docs/formal.md).
//
// The core has no frame size of its own: it emits one address beat per input beat that
// belongs to a frame and passes that beat's tuser/tlast through, so its framing is the
// input's, beat for beat. Built from the shared property modules:
// * stable/reset: tarmac_axis_props on s_axis (assumed) and m_axis (asserted), tdata packed.
// * count/order: tarmac_axis_flow_props. A beat is kept when it is a SOF or a SOF was taken
//   since reset; that is watched here (f_open_q), not read from the core, so the drop rule of
//   the datasheet (beats before the first SOF are dropped) is itself checked. Occupancy: the
//   two stage valid bits and the output slice (through the bind). Key: tuser/tlast, so the
//   output framing is the input framing (a drop, duplicate or swap of a line end is caught).
// * geom_addr: the picked beat's address word is {1, row, col} with col < src_w and
//   row < src_h of the settings on the pins at its frame's SOF handshake, or all zeros (the
//   core's promise that it addresses only the source grid).
// * resp: with a kept beat offered and the output ready, an output beat within Resp clocks;
//   with the output ready, s_axis_tready within RespIn clocks.
// * cover_two_frames: two whole output frames of COVER_W x COVER_H (how deep a bounded check
//   must go to hold two small frames).
module tarmac_belt_rigid_checker #(
  parameter int COVER_W = 2,   // frame size of the two-frame cover (the core has none)
  parameter int COVER_H = 2
) (
  input logic               clk,
  input logic               rst,
  input logic [7:0]         s_axis_tdata,
  input logic               s_axis_tvalid,
  input logic               s_axis_tready,
  input logic               s_axis_tuser,
  input logic               s_axis_tlast,
  input logic [24:0]        m_axis_tdata,
  input logic               m_axis_tvalid,
  input logic               m_axis_tready,
  input logic               m_axis_tuser,
  input logic               m_axis_tlast,
  input logic [11:0]        cfg_src_w,
  input logic [11:0]        cfg_src_h,
  input logic [1:0]         f_v,           // {v2_q, v1_q}: the two stage valid bits
  input logic               f_out_valid,   // u_out.out_valid_q
  input logic               f_skid_valid   // u_out.skid_valid_q
);

  // Two stages, then the output slice (ready one clock after reset).
  localparam int Resp   = 6;
  localparam int RespIn = 3;
  localparam int KeyW   = 26;              // {tuser, tlast, src_h, src_w}

`ifdef FORMAL
  (* anyseq *) logic f_pick;  // the proof chooses which beat to follow
`else
  logic f_pick;
  assign f_pick = 1'b1;       // simulation follows every other beat
`endif

  logic s_beat, m_beat, s_end, m_end, keep;
  logic f_open_q, f_track;
  logic [3:0] f_ahead, f_inside, occ;
  logic [KeyW-1:0] f_key;
  logic [11:0] src_w_q, src_h_q, src_w, src_h;

  tarmac_axis_props #(.DATA_W(8), .INPUT(1'b1)) u_s (
    .clk (clk), .rst (rst), .tdata (s_axis_tdata), .tvalid (s_axis_tvalid),
    .tready (s_axis_tready), .tuser (s_axis_tuser), .tlast (s_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (s_beat), .frame_end (s_end)
  );

  tarmac_axis_props #(.DATA_W(25), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (m_beat), .frame_end (m_end)
  );

  // The frame a beat belongs to: opened by the first SOF handshake since reset; the source
  // grid of each frame as on the pins at its SOF handshake.
  assign keep  = s_axis_tuser || f_open_q;
  assign src_w = s_axis_tuser ? cfg_src_w : src_w_q;
  assign src_h = s_axis_tuser ? cfg_src_h : src_h_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      f_open_q <= 1'b0;
    end else if (s_beat && s_axis_tuser) begin
      f_open_q <= 1'b1;
    end
    if (s_beat && s_axis_tuser) begin
      src_w_q <= cfg_src_w;
      src_h_q <= cfg_src_h;
    end
  end

  assign occ = 4'(f_v[0]) + 4'(f_v[1]) + 4'(f_out_valid) + 4'(f_skid_valid);

  tarmac_axis_flow_props #(
    .KEY_W (KeyW), .CAP (4), .OCC_W (4), .RESP (Resp), .RESP_IN (RespIn)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (s_beat && keep), .in_key ({s_axis_tuser, s_axis_tlast, src_h, src_w}),
    .in_valid (s_axis_tvalid && keep), .in_ready (s_axis_tready),
    // Only tuser/tlast are compared; the source grid travels with the picked beat for geom.
    .out_beat (m_beat), .out_key ({m_axis_tuser, m_axis_tlast, f_key[23:0]}),
    .out_ready (m_axis_tready),
    .occupancy (occ),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // ---- the picked beat's address names a cell of its frame's source grid, or is zero
  logic        match, addr_ok;
  logic [11:0] col, row;
  assign match   = f_track && m_beat && (f_ahead == '0);
  assign col     = m_axis_tdata[11:0];
  assign row     = m_axis_tdata[23:12];
  assign addr_ok = m_axis_tdata[24] ? (col < f_key[11:0] && row < f_key[23:12])
                                    : (m_axis_tdata == '0);

  // ---- two whole output frames of COVER_W x COVER_H, every output beat framed so
  localparam int CWW = $clog2(COVER_W + 1);
  localparam int CHW = $clog2(COVER_H + 1);
  logic       c_sof_ok, c_eol_ok, c_end, c_start_unused, c_ok_q;
  logic [1:0] c_done_q;
  tarmac_axis_geom #(.WW (CWW), .HW (CHW)) u_cover_geom (
    .clk (clk), .rst (rst), .tvalid (m_axis_tvalid), .tuser (m_axis_tuser),
    .tlast (m_axis_tlast), .beat (m_beat), .frame_w (CWW'(COVER_W)), .frame_h (CHW'(COVER_H)),
    .at_start (c_start_unused), .ok_sof (c_sof_ok), .ok_eol (c_eol_ok), .frame_end (c_end)
  );
  always_ff @(posedge clk) begin
    if (rst) begin
      c_ok_q   <= 1'b1;
      c_done_q <= '0;
    end else begin
      if (m_beat && !(c_sof_ok && c_eol_ok)) c_ok_q <= 1'b0;
      if (c_end && c_done_q != 2'd3) c_done_q <= c_done_q + 2'd1;
    end
  end

  logic f_started_q;
  initial f_started_q = 1'b0;
  always_ff @(posedge clk) f_started_q <= 1'b1;

  logic unused;
  assign unused = ^{s_end, m_end, f_inside, f_key[25:24], c_start_unused};

  always_ff @(posedge clk) begin
    if (f_started_q && !rst) begin
      geom_addr: assert (!match || addr_ok);
      cover_two_frames: cover (c_ok_q && c_done_q == 2'd2);
    end
  end

endmodule

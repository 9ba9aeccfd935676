// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_warp, bound to its top-level ports (tarmac_warp.formal.yaml).
//
// Only ports are read, so the checker does not depend on how the core is split inside.
// The same contract as remap's checker (rtl/remap/formal), without a coefficient port.
// * s_axis: handshake rules assumed (input); its framing is free: the core must cope with
//   any malformed stream.
// * m_axis: handshake rules asserted, and the geometry: every output frame is exactly W x H
//   of the settings captured at its input start-of-frame handshake (clamped to 1..MAX as the
//   datasheet says), one output frame per input SOF, in order, none invented (geom_*).
// * resp_out: while a frame is owed and the input and the output are both ready to move, an
//   output beat comes at least every Resp clocks (no deadlock).
// Defines for proofs: TARMAC_FORMAL_CFG_STABLE assumes cfg_width/cfg_height never change.
module tarmac_warp_checker #(
  parameter int DATA_W  = 8,     // as the bound instance
  parameter int MAX_W   = 1024,
  parameter int MAX_H   = 1024,
  parameter int N_LINES = 256
) (
  input logic                       clk,
  input logic                       rst,
  input logic [$clog2(MAX_W+1)-1:0] cfg_width,
  input logic [$clog2(MAX_H+1)-1:0] cfg_height,
  input logic [DATA_W-1:0]          cfg_fill,
  input logic [DATA_W-1:0]          s_axis_tdata,
  input logic                       s_axis_tvalid,
  input logic                       s_axis_tready,
  input logic                       s_axis_tuser,
  input logic                       s_axis_tlast,
  input logic [DATA_W-1:0]          m_axis_tdata,
  input logic                       m_axis_tvalid,
  input logic                       m_axis_tready,
  input logic                       m_axis_tuser,
  input logic                       m_axis_tlast
);

  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  // Settings queue: frames the core owes (started at the input, not yet fully output): the
  // 4-entry settings FIFO plus what the inner remap holds (5); 16 deep, geom_frames says it
  // never fills.
  localparam int QD = 16;
  // Response bound: as remap's (the cache is remap's buffer), plus the coordinate generator's
  // pipeline: (N_LINES/2 + 1) rows + 64 clocks.
  localparam int Resp = (N_LINES / 2 + 1) * MAX_W + 64;

  // ---- settings as captured at the input SOF handshake, clamped like the core
  logic [WW-1:0] cap_w;
  logic [HW-1:0] cap_h;
  assign cap_w = (cfg_width == '0) ? WW'(1) : (cfg_width > WW'(MAX_W)) ? WW'(MAX_W) : cfg_width;
  assign cap_h = (cfg_height == '0) ? HW'(1) : (cfg_height > HW'(MAX_H)) ? HW'(MAX_H) : cfg_height;

  logic s_beat, m_beat, s_end, m_end, sof_in;
  logic [WW-1:0] q_w [QD];
  logic [HW-1:0] q_h [QD];
  logic [3:0]    q_rd_q, q_wr_q;
  logic [4:0]    q_n_q;

  assign sof_in = s_beat && s_axis_tuser;

  always_ff @(posedge clk) begin
    if (rst) begin
      q_rd_q <= '0;
      q_wr_q <= '0;
      q_n_q  <= '0;
    end else begin
      if (sof_in) begin
        q_w[q_wr_q] <= cap_w;
        q_h[q_wr_q] <= cap_h;
        q_wr_q      <= q_wr_q + 4'd1;
      end
      if (m_end) begin
        q_rd_q <= q_rd_q + 4'd1;
      end
      q_n_q <= q_n_q + 5'(sof_in) - 5'(m_end);
    end
  end

  tarmac_axis_props #(.DATA_W(DATA_W), .INPUT(1'b1)) u_s (
    .clk (clk), .rst (rst), .tdata (s_axis_tdata), .tvalid (s_axis_tvalid),
    .tready (s_axis_tready), .tuser (s_axis_tuser), .tlast (s_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (s_beat), .frame_end (s_end)
  );

  tarmac_axis_props #(.DATA_W(DATA_W), .INPUT(1'b0), .FRAMED(1'b1), .WW(WW), .HW(HW)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w (q_w[q_rd_q]), .frame_h (q_h[q_rd_q]), .beat (m_beat), .frame_end (m_end)
  );

  // ---- no deadlock while a frame is owed
  logic f_track;
  logic [3:0] f_ahead, f_inside;
  logic f_key;
  logic unused;
  assign unused = ^{s_end, f_track, f_ahead, f_inside, f_key, cfg_fill};

  tarmac_axis_flow_props #(
    .KEY_W (1), .CAP (1), .OCC_W (4), .RESP (Resp), .RESP_IN (0), .COUNT (1'b0), .ORDER (1'b0)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (1'b0),
    .in_beat (1'b0), .in_key (1'b0),
    .in_valid (q_n_q != 5'd0 && s_axis_tvalid), .in_ready (1'b1),
    .out_beat (m_beat), .out_key (1'b0), .out_ready (m_axis_tready),
    .occupancy ('0),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // Output frames completed since reset (saturating): the cover proof shows how deep a
  // bounded check must go before two whole frames have left the core.
  logic [1:0] f_done_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      f_done_q <= '0;
    end else if (m_end && f_done_q != 2'd3) begin
      f_done_q <= f_done_q + 2'd1;
    end
  end

  always_ff @(posedge clk) begin
    if (!rst) begin
      cover_two_frames: cover (f_done_q == 2'd2);
      // An output beat belongs to a frame some input SOF started: none is invented.
      geom_owed: assert (!m_axis_tvalid || q_n_q != 5'd0);
      geom_frames: assert (q_n_q <= 5'(QD - 1));
    end
`ifdef TARMAC_FORMAL_CFG_STABLE
    cfg_stable: assume (rst || (cfg_width == f_cfg_w_q && cfg_height == f_cfg_h_q));
`endif
  end

`ifdef TARMAC_FORMAL_CFG_STABLE
  logic [WW-1:0] f_cfg_w_q;
  logic [HW-1:0] f_cfg_h_q;
  always_ff @(posedge clk) begin
    f_cfg_w_q <= cfg_width;
    f_cfg_h_q <= cfg_height;
  end
`endif

endmodule

// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_belt_fetch, bound into every instance
// (tarmac_belt_fetch.formal.yaml, docs/formal.md).
//
// The core alternates two phases (LOAD: an image frame on s_img; FETCH: a table frame on
// s_tab, one output beat per kept table beat). The checker keeps its own model of the
// phases, from the ports only (the frame ends at the tlast of line cfg_img_h / cfg_grid_h
// captured at the port's SOF handshake, a SOF inside a frame restarts it, beats before a
// SOF are dropped), and checks the core against it:
// * stable/reset: tarmac_axis_props on s_img, s_tab (assumed) and m_axis (asserted).
// * geom_phase: s_img_axis_tready is high exactly in LOAD (one pixel per clock) and
//   s_tab_axis_tready only in FETCH; ram_no_overlap: never both (no image write while a
//   table read is issued: the store has one write and one read port per copy).
// * count/order: tarmac_axis_flow_props from the kept table beats to m_axis (occupancy: the
//   four stage valid bits and the output slice, through the bind); key tuser/tlast: the
//   output frame is the table frame beat for beat.
// * resp: in FETCH with a kept table beat offered and the output ready, an output beat
//   within Resp clocks; resp_tab_ready: in FETCH with the output ready, s_tab_axis_tready
//   within RespIn clocks.
// * cover_two_frames: two whole output frames of COVER_W x COVER_H (two image loads and two
//   tables: how deep a bounded check must go).
module tarmac_belt_fetch_checker #(
  parameter int PIX_N   = 64,
  parameter int COVER_W = 2,
  parameter int COVER_H = 1
) (
  input logic        clk,
  input logic        rst,
  input logic [31:0] s_img_axis_tdata,
  input logic        s_img_axis_tvalid,
  input logic        s_img_axis_tready,
  input logic        s_img_axis_tuser,
  input logic        s_img_axis_tlast,
  input logic [63:0] s_tab_axis_tdata,
  input logic        s_tab_axis_tvalid,
  input logic        s_tab_axis_tready,
  input logic        s_tab_axis_tuser,
  input logic        s_tab_axis_tlast,
  input logic [7:0]  m_axis_tdata,
  input logic        m_axis_tvalid,
  input logic        m_axis_tready,
  input logic        m_axis_tuser,
  input logic        m_axis_tlast,
  input logic [11:0] cfg_img_h,
  input logic [11:0] cfg_grid_h,
  input logic [3:0]  f_v,           // {v4_q, v3_q, v2_q, v1_q}: the four stage valid bits
  input logic        f_out_valid,   // u_out.out_valid_q
  input logic        f_skid_valid   // u_out.skid_valid_q
);

  localparam int Resp   = 8;
  localparam int RespIn = 3;

`ifdef FORMAL
  (* anyseq *) logic f_pick;
`else
  logic f_pick;
  assign f_pick = 1'b1;
`endif

  logic i_beat, t_beat, m_beat, i_end_unused, t_end_unused, m_end_unused;

  tarmac_axis_props #(.DATA_W(32), .INPUT(1'b1)) u_img (
    .clk (clk), .rst (rst), .tdata (s_img_axis_tdata), .tvalid (s_img_axis_tvalid),
    .tready (s_img_axis_tready), .tuser (s_img_axis_tuser), .tlast (s_img_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (i_beat), .frame_end (i_end_unused)
  );
  tarmac_axis_props #(.DATA_W(64), .INPUT(1'b1)) u_tab (
    .clk (clk), .rst (rst), .tdata (s_tab_axis_tdata), .tvalid (s_tab_axis_tvalid),
    .tready (s_tab_axis_tready), .tuser (s_tab_axis_tuser), .tlast (s_tab_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (t_beat), .frame_end (t_end_unused)
  );
  tarmac_axis_props #(.DATA_W(8), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata (m_axis_tdata), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (m_beat), .frame_end (m_end_unused)
  );

  // ---- the phase model, from the ports
  logic        fetch_q, i_open_q, t_open_q, i_keep, t_keep, i_done, t_done;
  logic [11:0] irow_q, trow_q, ih_q, gh_q, irow, trow, ih, gh;
  assign i_keep = s_img_axis_tuser || i_open_q;
  assign t_keep = s_tab_axis_tuser || t_open_q;
  assign irow   = s_img_axis_tuser ? '0 : irow_q;
  assign trow   = s_tab_axis_tuser ? '0 : trow_q;
  assign ih     = s_img_axis_tuser ? cfg_img_h : ih_q;
  assign gh     = s_tab_axis_tuser ? cfg_grid_h : gh_q;
  assign i_done = i_beat && i_keep && s_img_axis_tlast && (13'(irow) + 13'd1 >= 13'(ih));
  assign t_done = t_beat && t_keep && s_tab_axis_tlast && (13'(trow) + 13'd1 >= 13'(gh));
  always_ff @(posedge clk) begin
    if (rst) begin
      fetch_q  <= 1'b0;
      i_open_q <= 1'b0;
      t_open_q <= 1'b0;
    end else begin
      if (i_done) begin
        fetch_q  <= 1'b1;
        i_open_q <= 1'b0;
      end else if (i_beat && s_img_axis_tuser) begin
        i_open_q <= 1'b1;
      end
      if (t_done) begin
        fetch_q  <= 1'b0;
        t_open_q <= 1'b0;
      end else if (t_beat && s_tab_axis_tuser) begin
        t_open_q <= 1'b1;
      end
    end
    if (i_beat && i_keep) begin
      irow_q <= s_img_axis_tlast ? irow + 12'd1 : irow;
      ih_q   <= ih;
    end
    if (t_beat && t_keep) begin
      trow_q <= s_tab_axis_tlast ? trow + 12'd1 : trow;
      gh_q   <= gh;
    end
  end

  // ---- flow of the kept table beats
  logic [3:0] occ, f_ahead, f_inside;
  logic [1:0] f_key;
  logic       f_track;
  assign occ = 4'(f_v[0]) + 4'(f_v[1]) + 4'(f_v[2]) + 4'(f_v[3]) + 4'(f_out_valid) + 4'(f_skid_valid);
  tarmac_axis_flow_props #(
    .KEY_W (2), .CAP (6), .OCC_W (4), .RESP (Resp), .RESP_IN (0)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (t_beat && t_keep), .in_key ({s_tab_axis_tuser, s_tab_axis_tlast}),
    .in_valid (s_tab_axis_tvalid && t_keep && fetch_q), .in_ready (s_tab_axis_tready),
    .out_beat (m_beat), .out_key ({m_axis_tuser, m_axis_tlast}), .out_ready (m_axis_tready),
    .occupancy (occ),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // ---- table ready within RespIn clocks in FETCH with the output ready
  logic [2:0] wait_q;
  always_ff @(posedge clk) begin
    if (rst || !fetch_q || !m_axis_tready || s_tab_axis_tready) begin
      wait_q <= '0;
    end else if (wait_q != 3'd7) begin
      wait_q <= wait_q + 3'd1;
    end
  end

  // ---- two whole output frames of COVER_W x COVER_H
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
  assign unused = ^{i_end_unused, t_end_unused, m_end_unused, f_track, f_ahead, f_inside, f_key,
                    c_start_unused, PIX_N[0]};

  always_ff @(posedge clk) begin
    if (f_started_q && !rst) begin
      geom_phase_img: assert (s_img_axis_tready == !fetch_q);
      geom_phase_tab: assert (!s_tab_axis_tready || fetch_q);
      ram_no_overlap: assert (!(s_img_axis_tready && s_tab_axis_tready));
      resp_tab_ready: assert (wait_q < 3'(RespIn));
      cover_two_frames: cover (c_ok_q && c_done_q == 2'd2);
    end
  end

endmodule

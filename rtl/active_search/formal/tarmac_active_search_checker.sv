// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_active_search, bound to its ports by
// tarmac_active_search.formal.yaml (docs/formal.md, docs/cores/active_search.md).
//
// Three streams: the video input s_axis (8-bit grey, tuser = SOF, tlast = end of line), the
// request packets s_req and the result packets m_axis (32-bit words, tlast on each packet's
// last word). Only ports are read. What it states:
//   * stable / reset on all three ports (tarmac_axis_props): assumed on s_axis and s_req,
//     asserted on m_axis;
//   * video geometry of the input (assumed; the core takes the frame size from the framing):
//     tuser only on the first beat of a line, and in every line after a frame's first, tlast
//     on beat W-1 and only there, W the length of that frame's first line;
//   * packet geometry of the output (asserted): every result packet is RESULT_WORDS words,
//     tlast on its last word and only there, and the first word carries the request index,
//     0, 1, 2, ... within the frame's set (geom_pkt_index);
//   * covers: one and two whole result packets left the core (cover_one_packet,
//     cover_two_packets; with NREQ = 1 the second is a later frame's), so a bounded check
//     says how deep it must go to hold them.
module tarmac_active_search_checker #(
  parameter int XW = 12,
  parameter int RESULT_WORDS = 8
) (
  input logic        clk,
  input logic        rst,
  input logic [7:0]  s_axis_tdata,
  input logic        s_axis_tvalid,
  input logic        s_axis_tready,
  input logic        s_axis_tuser,
  input logic        s_axis_tlast,
  input logic [31:0] s_req_tdata,
  input logic        s_req_tvalid,
  input logic        s_req_tready,
  input logic        s_req_tlast,
  input logic [31:0] m_axis_tdata,
  input logic        m_axis_tvalid,
  input logic        m_axis_tready,
  input logic        m_axis_tlast,
  input logic        err_clear,
  input logic        status_err,
  input logic        status_busy
);

  logic v_beat, r_beat, m_beat, unused;
  logic unused_fe0, unused_fe1, unused_fe2;
  assign unused = ^{r_beat, err_clear, status_err, unused_fe0, unused_fe1, unused_fe2};

  tarmac_axis_props #(.DATA_W(8), .INPUT(1'b1)) u_video (
    .clk(clk), .rst(rst), .tdata(s_axis_tdata), .tvalid(s_axis_tvalid), .tready(s_axis_tready),
    .tuser(s_axis_tuser), .tlast(s_axis_tlast), .frame_w('0), .frame_h('0),
    .beat(v_beat), .frame_end(unused_fe0));
  tarmac_axis_props #(.DATA_W(32), .INPUT(1'b1)) u_req (
    .clk(clk), .rst(rst), .tdata(s_req_tdata), .tvalid(s_req_tvalid), .tready(s_req_tready),
    .tuser(1'b0), .tlast(s_req_tlast), .frame_w('0), .frame_h('0),
    .beat(r_beat), .frame_end(unused_fe1));
  tarmac_axis_props #(.DATA_W(32), .INPUT(1'b0)) u_res (
    .clk(clk), .rst(rst), .tdata(m_axis_tdata), .tvalid(m_axis_tvalid), .tready(m_axis_tready),
    .tuser(1'b0), .tlast(m_axis_tlast), .frame_w('0), .frame_h('0),
    .beat(m_beat), .frame_end(unused_fe2));

  // ---- video geometry (input: assumed). f_x_q: position of the next beat in its line;
  // f_w_q: the length of the current frame's first line once f_wk_q (known) is set.
  logic [XW:0] f_x_q, f_w_q;
  logic        f_wk_q, f_in_q;          // width known; inside a frame (after a SOF)
  logic        ok_vsof, ok_veol;
  assign ok_vsof = !(s_axis_tvalid && !rst && s_axis_tuser) || (f_x_q == '0);
  assign ok_veol = !(s_axis_tvalid && !rst && f_wk_q && !s_axis_tuser)
                || (s_axis_tlast == (f_x_q == f_w_q - 1'b1));

  always_ff @(posedge clk) begin
    if (rst) begin
      f_x_q <= '0; f_w_q <= '0; f_wk_q <= 1'b0; f_in_q <= 1'b0;
    end else if (v_beat) begin
      f_x_q <= s_axis_tlast ? '0 : f_x_q + 1'b1;
      if (s_axis_tuser) begin f_in_q <= 1'b1; f_wk_q <= 1'b0; end
      if (s_axis_tlast && (s_axis_tuser || (f_in_q && !f_wk_q))) begin
        f_wk_q <= 1'b1; f_w_q <= f_x_q + 1'b1;
      end
    end
  end

  // ---- result packets (output: asserted)
  logic [3:0] f_mw_q;                   // word of the current result packet
  logic [7:0] f_idx_q;                  // index the next packet must carry
  logic       f_busy_q;                 // status_busy last clock
  logic       ok_mlast, ok_midx;
  assign ok_mlast = !(m_axis_tvalid && !rst)
                 || (m_axis_tlast == (f_mw_q == 4'(RESULT_WORDS - 1)));
  assign ok_midx  = !(m_axis_tvalid && !rst && f_mw_q == '0) || (m_axis_tdata[7:0] == f_idx_q);

  always_ff @(posedge clk) begin
    f_busy_q <= !rst && status_busy;
    if (rst) begin
      f_mw_q <= '0; f_idx_q <= '0;
    end else begin
      if (m_beat) begin
        f_mw_q <= m_axis_tlast ? '0 : f_mw_q + 1'b1;
        if (m_axis_tlast) f_idx_q <= f_idx_q + 1'b1;
      end
      if (status_busy && !f_busy_q) f_idx_q <= '0;   // a frame's set starts at index 0
    end
  end

  // Result packets completed since reset (saturating), for the covers.
  logic [1:0] f_pkts_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      f_pkts_q <= '0;
    end else if (m_beat && m_axis_tlast && f_pkts_q != 2'd3) begin
      f_pkts_q <= f_pkts_q + 2'd1;
    end
  end

  logic f_started_q;
  initial f_started_q = 1'b0;
  always_ff @(posedge clk) f_started_q <= 1'b1;

  always_ff @(posedge clk) begin
    if (f_started_q) begin
      geom_sof_in: assume (ok_vsof);
      geom_eol_in: assume (ok_veol);
      geom_pkt_last: assert (ok_mlast);
      geom_pkt_index: assert (ok_midx);
      if (!rst) begin
        cover_one_packet: cover (f_pkts_q == 2'd1);
        cover_two_packets: cover (f_pkts_q == 2'd2);
      end
    end
  end

endmodule

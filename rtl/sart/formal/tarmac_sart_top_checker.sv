// SPDX-License-Identifier: Apache-2.0
// Stream contract of tarmac_sart_top's external AXI4-Stream ports (docs/formal.md), bound by
// tarmac_sart_top.formal.yaml; the cores inside keep their own bindings in simulation.
//
// * IR camera -> display and visible camera -> display: the shared video checker
//   (tarmac_video_checker: handshake rules on both ports; while that camera has been
//   well-formed since reset, display frames of exactly the W x H its SOF handshake was
//   taken with, one per SOF, in order, none invented). The IR frame's size is the FRAME
//   register at the IR SOF (the top queues it from there); the visible frame's is its
//   settings-queue entry at its SOF. No response bound: the IR SOF waits for the CLAHE
//   build and the remaps fill rows before the first display pixel (datasheet).
// * the two coefficient inputs, the previous bird's-eye grid input, and the points, grid and
//   obstacle-map outputs: AXI4-Stream handshake rules (tarmac_axis_props; assumptions on the
//   inputs, assertions on the outputs).
module tarmac_sart_top_checker #(
  parameter int MAX_W = 1024,
  parameter int MAX_H = 768,
  parameter int CW    = $clog2(MAX_W + 1),
  parameter int CH    = $clog2(MAX_H + 1)
) (
  input logic          clk,
  input logic          rst,
  input logic [CW-1:0] f_ir_w,    // FRAME register (what the IR SOF handshake queues)
  input logic [CH-1:0] f_ir_h,
  input logic [CW-1:0] f_vis_w,   // head of the visible settings queue (popped at its SOF)
  input logic [CH-1:0] f_vis_h,
  input logic [15:0]   s_ir_axis_tdata,
  input logic          s_ir_axis_tvalid,
  input logic          s_ir_axis_tready,
  input logic          s_ir_axis_tuser,
  input logic          s_ir_axis_tlast,
  input logic [23:0]   s_vis_axis_tdata,
  input logic          s_vis_axis_tvalid,
  input logic          s_vis_axis_tready,
  input logic          s_vis_axis_tuser,
  input logic          s_vis_axis_tlast,
  input logic [31:0]   s_ir_coef_tdata,
  input logic          s_ir_coef_tvalid,
  input logic          s_ir_coef_tready,
  input logic          s_ir_coef_tuser,
  input logic [31:0]   s_vis_coef_tdata,
  input logic          s_vis_coef_tvalid,
  input logic          s_vis_coef_tready,
  input logic          s_vis_coef_tuser,
  input logic [23:0]   m_axis_tdata,
  input logic          m_axis_tvalid,
  input logic          m_axis_tready,
  input logic          m_axis_tuser,
  input logic          m_axis_tlast,
  input logic [63:0]   m_pts_axis_tdata,
  input logic          m_pts_axis_tvalid,
  input logic          m_pts_axis_tready,
  input logic          m_pts_axis_tuser,
  input logic          m_pts_axis_tlast,
  input logic [7:0]    s_prev_axis_tdata,
  input logic          s_prev_axis_tvalid,
  input logic          s_prev_axis_tready,
  input logic          s_prev_axis_tuser,
  input logic          s_prev_axis_tlast,
  input logic [7:0]    m_fb_axis_tdata,
  input logic          m_fb_axis_tvalid,
  input logic          m_fb_axis_tready,
  input logic          m_fb_axis_tuser,
  input logic          m_fb_axis_tlast,
  input logic [7:0]    m_obs_axis_tdata,
  input logic          m_obs_axis_tvalid,
  input logic          m_obs_axis_tready,
  input logic          m_obs_axis_tuser,
  input logic          m_obs_axis_tlast
);
  tarmac_video_checker #(
    .IN_W (16), .OUT_W (24), .MAX_W (MAX_W), .MAX_H (MAX_H), .CW (CW), .CH (CH),
    .RESP (0), .RESP_IN (0), .QAW (5), .CLAMP (1'b0)
  ) u_ir_display (
    .clk (clk), .rst (rst), .cfg_width (f_ir_w), .cfg_height (f_ir_h),
    .s_axis_tdata (s_ir_axis_tdata), .s_axis_tvalid (s_ir_axis_tvalid),
    .s_axis_tready (s_ir_axis_tready), .s_axis_tuser (s_ir_axis_tuser),
    .s_axis_tlast (s_ir_axis_tlast),
    .m_axis_tdata (m_axis_tdata), .m_axis_tvalid (m_axis_tvalid), .m_axis_tready (m_axis_tready),
    .m_axis_tuser (m_axis_tuser), .m_axis_tlast (m_axis_tlast), .m_side (1'b0)
  );

  tarmac_video_checker #(
    .IN_W (24), .OUT_W (24), .MAX_W (MAX_W), .MAX_H (MAX_H), .CW (CW), .CH (CH),
    .RESP (0), .RESP_IN (0), .QAW (5), .CLAMP (1'b0)
  ) u_vis_display (
    .clk (clk), .rst (rst), .cfg_width (f_vis_w), .cfg_height (f_vis_h),
    .s_axis_tdata (s_vis_axis_tdata), .s_axis_tvalid (s_vis_axis_tvalid),
    .s_axis_tready (s_vis_axis_tready), .s_axis_tuser (s_vis_axis_tuser),
    .s_axis_tlast (s_vis_axis_tlast),
    .m_axis_tdata (m_axis_tdata), .m_axis_tvalid (m_axis_tvalid), .m_axis_tready (m_axis_tready),
    .m_axis_tuser (m_axis_tuser), .m_axis_tlast (m_axis_tlast), .m_side (1'b0)
  );

  logic [11:0] unused_pulses;
  logic       unused;
  assign unused = ^unused_pulses;

  tarmac_axis_props #(.DATA_W (32), .INPUT (1'b1)) u_ir_coef (
    .clk (clk), .rst (rst), .tdata (s_ir_coef_tdata), .tvalid (s_ir_coef_tvalid),
    .tready (s_ir_coef_tready), .tuser (s_ir_coef_tuser), .tlast (1'b0),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[0]), .frame_end (unused_pulses[1])
  );
  tarmac_axis_props #(.DATA_W (32), .INPUT (1'b1)) u_vis_coef (
    .clk (clk), .rst (rst), .tdata (s_vis_coef_tdata), .tvalid (s_vis_coef_tvalid),
    .tready (s_vis_coef_tready), .tuser (s_vis_coef_tuser), .tlast (1'b0),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[2]), .frame_end (unused_pulses[3])
  );
  tarmac_axis_props #(.DATA_W (64), .INPUT (1'b0)) u_points (
    .clk (clk), .rst (rst), .tdata (m_pts_axis_tdata), .tvalid (m_pts_axis_tvalid),
    .tready (m_pts_axis_tready), .tuser (m_pts_axis_tuser), .tlast (m_pts_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[4]), .frame_end (unused_pulses[5])
  );
  tarmac_axis_props #(.DATA_W (8), .INPUT (1'b1)) u_prev (
    .clk (clk), .rst (rst), .tdata (s_prev_axis_tdata), .tvalid (s_prev_axis_tvalid),
    .tready (s_prev_axis_tready), .tuser (s_prev_axis_tuser), .tlast (s_prev_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[6]), .frame_end (unused_pulses[7])
  );
  tarmac_axis_props #(.DATA_W (8), .INPUT (1'b0)) u_fb (
    .clk (clk), .rst (rst), .tdata (m_fb_axis_tdata), .tvalid (m_fb_axis_tvalid),
    .tready (m_fb_axis_tready), .tuser (m_fb_axis_tuser), .tlast (m_fb_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[8]), .frame_end (unused_pulses[9])
  );
  tarmac_axis_props #(.DATA_W (8), .INPUT (1'b0)) u_obs (
    .clk (clk), .rst (rst), .tdata (m_obs_axis_tdata), .tvalid (m_obs_axis_tvalid),
    .tready (m_obs_axis_tready), .tuser (m_obs_axis_tuser), .tlast (m_obs_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (unused_pulses[10]), .frame_end (unused_pulses[11])
  );
endmodule

// SPDX-License-Identifier: Apache-2.0
// Frame completer at the visible camera port of the SART top.
//
// A visible frame cut short (the next frame's start of frame arrives before the frame has
// ended) would otherwise deadlock the top: the remap only closes the cut frame when it sees
// that SOF, but the top holds the visible SOF until the IR frame of the same index has
// entered, and the IR chain waits on fusion, which waits on the cut frame (found by
// tests/rtl/test_sart.py::test_visible_frame_cut_short_does_not_hang). This module follows
// the frame at its output with the remap writer's own rules (a row ends at tlast or at
// column W-1; a row with no tlast at W-1 drops the beats up to and including the next
// tlast; the frame ends with row H-1) and, when a SOF is waiting while the frame is still
// open, holds it and completes the frame with black pixels (first a lone tlast beat if the
// remap is dropping a line's tail), then lets the SOF through. Every other beat passes
// unchanged (short and long lines, stray beats: the remap's own handling and flags).
// err_cut (sticky, err_clear) says a frame was completed.
module tarmac_sart_complete #(
  parameter int DATA_W = 24,
  parameter int WW     = 11,
  parameter int HW     = 10
) (
  input  logic              clk,
  input  logic              rst,
  // size of the frame whose SOF is at the output (the remap's settings at that handshake)
  input  logic [WW-1:0]     cfg_width,
  input  logic [HW-1:0]     cfg_height,
  input  logic [DATA_W-1:0] s_axis_tdata,
  input  logic              s_axis_tvalid,
  output logic              s_axis_tready,
  input  logic              s_axis_tuser,
  input  logic              s_axis_tlast,
  output logic [DATA_W-1:0] m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic              err_clear,
  output logic              err_cut
);
  logic          in_frame, drop;
  logic [WW-1:0] x, wm1;
  logic [HW-1:0] y, hm1;
  logic          fill;

  // a SOF waiting while the frame is open: complete the frame first
  assign fill          = in_frame && s_axis_tvalid && s_axis_tuser;
  assign m_axis_tvalid = fill || s_axis_tvalid;
  assign m_axis_tdata  = fill ? '0 : s_axis_tdata;
  assign m_axis_tuser  = fill ? 1'b0 : s_axis_tuser;
  assign m_axis_tlast  = fill ? (drop || x == wm1) : s_axis_tlast;
  assign s_axis_tready = m_axis_tready && !fill;

  wire           hs = m_axis_tvalid && m_axis_tready;
  // the pixel's place and its frame's size (a SOF starts a frame at (0, 0) with the settings)
  wire [WW-1:0]  px_x   = m_axis_tuser ? '0 : x;
  wire [HW-1:0]  px_y   = m_axis_tuser ? '0 : y;
  wire [WW-1:0]  px_wm1 = m_axis_tuser ? cfg_width - WW'(1) : wm1;
  wire [HW-1:0]  px_hm1 = m_axis_tuser ? cfg_height - HW'(1) : hm1;
  wire           is_px  = m_axis_tuser || (in_frame && !drop);
  wire           row_end = m_axis_tlast || px_x == px_wm1;

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame <= 1'b0;
      drop     <= 1'b0;
      x        <= '0;
      y        <= '0;
      wm1      <= '0;
      hm1      <= '0;
      err_cut  <= 1'b0;
    end else begin
      if (err_clear) err_cut <= 1'b0;
      if (hs) begin
        if (fill) err_cut <= 1'b1;
        if (m_axis_tuser) begin
          wm1 <= px_wm1;
          hm1 <= px_hm1;
          drop <= 1'b0;
        end
        if (is_px) begin
          in_frame <= 1'b1;
          if (row_end) begin
            x <= '0;
            // no tlast at W-1: the rest of the line is dropped (by the remap, and here)
            if (!m_axis_tlast) drop <= 1'b1;
            if (px_y == px_hm1) begin
              in_frame <= 1'b0;
              y        <= '0;
            end else begin
              y <= px_y + HW'(1);
            end
          end else begin
            x <= px_x + WW'(1);
            y <= px_y;
          end
        end else if (drop && m_axis_tlast) begin
          drop <= 1'b0;
        end
      end
    end
  end
endmodule

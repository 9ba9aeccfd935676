// SPDX-License-Identifier: Apache-2.0
// Homography warp (perspective transform) with a line cache: bilinear, one pixel per clock.
//
// Contract: docs/cores/warp.md (thesis §2.9.2 eq. 2.24, §4.3 Fig. 4.13-4.16). In short:
//
// * The homography (output -> source, fixed point, see the datasheet) is a per-frame setting:
//   it is captured with the frame size at the input start-of-frame handshake into a 4-entry
//   settings FIFO (the shadow registers) and travels with that frame.
// * tarmac_warp_coord turns each output pixel into the source point of the remap core's
//   32-bit coefficient word; tarmac_remap (circular buffer of N_LINES lines, four banks,
//   bilinear) produces the pixel from the input stream. A source row beyond the cache's reach
//   gives cfg_fill and status_err[3], as in remap.
module tarmac_warp #(
  parameter int DATA_W  = 8,     // pixel width: 8 (mono8) or 24 (RGB888)
  parameter int MAX_W   = 1024,  // largest run-time width; even, 4 .. 2046
  parameter int MAX_H   = 1024,  // largest run-time height; 1 .. 4096
  parameter int N_LINES = 256    // lines in the cache; power of two, 8 .. 512
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic [$clog2(MAX_W+1)-1:0] cfg_width,       // frame size (input and output)
  input  logic [$clog2(MAX_H+1)-1:0] cfg_height,
  input  logic [$clog2(MAX_W+1)-1:0] cfg_src_width,   // source image within the frame
  input  logic [$clog2(MAX_H+1)-1:0] cfg_src_height,
  input  logic [DATA_W-1:0]          cfg_fill,        // value of pixels with no source
  input  logic signed [47:0]         cfg_m00, cfg_m01, cfg_m02,  // output -> source matrix, rows
  input  logic signed [47:0]         cfg_m10, cfg_m11, cfg_m12,  // 0 and 1 in 2^-28 units,
  input  logic signed [39:0]         cfg_m20, cfg_m21, cfg_m22,  // row 2 in 2^-36 units

  input  logic [DATA_W-1:0]          s_axis_tdata,
  input  logic                       s_axis_tvalid,
  output logic                       s_axis_tready,
  input  logic                       s_axis_tuser,
  input  logic                       s_axis_tlast,

  output logic [DATA_W-1:0]          m_axis_tdata,
  output logic                       m_axis_tvalid,
  input  logic                       m_axis_tready,
  output logic                       m_axis_tuser,
  output logic                       m_axis_tlast,

  input  logic                       err_clear,
  output logic [3:0]                 status_err      // remap's flags (datasheet "Ports")
);

  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  localparam int EW = 6 * 48 + 3 * 40 + 2 * WW + 2 * HW;  // one settings entry
  localparam int DEPTH = 4;

  if (MAX_W < 4 || MAX_W > 2046 || MAX_W % 2 != 0) begin : gen_bad_max_w
    $fatal(1, "tarmac_warp: MAX_W must be even and within 4..2046 (got %0d)", MAX_W);
  end

  function automatic logic [WW-1:0] clamp_w(input logic [WW-1:0] v);
    clamp_w = (v == '0) ? WW'(1) : (v > WW'(MAX_W)) ? WW'(MAX_W) : v;
  endfunction
  function automatic logic [HW-1:0] clamp_h(input logic [HW-1:0] v);
    clamp_h = (v == '0) ? HW'(1) : (v > HW'(MAX_H)) ? HW'(MAX_H) : v;
  endfunction

  // ------------------------------------------------------------------ settings FIFO
  // One entry per input start of frame. The input is held while the FIFO is full: four
  // frames taken but not yet started by the generator. That never deadlocks: a frame's
  // coefficients need only rows that came in before the next start of frame.
  logic [EW-1:0] set_mem [0:DEPTH-1];
  logic [1:0] wr_ptr_q, rd_ptr_q;
  logic [2:0] count_q;
  logic       full_q;
  logic       remap_ready;
  logic       sof_take, set_pop;
  logic [EW-1:0] head;

  assign s_axis_tready = remap_ready && !full_q;
  assign sof_take      = s_axis_tvalid && s_axis_tready && s_axis_tuser;

  always_ff @(posedge clk) begin
    if (sof_take) begin
      set_mem[wr_ptr_q] <= {cfg_m00, cfg_m01, cfg_m02, cfg_m10, cfg_m11, cfg_m12,
                            cfg_m20, cfg_m21, cfg_m22, clamp_w(cfg_width), clamp_h(cfg_height),
                            clamp_w(cfg_src_width), clamp_h(cfg_src_height)};
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      wr_ptr_q <= '0;
      rd_ptr_q <= '0;
      count_q  <= '0;
      full_q   <= 1'b0;
    end else begin
      if (sof_take) wr_ptr_q <= wr_ptr_q + 2'd1;
      if (set_pop)  rd_ptr_q <= rd_ptr_q + 2'd1;
      count_q <= count_q + 3'(sof_take) - 3'(set_pop);
      full_q  <= (count_q + 3'(sof_take) - 3'(set_pop)) == 3'(DEPTH);
    end
  end

  assign head = set_mem[rd_ptr_q];

  // ------------------------------------------------------------------ coordinates
  logic [31:0] coef_tdata;
  logic        coef_tvalid, coef_tready, coef_tuser;

  tarmac_warp_coord #(
    .MAX_W (MAX_W),
    .MAX_H (MAX_H)
  ) u_coord (
    .clk           (clk),
    .rst           (rst),
    .desc_valid    (count_q != '0),
    .desc_ready    (set_pop),
    .desc_n00      (head[EW-1 -: 48]),
    .desc_n01      (head[EW-49 -: 48]),
    .desc_n02      (head[EW-97 -: 48]),
    .desc_n10      (head[EW-145 -: 48]),
    .desc_n11      (head[EW-193 -: 48]),
    .desc_n12      (head[EW-241 -: 48]),
    .desc_d0       (head[EW-289 -: 40]),
    .desc_d1       (head[EW-329 -: 40]),
    .desc_d2       (head[EW-369 -: 40]),
    .desc_w        (head[2*WW+2*HW-1 -: WW]),
    .desc_h        (head[WW+2*HW-1 -: HW]),
    .desc_sw       (head[WW+HW-1 -: WW]),
    .desc_sh       (head[HW-1:0]),
    .m_coef_tdata  (coef_tdata),
    .m_coef_tvalid (coef_tvalid),
    .m_coef_tready (coef_tready),
    .m_coef_tuser  (coef_tuser)
  );

  // ------------------------------------------------------------------ line cache + bilinear
  tarmac_remap #(
    .DATA_W  (DATA_W),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_remap (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (cfg_width),
    .cfg_height    (cfg_height),
    .cfg_fill      (cfg_fill),
    .s_axis_tdata  (s_axis_tdata),
    .s_axis_tvalid (s_axis_tvalid && !full_q),
    .s_axis_tready (remap_ready),
    .s_axis_tuser  (s_axis_tuser),
    .s_axis_tlast  (s_axis_tlast),
    .s_coef_tdata  (coef_tdata),
    .s_coef_tvalid (coef_tvalid),
    .s_coef_tready (coef_tready),
    .s_coef_tuser  (coef_tuser),
    .m_axis_tdata  (m_axis_tdata),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready),
    .m_axis_tuser  (m_axis_tuser),
    .m_axis_tlast  (m_axis_tlast),
    .err_clear     (err_clear),
    .status_err    (status_err)
  );

endmodule

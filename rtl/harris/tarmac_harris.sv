// SPDX-License-Identifier: Apache-2.0
// Harris point detector (thesis §4.7.3, Fig. 4.38): 8-bit grey stream in, response stream out,
// best point per 2^TILE_LOG2 tile in ping-pong result banks.
//
// memory unit   tarmac_window (5x5 per clock, framing, settings with the frame)
// arithmetic    tarmac_harris_response (R = det M - k trace^2, nine stages)
// sort unit     tarmac_harris_tiles (Algorithm 1, two banks)
// The response stream has one beat per input beat: position (x, y) carries R of the centre
// (x-2, y-2), 0 where that centre's 5x5 neighbourhood leaves the frame. Contract and
// arithmetic: docs/cores/harris.md; golden model: tarmac.models.harris.
module tarmac_harris #(
  parameter int MAX_W     = 1024,  // widest frame (>= 3)
  parameter int MAX_H     = 768,   // tallest frame (>= 3)
  parameter int TILE_LOG2 = 7,     // tile side 2^TILE_LOG2 (thesis: 128)
  parameter int K_NUM     = 41,    // k = K_NUM / 2^K_SHIFT (0.0400)
  parameter int K_SHIFT   = 10,
  localparam int XW      = $clog2(MAX_W + 1),
  localparam int YW      = $clog2(MAX_H + 1),
  localparam int TILE    = 1 << TILE_LOG2,
  localparam int TILES_X = (MAX_W - 2 + TILE - 1) / TILE,  // centres span 0 ... W-3
  localparam int TILES_Y = (MAX_H - 2 + TILE - 1) / TILE,
  localparam int NT      = TILES_X * TILES_Y,
  localparam int TAW     = (NT > 1) ? $clog2(NT) : 1,
  localparam int EW      = 1 + 32 + XW + YW
) (
  input  logic                 clk,
  input  logic                 rst,
  input  logic [XW-1:0]        cfg_width,      // 1 ... MAX_W  } captured at the
  input  logic [YW-1:0]        cfg_height,     // 1 ... MAX_H  } SOF handshake
  input  logic signed [31:0]   cfg_threshold,  // points below are not valid (INT32_MIN: all)
  input  logic [7:0]           s_axis_tdata,
  input  logic                 s_axis_tvalid,
  output logic                 s_axis_tready,
  input  logic                 s_axis_tuser,
  input  logic                 s_axis_tlast,
  output logic [31:0]          m_axis_tdata,   // response, signed
  output logic                 m_axis_tvalid,
  input  logic                 m_axis_tready,
  output logic                 m_axis_tuser,
  output logic                 m_axis_tlast,
  input  logic                 rd_en,          // result bank read port (published frame)
  input  logic [TAW-1:0]       rd_addr,        // tile index ty * TILES_X + tx
  output logic [EW-1:0]        rd_data,        // {valid, R[31:0], x[XW], y[YW]}, 1 clock later
  output logic [15:0]          rd_frame,       // res_frame at that read
  output logic [15:0]          res_frame,      // frames published since reset
  output logic [XW-1:0]        res_tiles_x,    // tile grid of the published frame
  output logic [YW-1:0]        res_tiles_y,
  input  logic                 err_clear,
  output logic                 err_frame       // sticky: malformed input frame seen
);

  if (MAX_W < 3 || MAX_H < 3) begin : gen_bad_geometry
    $fatal(1, "tarmac_harris: MAX_W and MAX_H must be >= 3 (got %0d x %0d)", MAX_W, MAX_H);
  end

  // ---- memory unit
  logic [199:0]       win;
  logic               win_valid, win_user, win_last, win_full, win_eof, adv;
  logic [XW-1:0]      win_x, win_w;
  logic [YW-1:0]      win_y, win_h;
  logic signed [31:0] win_thr;

  tarmac_window #(
    .DATA_W (8),
    .MAX_W  (MAX_W),
    .MAX_H  (MAX_H),
    .SIZE   (5),
    .CFG_W  (32)
  ) u_window (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (cfg_width),
    .cfg_height    (cfg_height),
    .s_cfg         (cfg_threshold),
    .s_axis_tdata  (s_axis_tdata),
    .s_axis_tvalid (s_axis_tvalid),
    .s_axis_tready (s_axis_tready),
    .s_axis_tuser  (s_axis_tuser),
    .s_axis_tlast  (s_axis_tlast),
    .m_axis_tdata  (win),
    .m_axis_tvalid (win_valid),
    .m_axis_tready (adv),
    .m_axis_tuser  (win_user),
    .m_axis_tlast  (win_last),
    .m_x           (win_x),
    .m_y           (win_y),
    .m_full        (win_full),
    .m_eof         (win_eof),
    .m_width       (win_w),
    .m_height      (win_h),
    .m_cfg         (win_thr),
    .err_clear     (err_clear),
    .err_frame     (err_frame)
  );

  // ---- tile bookkeeping of the centre (x-2, y-2), computed once at the window
  localparam int SBW = 2 + 7 + XW + YW + 32 + XW + YW;
  logic [XW-1:0] cx, ntx;
  logic [YW-1:0] cy, nty;
  logic          c_ok, seg_start, seg_end, row0, row_end;
  logic [SBW-1:0] sb_in, sb_out;

  assign c_ok      = (win_x >= XW'(2)) && (win_y >= YW'(2));
  assign cx        = win_x - XW'(2);
  assign cy        = win_y - YW'(2);
  assign seg_start = (cx[TILE_LOG2-1:0] == '0);
  assign seg_end   = (cx[TILE_LOG2-1:0] == '1) || win_last;
  assign row0      = (cy[TILE_LOG2-1:0] == '0);
  assign row_end   = (cy[TILE_LOG2-1:0] == '1) || (win_y == win_h - 1'b1);
  // tiles of the frame: centres 0 ... W-3 (none when W < 3)
  assign ntx = (win_w >= XW'(3)) ? XW'((win_w - XW'(2) + XW'(TILE - 1)) >> TILE_LOG2) : '0;
  assign nty = (win_h >= YW'(3)) ? YW'((win_h - YW'(2) + YW'(TILE - 1)) >> TILE_LOG2) : '0;
  assign sb_in = {win_user, win_last, win_full, c_ok, seg_start, seg_end, row0, row_end, win_eof,
                  cx, cy, win_thr, ntx, nty};

  // ---- arithmetic unit
  logic signed [31:0] r;
  logic               r_valid;

  tarmac_harris_response #(
    .K_NUM   (K_NUM),
    .K_SHIFT (K_SHIFT),
    .SB_W    (SBW)
  ) u_response (
    .clk     (clk),
    .rst     (rst),
    .en      (adv),
    .s_win   (win),
    .s_valid (win_valid),
    .s_sb    (sb_in),
    .m_r     (r),
    .m_valid (r_valid),
    .m_sb    (sb_out)
  );

  logic               o_user, o_last, o_full, o_c_ok, o_seg_start, o_seg_end, o_row0, o_row_end;
  logic               o_eof;
  logic [XW-1:0]      o_cx, o_ntx;
  logic [YW-1:0]      o_cy, o_nty;
  logic signed [31:0] o_thr;

  assign {o_user, o_last, o_full, o_c_ok, o_seg_start, o_seg_end, o_row0, o_row_end, o_eof,
          o_cx, o_cy, o_thr, o_ntx, o_nty} = sb_out;

  // ---- sort unit
  tarmac_harris_tiles #(
    .XW        (XW),
    .YW        (YW),
    .TILE_LOG2 (TILE_LOG2),
    .TILES_X   (TILES_X),
    .TILES_Y   (TILES_Y)
  ) u_tiles (
    .clk         (clk),
    .rst         (rst),
    .s_valid     (r_valid && adv),
    .s_r         (o_full ? r : 32'sh8000_0000),
    .s_c_ok      (o_c_ok),
    .s_cx        (o_cx),
    .s_cy        (o_cy),
    .s_seg_start (o_seg_start),
    .s_seg_end   (o_seg_end),
    .s_row0      (o_row0),
    .s_row_end   (o_row_end),
    .s_eof       (o_eof),
    .s_thr       (o_thr),
    .s_ntx       (o_ntx),
    .s_nty       (o_nty),
    .rd_en       (rd_en),
    .rd_addr     (rd_addr),
    .rd_data     (rd_data),
    .rd_frame    (rd_frame),
    .res_frame   (res_frame),
    .res_tiles_x (res_tiles_x),
    .res_tiles_y (res_tiles_y)
  );

  // ---- response stream (border 0); its register slice's tready is the pipeline's advance
  logic [33:0] out_word;

  tarmac_skid_buffer #(
    .DATA_W (34)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({o_user, o_last, o_full ? r : 32'sd0}),
    .s_axis_tvalid (r_valid),
    .s_axis_tready (adv),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata = out_word[31:0];
  assign m_axis_tlast = out_word[32];
  assign m_axis_tuser = out_word[33];

endmodule

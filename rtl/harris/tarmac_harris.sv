// SPDX-License-Identifier: Apache-2.0
// Harris point detector (thesis §4.7.3, Fig. 4.38): 8-bit grey stream in, response stream out,
// best point per 2^TILE_LOG2 tile in ping-pong result banks.
//
// memory unit   tarmac_window (5x5 per clock, framing, settings with the frame)
// arithmetic    tarmac_harris_response (R = det M - k trace^2, ten stages)
// sort unit     tarmac_harris_tiles (Algorithm 1) or tarmac_harris_tiles_k (K best)
// banks         tarmac_harris_banks (two, ping-pong)
// BRIEF         tarmac_harris_smooth, tarmac_harris_brief (BRIEF = 128 / 256)
// The response stream has one beat per input beat: position (x, y) carries R of the centre
// (x-2, y-2), 0 where that centre's 5x5 neighbourhood leaves the frame. Contract and
// arithmetic: docs/cores/harris.md; golden model: tarmac.models.harris.
module tarmac_harris #(
  parameter int MAX_W     = 1024,  // widest frame (>= 3)
  parameter int MAX_H     = 768,   // tallest frame (>= 3)
  parameter int TILE_LOG2 = 7,     // tile side 2^TILE_LOG2 (thesis: 128)
  parameter int K_NUM     = 41,    // k = K_NUM / 2^K_SHIFT (0.0400)
  parameter int K_SHIFT   = 10,
  parameter int NMS       = 0,     // 1: only 3x3 local maxima compete in a tile (beyond the thesis)
  parameter int K_BEST    = 1,     // points kept per tile: 1 (Algorithm 1) or a power of two
  parameter int BRIEF     = 0,     // 128 / 256: each tile point's BRIEF descriptor (NMS 0, K_BEST 1)
  localparam int XW      = $clog2(MAX_W + 1),
  localparam int YW      = $clog2(MAX_H + 1),
  localparam int TILE    = 1 << TILE_LOG2,
  localparam int TILES_X = (MAX_W - 2 + TILE - 1) / TILE,  // centres span 0 ... W-3
  localparam int TILES_Y = (MAX_H - 2 + TILE - 1) / TILE,
  localparam int NT      = TILES_X * TILES_Y,
  localparam int TAW     = (NT > 1) ? $clog2(NT) : 1,
  localparam int RAW     = TAW + ((K_BEST > 1) ? $clog2(K_BEST) : 0),  // {tile, slot}
  localparam int EW      = 1 + 32 + XW + YW,
  localparam int DBW     = (BRIEF > 0) ? BRIEF : 0,
  localparam int RW      = EW + DBW                               // read word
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
  input  logic [RAW-1:0]       rd_addr,        // tile ty * TILES_X + tx (then the slot, K_BEST > 1)
  output logic [RW-1:0]        rd_data,        // {[descriptor,] valid, R[31:0], x[XW], y[YW]}, 1 clock later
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
  if (BRIEF != 0 && (BRIEF != 128 && BRIEF != 256 || NMS != 0 || K_BEST != 1)) begin : gen_bad_brief
    $fatal(1, "tarmac_harris: BRIEF must be 0, 128 or 256, and needs NMS = 0, K_BEST = 1");
  end

  // ---- memory unit
  logic [199:0]       win;
  logic               win_valid, win_user, win_last, win_full, win_eof, adv, out_ready;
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

  // ---- sideband through the arithmetic unit
  localparam int SBW = 3 + XW + YW + XW + YW + 32;
  logic [7:0]         o_s;   // BRIEF's smoothed centre, with its response
  logic [SBW-1:0]     sb_out;
  logic signed [31:0] r;
  logic               r_valid, o_user, o_last, o_full, nms_ready;
  logic [XW-1:0]      o_x, o_w;
  logic [YW-1:0]      o_y, o_h;
  logic signed [31:0] o_thr;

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
    .s_sb    ({win_user, win_last, win_full, win_x, win_y, win_w, win_h, win_thr}),
    .m_r     (r),
    .m_valid (r_valid),
    .m_sb    (sb_out)
  );
  assign {o_user, o_last, o_full, o_x, o_y, o_w, o_h, o_thr} = sb_out;

  if (BRIEF != 0) begin : gen_smooth
    tarmac_harris_smooth #(
      .LAT (10)
    ) u_smooth (
      .clk   (clk),
      .en    (adv),
      .s_win (win),
      .m_s   (o_s)
    );
  end else begin : gen_no_smooth
    assign o_s = '0;
  end

  // ---- candidates for the sort unit: every centre, or the 3x3 local maxima
  // (q_user ... q_s: the candidate stream's framing and S, for BRIEF; NMS = 0 only)
  logic               q_user, q_last;
  logic [XW-1:0]      q_w;
  logic [YW-1:0]      q_h;
  logic [7:0]         q_s;
  logic               t_valid, t_c_ok, t_seg_start, t_seg_end, t_row0, t_row_end, t_eof;
  logic signed [31:0] t_r, t_thr;
  logic [XW-1:0]      t_cx, t_ntx;
  logic [YW-1:0]      t_cy, t_nty;

  // the candidates before their register: placement inputs (a window stream's position and
  // frame), response, frame end, threshold
  logic               p_valid, p_eof, pl_last;
  logic signed [31:0] p_r, p_thr;
  logic [XW-1:0]      pl_x, pl_w;
  logic [YW-1:0]      pl_y, pl_h;

  if (NMS == 0) begin : gen_all
    // the response stream's position (x, y) is the window's: centre (x-2, y-2)
    assign {pl_x, pl_y, pl_w, pl_h, pl_last} = {o_x, o_y, o_w, o_h, o_last};
    assign p_valid   = r_valid && adv;
    assign p_r       = o_full ? r : 32'sh8000_0000;
    assign p_eof     = o_last && (o_y == o_h - 1'b1);
    assign p_thr     = o_thr;
    assign nms_ready = 1'b1;
  end else begin : gen_nms
    // A 3x3 window on the response stream (border 0, as it leaves the core): its centre is
    // the image centre (x-3, y-3) of the window stream's (x, y). It survives when its
    // response is > those of the 4 neighbours before it in raster order and >= the 4 after.
    logic [287:0]       nw;
    logic               nw_valid, nw_user, nw_last, nw_full, nw_eof;
    logic [XW-1:0]      nw_x, nw_w;
    logic [YW-1:0]      nw_y, nw_h;
    logic [31:0]        nw_thr;
    logic               nw_err;
    logic signed [31:0] c, n [8];
    logic               is_max, inner;

    tarmac_window #(
      .DATA_W (32),
      .MAX_W  (MAX_W),
      .MAX_H  (MAX_H),
      .SIZE   (3),
      .CFG_W  (32)
    ) u_nms_window (
      .clk           (clk),
      .rst           (rst),
      .cfg_width     (o_w),
      .cfg_height    (o_h),
      .s_cfg         (o_thr),
      .s_axis_tdata  (o_full ? r : 32'sd0),
      .s_axis_tvalid (r_valid && out_ready),   // with the slice's: both take the beat or neither
      .s_axis_tready (nms_ready),
      .s_axis_tuser  (o_user),
      .s_axis_tlast  (o_last),
      .m_axis_tdata  (nw),
      .m_axis_tvalid (nw_valid),
      .m_axis_tready (1'b1),
      .m_axis_tuser  (nw_user),
      .m_axis_tlast  (nw_last),
      .m_x           (nw_x),
      .m_y           (nw_y),
      .m_full        (nw_full),
      .m_eof         (nw_eof),
      .m_width       (nw_w),
      .m_height      (nw_h),
      .m_cfg         (nw_thr),
      .err_clear     (err_clear),
      .err_frame     (nw_err)        // cannot happen: the response stream is well formed
    );

    assign c    = nw[32*4 +: 32];
    assign n[0] = nw[32*0 +: 32];
    assign n[1] = nw[32*1 +: 32];
    assign n[2] = nw[32*2 +: 32];
    assign n[3] = nw[32*3 +: 32];
    assign n[4] = nw[32*5 +: 32];
    assign n[5] = nw[32*6 +: 32];
    assign n[6] = nw[32*7 +: 32];
    assign n[7] = nw[32*8 +: 32];
    assign is_max = (c > n[0]) && (c > n[1]) && (c > n[2]) && (c > n[3])
                 && (c >= n[4]) && (c >= n[5]) && (c >= n[6]) && (c >= n[7]);
    // inner centre: 2 <= cx, cy (the right/bottom limits hold by construction)
    assign inner  = (nw_x >= XW'(5)) && (nw_y >= YW'(5));

    assign {pl_x, pl_y, pl_w, pl_h, pl_last} = {nw_x, nw_y, nw_w, nw_h, nw_last};
    assign p_valid = nw_valid;
    assign p_r     = (inner && is_max) ? c : 32'sh8000_0000;
    assign p_eof   = nw_eof;
    assign p_thr   = nw_thr;

    logic unused_nms;
    assign unused_nms = ^{nw_user, nw_full, nw_err, o_x, o_y};
  end


  // where the candidate falls in the tiling (its centre lags the stream by 2, 3 with NMS)
  logic               p_c_ok, p_seg_start, p_seg_end, p_row0, p_row_end;
  logic [XW-1:0]      p_cx, p_ntx;
  logic [YW-1:0]      p_cy, p_nty;
  tarmac_harris_place #(
    .XW (XW), .YW (YW), .TILE_LOG2 (TILE_LOG2), .OFS ((NMS != 0) ? 3 : 2)
  ) u_place (
    .x (pl_x), .y (pl_y), .w (pl_w), .h (pl_h), .last (pl_last),
    .c_ok (p_c_ok), .cx (p_cx), .cy (p_cy), .seg_start (p_seg_start), .seg_end (p_seg_end),
    .row0 (p_row0), .row_end (p_row_end), .ntx (p_ntx), .nty (p_nty)
  );

  // One register stage into the sort unit: without NMS the response leaves its last adder
  // and the border select in one clock and the segment compare starts from a register in
  // the next (ECP5: that path, m_r -> seg_x_q, limited the core to 126.1 MHz); with NMS it
  // keeps the eight compares and the sort unit's in different clocks.
  logic               q_valid, q_c_ok, q_seg_start, q_seg_end, q_row0, q_row_end, q_eof;
  logic signed [31:0] q_r, q_thr;
  logic [XW-1:0]      q_cx, q_ntx;
  logic [YW-1:0]      q_cy, q_nty;
  always_ff @(posedge clk) begin
    if (rst) begin
      q_valid <= 1'b0;
    end else begin
      q_valid <= p_valid;
    end
  end
  always_ff @(posedge clk) begin
    q_s         <= o_s;      // S and the framing: BRIEF's (NMS = 0)
    q_user      <= o_user;
    q_last      <= o_last;
    q_w         <= o_w;
    q_h         <= o_h;
    q_r         <= p_r;
    q_c_ok      <= p_c_ok;
    q_cx        <= p_cx;
    q_cy        <= p_cy;
    q_seg_start <= p_seg_start;
    q_seg_end   <= p_seg_end;
    q_row0      <= p_row0;
    q_row_end   <= p_row_end;
    q_eof       <= p_eof;
    q_thr       <= p_thr;
    q_ntx       <= p_ntx;
    q_nty       <= p_nty;
  end
  assign t_valid = q_valid;
  assign {t_r, t_c_ok, t_cx, t_cy, t_seg_start, t_seg_end, t_row0, t_row_end, t_eof, t_thr,
          t_ntx, t_nty} = {q_r, q_c_ok, q_cx, q_cy, q_seg_start, q_seg_end, q_row0, q_row_end,
                           q_eof, q_thr, q_ntx, q_nty};

  // ---- sort unit: Algorithm 1 (K_BEST = 1) or K best lists, into the shared banks
  localparam int CANDW = 32 + 6 + XW + YW + 32 + XW + YW;
  logic [CANDW-1:0]      t_cand;
  logic [EW-1:0]         pt_data;
  logic                  new_best, wr_bank, publish, wr_en, w_eof;
  logic [TAW-1:0]        wr_tile;
  logic [K_BEST*EW-1:0]  wr_data;
  logic [XW-1:0]         w_ntx;
  logic [YW-1:0]         w_nty;
  assign t_cand = {t_r, t_c_ok, t_cx, t_cy, t_seg_start, t_seg_end, t_row0, t_row_end, t_eof, t_thr,
                   t_ntx, t_nty};

  if (K_BEST == 1) begin : gen_best
    tarmac_harris_tiles #(
      .XW (XW), .YW (YW), .TILE_LOG2 (TILE_LOG2), .TILES_X (TILES_X), .TILES_Y (TILES_Y)
    ) u_tiles (
      .clk (clk), .rst (rst), .s_valid (t_valid), .s_cand (t_cand), .s_next_r (p_r),
      .m_wr_en (wr_en), .m_wr_tile (wr_tile), .m_wr_data (wr_data), .m_eof (w_eof),
      .m_ntx (w_ntx), .m_nty (w_nty), .m_new_best (new_best)
    );
  end else begin : gen_k_best
    tarmac_harris_tiles_k #(
      .XW (XW), .YW (YW), .TILE_LOG2 (TILE_LOG2), .TILES_X (TILES_X), .TILES_Y (TILES_Y), .K (K_BEST)
    ) u_tiles (
      .clk (clk), .rst (rst), .s_valid (t_valid), .s_cand (t_cand), .m_wr_en (wr_en),
      .m_wr_tile (wr_tile), .m_wr_data (wr_data), .m_eof (w_eof), .m_ntx (w_ntx), .m_nty (w_nty)
    );
    assign new_best = 1'b0;   // (BRIEF needs K_BEST = 1)
  end

  tarmac_harris_banks #(
    .XW      (XW),
    .YW      (YW),
    .TILES_X (TILES_X),
    .TILES_Y (TILES_Y),
    .K       (K_BEST),
    .EXT_PUB ((BRIEF != 0) ? 1 : 0)
  ) u_banks (
    .clk         (clk),
    .rst         (rst),
    .wr_en       (wr_en),
    .wr_tile     (wr_tile),
    .wr_data     (wr_data),
    .s_eof       (w_eof),
    .s_ntx       (w_ntx),
    .s_nty       (w_nty),
    .s_publish   (publish),
    .rd_en       (rd_en),
    .rd_addr     (rd_addr),
    .rd_data     (pt_data),
    .rd_frame    (rd_frame),
    .res_frame   (res_frame),
    .res_tiles_x (res_tiles_x),
    .res_tiles_y (res_tiles_y),
    .m_wr_bank   (wr_bank)
  );

  // ---- BRIEF: the candidate stream a clock after the sort unit's compare (b1), with the
  // new-best flag (b2), into the patch window
  if (BRIEF != 0) begin : gen_brief
    logic               b1_valid_q, b1_user_q, b1_last_q;
    logic [XW-1:0]      b1_w_q;
    logic [YW-1:0]      b1_h_q;
    logic [7:0]         b1_s_q;
    logic               b2_valid_q, b2_new_q, b2_user_q, b2_last_q;
    logic [XW-1:0]      b2_w_q;
    logic [YW-1:0]      b2_h_q;
    logic [7:0]         b2_s_q;
    logic [DBW-1:0]     desc;
    always_ff @(posedge clk) begin
      if (rst) begin
        b1_valid_q <= 1'b0;
        b2_valid_q <= 1'b0;
      end else begin
        b1_valid_q <= t_valid;
        b2_valid_q <= b1_valid_q;
      end
    end
    always_ff @(posedge clk) begin
      {b1_user_q, b1_last_q, b1_w_q, b1_h_q, b1_s_q} <= {q_user, q_last, q_w, q_h, q_s};
      {b2_user_q, b2_last_q, b2_w_q, b2_h_q, b2_s_q} <= {b1_user_q, b1_last_q, b1_w_q, b1_h_q, b1_s_q};
      b2_new_q <= new_best;
    end

    tarmac_harris_brief #(
      .MAX_W     (MAX_W),
      .MAX_H     (MAX_H),
      .XW        (XW),
      .YW        (YW),
      .TILE_LOG2 (TILE_LOG2),
      .TILES_X   (TILES_X),
      .TILES_Y   (TILES_Y),
      .N_BITS    (DBW)
    ) u_brief (
      .clk       (clk),
      .rst       (rst),
      .s_valid   (b2_valid_q),
      .s_pix     (b2_s_q),
      .s_new     (b2_new_q),
      .s_user    (b2_user_q),
      .s_last    (b2_last_q),
      .s_w       (b2_w_q),
      .s_h       (b2_h_q),
      .wr_bank   (wr_bank),
      .m_publish (publish),
      .err_clear (err_clear),
      .rd_en     (rd_en),
      .rd_addr   (rd_addr[TAW-1:0]),
      .rd_px     (pt_data[YW +: XW]),
      .rd_py     (pt_data[YW-1:0]),
      .rd_desc   (desc)
    );
    assign rd_data = {desc, pt_data};
  end else begin : gen_no_brief
    assign publish = 1'b0;
    assign rd_data = pt_data;
    logic unused_brief;
    assign unused_brief = ^{new_best, wr_bank, q_user, q_last, q_w, q_h, q_s};
  end

  // ---- response stream (border 0); the pipeline advances when its slice (and the NMS
  // window) can take a beat
  logic [33:0] out_word;

  tarmac_skid_buffer #(
    .DATA_W (34)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({o_user, o_last, o_full ? r : 32'sd0}),
    .s_axis_tvalid (r_valid && nms_ready),
    .s_axis_tready (out_ready),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign adv          = out_ready && nms_ready;

  logic unused;
  assign unused = win_eof;  // the frame's end is found again where the sort unit needs it
  assign m_axis_tdata = out_word[31:0];
  assign m_axis_tlast = out_word[32];
  assign m_axis_tuser = out_word[33];

endmodule

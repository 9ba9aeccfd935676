// SPDX-License-Identifier: Apache-2.0
// Infrared front-end: 16->10-bit pre-histogram and CLAHE (10->8 bits), one pixel per clock.
//
// Thesis §4.2.2: the histograms of frame N (one 1024-bin histogram per TILE_W x TILE_H
// tile, in one block RAM) are turned into LUTs during the vertical blanking after it
// (tarmac_clahe_build) and applied to frame N+1 by bilinear interpolation between the four
// neighbouring tile LUTs (four parity banks, so the four reads of a pixel hit four RAMs; two
// pages each, ping-pong). The pre-histogram keeps the 10 bits from the most significant set
// bit of the last committed frame's maximum (§4.2.2.1), so the stream never waits for it;
// the LUTs remember the shift they were built with and the lookup uses that one, so a
// change of scope never misaligns a LUT. Contract, arithmetic and timing: docs/cores/clahe.md;
// bit-exact model: tarmac.models.clahe.
//
// Pixel path: S0 (input register, position) -> S1 (tile, weights, LUT addresses) ->
// S2 (LUT block RAM read) -> S2R (read word registered) -> S3A (select, borders) ->
// S3B (horizontal lerp) -> S4A (vertical difference) -> S4P (vertical product) ->
// S4B (vertical sum, rounding) ->
// skid buffer. All stages advance together when the skid buffer can take a beat.
module tarmac_clahe #(
  parameter int MAX_W  = 1024,  // widest frame (cfg_width <= MAX_W)
  parameter int MAX_H  = 768,   // tallest frame
  parameter int TILE_W = 256,   // tile width, power of two 2..256 (thesis: 256)
  parameter int TILE_H = 256    // tile height, power of two 2..256
) (
  input  logic        clk,
  input  logic        rst,            // synchronous, active high; starts the histogram clear
  // per-frame settings, captured at the input's start-of-frame handshake
  input  logic [15:0] cfg_width,      // 1 .. MAX_W
  input  logic [15:0] cfg_height,     // 1 .. MAX_H
  input  logic [15:0] cfg_clip,       // clip factor, Q8.8: 1 + alpha/100*(Smax-1) (eq. 2.16)
  input  logic [2:0]  cfg_smooth,     // LUT temporal smoothing 2^-k (0 = off)
  input  logic [10:0] cfg_flat_bins,  // flat frame below this many significant bins (0 = off)
  // 16-bit thermal video in
  input  logic [15:0] s_axis_tdata,
  input  logic        s_axis_tvalid,
  output logic        s_axis_tready,
  input  logic        s_axis_tuser,   // start of frame
  input  logic        s_axis_tlast,   // end of line
  // 8-bit enhanced video out
  output logic [7:0]  m_axis_tdata,
  output logic        m_axis_tvalid,
  input  logic        m_axis_tready,
  output logic        m_axis_tuser,
  output logic        m_axis_tlast,
  // status
  output logic [2:0]  status_err,     // sticky: [0] malformed frame, [1] short blanking, [2] flat frame
  input  logic        err_clear,      // clears status_err
  output logic        status_busy,    // LUT build or histogram clear in progress
  output logic        status_lut_valid  // LUTs exist (the output is equalised)
);

  localparam int Bins    = 1024;
  localparam int TWL     = $clog2(TILE_W);
  localparam int THL     = $clog2(TILE_H);
  localparam int FBX     = TWL + 1;                 // weight bits: 1/(2*TILE_W) steps
  localparam int FBY     = THL + 1;
  localparam int MaxNtx  = (MAX_W + TILE_W - 1) / TILE_W;
  localparam int MaxNty  = (MAX_H + TILE_H - 1) / TILE_H;
  localparam int HX      = (MaxNtx + 1) / 2;
  localparam int HY      = (MaxNty + 1) / 2;
  localparam int CntW    = $clog2(TILE_W * TILE_H + 1);
  localparam int HDepth  = MaxNtx * MaxNty * Bins;
  localparam int HAddrW  = $clog2(HDepth);
  localparam int PageW   = HX * HY * Bins;          // words of one LUT page per bank
  localparam int LDepth  = 2 * PageW;
  localparam int LAddrW  = $clog2(LDepth);
  localparam int ResetShift = 6;
  localparam int TXW     = $clog2(MaxNtx + 1) + 1;  // a tile index 0 .. MaxNtx (and its compares)
  localparam int TYW     = $clog2(MaxNty + 1) + 1;

  if (TILE_W < 2 || TILE_W > 256 || (TILE_W & (TILE_W - 1)) != 0) begin : gen_bad_tw
    $fatal(1, "tarmac_clahe: TILE_W must be a power of two within 2..256 (got %0d)", TILE_W);
  end
  if (TILE_H < 2 || TILE_H > 256 || (TILE_H & (TILE_H - 1)) != 0) begin : gen_bad_th
    $fatal(1, "tarmac_clahe: TILE_H must be a power of two within 2..256 (got %0d)", TILE_H);
  end
  if (MAX_W < 1 || MAX_W > 32767 || MAX_H < 1 || MAX_H > 32767) begin : gen_bad_max
    $fatal(1, "tarmac_clahe: MAX_W, MAX_H must be within 1..32767 (got %0d, %0d)", MAX_W, MAX_H);
  end

  // ------------------------------------------------------------------ state between frames
  logic        active_page_q;   // LUT page the pixels read
  logic        lut_valid_q;
  logic [2:0]  lut_shift_q;     // pre-histogram shift the committed LUTs were built with
  logic [15:0] lut_ntx_q, lut_nty_q;
  logic [2:0]  hist_shift_q;    // pre-histogram shift of the next frame's histograms
  logic        hist_dirty_q;    // histogram RAM holds counts of no complete clean frame
  logic        in_frame_q;
  logic [15:0] x_q, y_q;        // position of the next pixel
  logic        frame_err_q;
  logic [15:0] max_q;           // maximum of the current frame (16-bit)
  logic [2:0]  err_q;
  logic        start_q, start_clear_q;
  // settings of the current input frame
  logic [15:0] f_w_q, f_h_q, f_clip_q, f_ntx_q, f_nty_q;
  logic [15:0] f_wm1_q, f_hm1_q;  // f_w_q - 1, f_h_q - 1 (loaded with them at SOF)
  logic [2:0]  f_smooth_q, f_hs_q, f_lks_q;
  logic [10:0] f_flat_q;
  logic        f_clean_q, f_page_q, f_lkv_q;

  logic        adv;             // the pixel pipeline moves
  logic        hs;              // input handshake
  logic        build_busy_next, build_done, build_commit, build_flat;
  logic        busy;            // a build is running or about to start
  logic        busy_q;          // = build busy || start_q || start_clear_q, as a register

  assign hs   = s_axis_tvalid && adv;
  // busy drives the start decision at a frame's end, the SOF bookkeeping and the build's
  // cancel; from the build's state decode it was the ECP5 critical path (11 levels into
  // start_clear_q, 134.8 MHz), so it is a register holding exactly that OR one clock early:
  // the build's next busy, or a start pulse next clock (after reset, or at any frame end).
  assign busy = busy_q;

  // ------------------------------------------------------------------ input beat decode
  logic        sof, take, row_end, frame_end, beat_err;
  logic        px_last, py_last;  // px == width - 1, py == height - 1
  logic [15:0] px, py;
  logic [TXW-1:0] cur_ntx;
  logic [TYW-1:0] cur_nty;
  logic [2:0]  cur_hs, cur_lks;
  logic        cur_page, cur_lkv;
  logic [15:0] new_ntx, new_nty;

  // A size outside 1 .. MAX is clamped into it and the frame counts as malformed (the
  // histogram and LUT addresses must stay inside their RAMs whatever the settings).
  logic [15:0] new_w, new_h;
  logic        cfg_bad;
  assign new_w   = (cfg_width == 16'd0) ? 16'd1 : (cfg_width > 16'(MAX_W) ? 16'(MAX_W) : cfg_width);
  assign new_h   = (cfg_height == 16'd0) ? 16'd1 : (cfg_height > 16'(MAX_H) ? 16'(MAX_H) : cfg_height);
  assign cfg_bad = (new_w != cfg_width) || (new_h != cfg_height);
  assign new_ntx = 16'((32'(new_w) + 32'(TILE_W) - 32'd1) >> TWL);
  assign new_nty = 16'((32'(new_h) + 32'(TILE_H) - 32'd1) >> THL);

  always_comb begin
    sof      = s_axis_tuser;
    take     = sof || in_frame_q;
    px       = sof ? 16'd0 : x_q;
    py       = sof ? 16'd0 : y_q;
    cur_ntx  = TXW'(sof ? new_ntx : f_ntx_q);  // <= MaxNtx: the clamped width
    cur_nty  = TYW'(sof ? new_nty : f_nty_q);
    cur_hs   = sof ? hist_shift_q : f_hs_q;
    cur_lks  = sof ? lut_shift_q : f_lks_q;
    cur_page = sof ? active_page_q : f_page_q;
    cur_lkv  = sof ? (lut_valid_q && lut_ntx_q == new_ntx && lut_nty_q == new_nty) : f_lkv_q;
    // Last column and row: at SOF px = py = 0, so they are new_w == 1 and new_h == 1; else
    // the counters against the frame's size - 1 from registers (f_w_q - 1 subtracted in the
    // path, through beat_err into start_q, was the ECP5 critical path at 138 MHz).
    px_last  = sof ? (new_w == 16'd1) : (x_q == f_wm1_q);
    py_last  = sof ? (new_h == 16'd1) : (y_q == f_hm1_q);
    row_end  = s_axis_tlast || px_last;
    frame_end = take && row_end && py_last;
    // a beat outside any frame, a start of frame cutting the previous one short or with a
    // size out of range, or a tlast that disagrees with the width
    beat_err = !take || (sof && (in_frame_q || cfg_bad))
            || (take && (s_axis_tlast != px_last));
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q    <= 1'b0;
      x_q           <= '0;
      y_q           <= '0;
      frame_err_q   <= 1'b0;
      err_q         <= '0;
      start_q       <= 1'b0;
      start_clear_q <= 1'b1;   // clear the histogram RAM after reset
      busy_q        <= 1'b1;
      hist_dirty_q  <= 1'b1;
      f_clean_q     <= 1'b0;
    end else begin
      start_q       <= 1'b0;
      start_clear_q <= 1'b0;
      busy_q        <= build_busy_next || (hs && frame_end);  // frame_end: start_q or start_clear_q
      if (err_clear) err_q <= '0;
      if (build_done) hist_dirty_q <= 1'b0;
      if (build_flat) err_q[2] <= 1'b1;
      if (hs) begin
        if (beat_err) err_q[0] <= 1'b1;
        if (sof) begin
          if (busy) err_q[1] <= 1'b1;      // blanking too short: the build is abandoned
          f_clean_q <= !busy && !hist_dirty_q && !in_frame_q;
          if (busy || in_frame_q) hist_dirty_q <= 1'b1;
          f_w_q      <= new_w;
          f_h_q      <= new_h;
          f_wm1_q    <= new_w - 16'd1;
          f_hm1_q    <= new_h - 16'd1;
          f_clip_q   <= cfg_clip;
          f_smooth_q <= cfg_smooth;
          f_flat_q   <= cfg_flat_bins;
          f_ntx_q    <= new_ntx;
          f_nty_q    <= new_nty;
          f_hs_q     <= cur_hs;
          f_lks_q    <= cur_lks;
          f_page_q   <= cur_page;
          f_lkv_q    <= cur_lkv;
          frame_err_q <= 1'b0;
        end
        if (take) begin
          if (beat_err) frame_err_q <= 1'b1;
          if (row_end) begin
            x_q <= '0;
            if (frame_end) begin
              in_frame_q <= 1'b0;
              // Build from a clean, well-formed frame; otherwise only clear the RAM.
              if ((sof ? (!busy && !hist_dirty_q && !in_frame_q) : f_clean_q)
                  && !(sof ? 1'b0 : frame_err_q) && !beat_err) begin
                start_q <= 1'b1;
              end else begin
                start_clear_q <= 1'b1;
              end
            end else begin
              in_frame_q <= 1'b1;
              y_q <= py + 16'd1;
            end
          end else begin
            in_frame_q <= 1'b1;
            x_q <= px + 16'd1;
            y_q <= py;  // a start of frame restarts the rows
          end
        end
      end
    end
  end

  // frame maximum (for the next scope) and the LUT state, updated at commit
  always_ff @(posedge clk) begin
    if (hs && take) max_q <= (sof || s_axis_tdata > max_q) ? s_axis_tdata : max_q;
  end

  logic [2:0] max_shift;
  always_comb begin
    max_shift = 3'd0;
    for (int b = 10; b < 16; b++) begin
      if (max_q[b]) max_shift = 3'(b - 9);
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      active_page_q <= 1'b0;
      lut_valid_q   <= 1'b0;
      lut_shift_q   <= 3'(ResetShift);
      hist_shift_q  <= 3'(ResetShift);
      lut_ntx_q     <= '0;
      lut_nty_q     <= '0;
    end else if (build_commit) begin
      active_page_q <= !active_page_q;
      lut_valid_q   <= 1'b1;
      lut_shift_q   <= f_hs_q;
      lut_ntx_q     <= f_ntx_q;
      lut_nty_q     <= f_nty_q;
      if (max_q != 16'd0) hist_shift_q <= max_shift;
    end
  end

  // ------------------------------------------------------------------ histogram RAM
  // One block RAM per tile (1024 x CntW: one DP16KD / RAMB18E1 at 18 bits), read through the
  // RAM's own output register (a block RAM read without it is 4.26 ns on ECP5, too slow to
  // put the bank multiplexer behind). Read-modify-write at one pixel per clock: h0 reads,
  // h2 has the bank outputs, h3 the multiplexed word (hd_q) and computes count+1, and the
  // write port registers it (written one clock later, from flops). The four pixels right
  // behind one of the same bin read before its write lands: forward the last four results
  // (w1 newest). Which one to forward is decided one clock early, on h2's address, so the
  // address compares are off the increment's path.
  localparam int NTiles = MaxNtx * MaxNty;
  localparam int TSelW  = (NTiles > 1) ? $clog2(NTiles) : 1;

  logic              h0_v_q, h1_v_q, h2_v_q, h3_v_q, w1_v_q, w2_v_q, w3_v_q;
  logic [HAddrW-1:0] h0_a_q, h1_a_q, h2_a_q, h3_a_q, w1_a_q, w2_a_q, w3_a_q;
  logic [CntW-1:0]   w1_d_q, w2_d_q, w3_d_q, w4_d_q, h_rd_word, hd_q, h3_new;
  logic              fw1_q, fw2_q, fw3_q, fw4_q;   // h3's bin is w1's / w2's / w3's / w4's
  logic              hw_en_q;
  logic [HAddrW-1:0] hw_addr_q;
  logic [CntW-1:0]   hw_data_q;
  logic [9:0]        h_bin;
  logic [15:0]       h_shifted;
  logic [HAddrW-1:0] h_addr;
  logic              bh_rd_en, bh_wr_en;
  logic [HAddrW-1:0] bh_rd_addr, bh_wr_addr;
  logic              hr_en;
  logic [HAddrW-1:0] hr_addr;
  logic [TSelW-1:0]  hr_sel1_q, hr_sel2_q;     // bank of the word in the latch / output register
  logic [CntW-1:0]   hb_out [1 << TSelW];

  function automatic logic [TSelW-1:0] tile_of(input logic [HAddrW-1:0] a);
    tile_of = TSelW'(32'(a) >> 10);
  endfunction

  assign h_shifted = s_axis_tdata >> cur_hs;
  assign h_bin     = (h_shifted > 16'd1023) ? 10'd1023 : h_shifted[9:0];
  assign h_addr    = HAddrW'((32'(py >> THL) * 32'(MaxNtx) + 32'(px >> TWL)) * 32'(Bins) + 32'(h_bin));
  assign hr_en     = h0_v_q || bh_rd_en;
  assign hr_addr   = h0_v_q ? h0_a_q : bh_rd_addr;

  always_ff @(posedge clk) begin
    if (rst) begin
      h0_v_q  <= 1'b0;
      h1_v_q  <= 1'b0;
      h2_v_q  <= 1'b0;
      h3_v_q  <= 1'b0;
      w1_v_q  <= 1'b0;
      w2_v_q  <= 1'b0;
      w3_v_q  <= 1'b0;
      fw1_q   <= 1'b0;
      fw2_q   <= 1'b0;
      fw3_q   <= 1'b0;
      fw4_q   <= 1'b0;
      hw_en_q <= 1'b0;
    end else begin
      h0_v_q  <= hs && take;
      h1_v_q  <= h0_v_q;
      h2_v_q  <= h1_v_q;
      h3_v_q  <= h2_v_q;
      w1_v_q  <= h3_v_q;
      w2_v_q  <= w1_v_q;
      w3_v_q  <= w2_v_q;
      // next clock h2 is h3, h3 is w1, w1 is w2, w2 is w3, w3 is w4
      fw1_q   <= h2_v_q && h3_v_q && h2_a_q == h3_a_q;
      fw2_q   <= h2_v_q && w1_v_q && h2_a_q == w1_a_q;
      fw3_q   <= h2_v_q && w2_v_q && h2_a_q == w2_a_q;
      fw4_q   <= h2_v_q && w3_v_q && h2_a_q == w3_a_q;
      hw_en_q <= h3_v_q || bh_wr_en;
    end
    h0_a_q <= h_addr;
    h1_a_q <= h0_a_q;
    h2_a_q <= h1_a_q;
    h3_a_q <= h2_a_q;
    if (hr_en) hr_sel1_q <= tile_of(hr_addr);
    hr_sel2_q <= hr_sel1_q;
    hd_q   <= h_rd_word;
    w1_a_q <= h3_a_q;
    w1_d_q <= h3_new;
    w2_a_q <= w1_a_q;
    w2_d_q <= w1_d_q;
    w3_a_q <= w2_a_q;
    w3_d_q <= w2_d_q;
    w4_d_q <= w3_d_q;
    hw_addr_q <= h3_v_q ? h3_a_q : bh_wr_addr;
    hw_data_q <= h3_v_q ? h3_new : CntW'(0);
  end

  assign h3_new    = (fw1_q ? w1_d_q : fw2_q ? w2_d_q : fw3_q ? w3_d_q : fw4_q ? w4_d_q : hd_q) + CntW'(1);
  assign h_rd_word = hb_out[hr_sel2_q];

  genvar gt;
  for (gt = 0; gt < (1 << TSelW); gt++) begin : gen_hbank
    if (gt < NTiles) begin : gen_ram
      tarmac_sdp_ram_oreg #(.DATA_W(CntW), .DEPTH(Bins)) u_hist (
        .clk     (clk),
        .wr_en   (hw_en_q && tile_of(hw_addr_q) == TSelW'(gt)),
        .wr_addr (hw_addr_q[9:0]),
        .wr_data (hw_data_q),
        .rd_en   (hr_en),
        .rd_addr (hr_addr[9:0]),
        .out_en  (1'b1),
        .rd_data (hb_out[gt])
      );
    end else begin : gen_none
      assign hb_out[gt] = '0;   // no such tile
    end
  end

  // ------------------------------------------------------------------ LUT build
  logic              l_own, bl_rd_en, bl_wr_en;
  logic [1:0]        bl_bank;
  logic [LAddrW-1:0] bl_rd_addr, bl_wr_addr;
  logic [7:0]        bl_wr_data;
  logic [31:0]       lut_rd_data;
  logic              pipe_empty;
  logic              s0_v_q, s1_v_q, s2_v_q, s2r_v_q, s4_v_q;

  assign pipe_empty = !s0_v_q && !s1_v_q && !s2_v_q && !s2r_v_q;

  tarmac_clahe_build #(
    .TILE_W (TILE_W), .TILE_H (TILE_H), .MAX_NTX (MaxNtx), .MAX_NTY (MaxNty),
    .HX (HX), .HY (HY), .CNT_W (CntW), .HADDR_W (HAddrW), .LADDR_W (LAddrW)
  ) u_build (
    .clk         (clk),
    .rst         (rst),
    .start       (start_q),
    .start_clear (start_clear_q),
    .cancel      (hs && sof && busy),
    .f_w         (f_w_q),
    .f_h         (f_h_q),
    .f_clip      (f_clip_q),
    .f_smooth    (f_smooth_q),
    .f_flat      (f_flat_q),
    .f_ntx       (f_ntx_q),
    .f_nty       (f_nty_q),
    .smooth_ok   (lut_valid_q && lut_shift_q == f_hs_q && lut_ntx_q == f_ntx_q && lut_nty_q == f_nty_q),
    .pipe_empty  (pipe_empty),
    .active_page (active_page_q),
    .h_rd_en     (bh_rd_en),
    .h_rd_addr   (bh_rd_addr),
    .h_rd_data   (hd_q),
    .h_wr_en     (bh_wr_en),
    .h_wr_addr   (bh_wr_addr),
    .l_own       (l_own),
    .l_bank      (bl_bank),
    .l_rd_en     (bl_rd_en),
    .l_rd_addr   (bl_rd_addr),
    .l_rd_data   (lut_rd_data),
    .l_wr_en     (bl_wr_en),
    .l_wr_addr   (bl_wr_addr),
    .l_wr_data   (bl_wr_data),
    .busy_next   (build_busy_next),
    .done        (build_done),
    .commit      (build_commit),
    .flat        (build_flat)
  );

  // ------------------------------------------------------------------ pixel pipeline
  logic        skid_ready;
  assign adv = skid_ready;
  assign s_axis_tready = adv;

  // S0: the accepted beat with its position and its frame's lookup settings
  logic [15:0] s0_pix_q;
  logic [16:0] s0_ux_q, s0_uy_q;   // position + half a tile (see S1)
  logic [TXW-1:0] s0_ntx_q;
  logic [TYW-1:0] s0_nty_q;
  logic [2:0]  s0_lks_q;
  logic        s0_page_q, s0_lkv_q, s0_user_q, s0_last_q;

  always_ff @(posedge clk) begin
    if (rst) s0_v_q <= 1'b0;
    else if (adv) s0_v_q <= s_axis_tvalid && take;
    if (adv) begin
      s0_pix_q  <= s_axis_tdata;
      s0_ux_q   <= 17'(px) + 17'(TILE_W / 2);
      s0_uy_q   <= 17'(py) + 17'(TILE_H / 2);
      s0_ntx_q  <= cur_ntx;
      s0_nty_q  <= cur_nty;
      s0_lks_q  <= cur_lks;
      s0_page_q <= cur_page;
      s0_lkv_q  <= cur_lkv;
      s0_user_q <= sof;
      s0_last_q <= row_end;
    end
  end

  // S1: tile pair and weight per axis. Pixel centre at 2x+1 in half pixels, tile t's centre
  // at (2t+1)*TILE: d = 2x + 1 - TILE, t0 = d >> FBX (arithmetic), weight of t0+1 = d mod 2*TILE.
  // Computed without the subtraction: with u = x + TILE/2 (added in S0), t1 = t0 + 1 =
  // u >> log2(TILE) and d mod 2*TILE = 2*(u mod TILE) + 1. Tile indices are carried at their
  // own narrow widths (this stage at 16-18 bits was the ECP5 critical path, 112 MHz).
  logic [TXW-1:0] t1x;   // right tile of the pair, 0 .. MaxNtx (t0 = t1x - 1)
  logic [TYW-1:0] t1y;   // lower tile of the pair
  logic [FBX-1:0] fx;
  logic [FBY-1:0] fy;
  logic           x0odd, y0odd, xl, xr, yt, yb;
  logic [9:0]     s0_v10;
  logic [15:0]    s0_sh;

  assign t1x   = TXW'(s0_ux_q >> TWL);
  assign t1y   = TYW'(s0_uy_q >> THL);
  assign fx    = {s0_ux_q[TWL-1:0], 1'b1};
  assign fy    = {s0_uy_q[THL-1:0], 1'b1};
  assign x0odd = !t1x[0];
  assign y0odd = !t1y[0];
  assign xl    = (t1x == '0);          // t0 < 0
  assign xr    = (t1x >= s0_ntx_q);    // t1 > n - 1
  assign yt    = (t1y == '0);
  assign yb    = (t1y >= s0_nty_q);
  assign s0_sh  = s0_pix_q >> s0_lks_q;
  assign s0_v10 = (s0_sh > 16'd1023) ? 10'd1023 : s0_sh[9:0];

  // the tiles t0 = t1 - 1 and t1 clamped into 0 .. n-1 (a value read there for a missing
  // tile is replaced at S3A); xe/xo: the even / odd one of the pair
  logic [TXW-1:0] cx0, cx1, xe, xo;
  logic [TYW-1:0] cy0, cy1, ye, yo;
  always_comb begin
    cx0 = xl ? '0 : (t1x > s0_ntx_q ? s0_ntx_q - 1'b1 : t1x - 1'b1);
    cx1 = xr ? s0_ntx_q - 1'b1 : t1x;
    cy0 = yt ? '0 : (t1y > s0_nty_q ? s0_nty_q - 1'b1 : t1y - 1'b1);
    cy1 = yb ? s0_nty_q - 1'b1 : t1y;
    xe  = x0odd ? cx1 : cx0;
    xo  = x0odd ? cx0 : cx1;
    ye  = y0odd ? cy1 : cy0;
    yo  = y0odd ? cy0 : cy1;
  end

  // word of tile (tx, ty) in its parity bank: {page and tile (ty/2, tx/2), bin}
  function automatic logic [LAddrW-1:0] lut_addr(input logic page, input logic [TYW-1:0] ty,
                                                 input logic [TXW-1:0] tx, input logic [9:0] v);
    logic [LAddrW-11:0] idx;
    idx = (LAddrW - 10)'(32'(page) * 32'(HX * HY) + 32'(ty >> 1) * 32'(HX) + 32'(tx >> 1));
    lut_addr = {idx, v};
  endfunction

  logic [LAddrW-1:0] s1_addr_q [4];
  logic [FBX-1:0]    s1_fx_q;
  logic [FBY-1:0]    s1_fy_q;
  logic              s1_xodd_q, s1_yodd_q, s1_xl_q, s1_xr_q, s1_yt_q, s1_yb_q;
  logic              s1_lkv_q, s1_user_q, s1_last_q;
  logic [7:0]        s1_lin_q;

  always_ff @(posedge clk) begin
    if (rst) s1_v_q <= 1'b0;
    else if (adv) s1_v_q <= s0_v_q;
    if (adv) begin
      s1_addr_q[0] <= lut_addr(s0_page_q, ye, xe, s0_v10);
      s1_addr_q[1] <= lut_addr(s0_page_q, ye, xo, s0_v10);
      s1_addr_q[2] <= lut_addr(s0_page_q, yo, xe, s0_v10);
      s1_addr_q[3] <= lut_addr(s0_page_q, yo, xo, s0_v10);
      s1_fx_q   <= fx;
      s1_fy_q   <= fy;
      s1_xodd_q <= x0odd;
      s1_yodd_q <= y0odd;
      s1_xl_q   <= xl;
      s1_xr_q   <= xr;
      s1_yt_q   <= yt;
      s1_yb_q   <= yb;
      s1_lkv_q  <= s0_lkv_q;
      s1_lin_q  <= s0_v10[9:2];
      s1_user_q <= s0_user_q;
      s1_last_q <= s0_last_q;
    end
  end

  // S2: the four LUT banks (bank b = {y parity, x parity}), read port shared with the build.
  // The read word is registered once more (S2R) before any logic: a deep block RAM's
  // clock-to-output plus its bank multiplexer is most of a 150 MHz cycle on ECP5.
  logic [7:0] lut_q [4];
  logic [7:0] lut_r_q [4];
  genvar gb;
  for (gb = 0; gb < 4; gb++) begin : gen_bank
    tarmac_sdp_ram #(.DATA_W(8), .DEPTH(LDepth), .RW_CHECK(1'b0)) u_lut (
      .clk     (clk),
      .wr_en   (bl_wr_en && bl_bank == 2'(gb)),
      .wr_addr (bl_wr_addr),
      .wr_data (bl_wr_data),
      .rd_en   (l_own ? (bl_rd_en && bl_bank == 2'(gb)) : adv),
      .rd_addr (l_own ? bl_rd_addr : s1_addr_q[gb]),
      .rd_data (lut_q[gb])
    );
    always_ff @(posedge clk) begin
      if (l_own || adv) lut_r_q[gb] <= lut_q[gb];
    end
    assign lut_rd_data[8*gb +: 8] = lut_r_q[gb];
  end

  // control of the pixel whose LUT words are in lut_q (S2) and in lut_r_q (S2R)
  typedef struct packed {
    logic [FBX-1:0] fx;
    logic [FBY-1:0] fy;
    logic           xodd, yodd, xl, xr, yt, yb, lkv, user, last;
    logic [7:0]     lin;
  } ctl_t;
  ctl_t s1_ctl, s2_ctl_q, s2r_ctl_q;
  assign s1_ctl = {s1_fx_q, s1_fy_q, s1_xodd_q, s1_yodd_q, s1_xl_q, s1_xr_q, s1_yt_q, s1_yb_q,
                   s1_lkv_q, s1_user_q, s1_last_q, s1_lin_q};  // field order of ctl_t

  always_ff @(posedge clk) begin
    if (rst) begin
      s2_v_q  <= 1'b0;
      s2r_v_q <= 1'b0;
    end else if (adv) begin
      s2_v_q  <= s1_v_q;
      s2r_v_q <= s2_v_q;
    end
    if (adv) begin
      s2_ctl_q  <= s1_ctl;
      s2r_ctl_q <= s2_ctl_q;
    end
  end

  // S3A: pick the four values (a b / c d = tiles (x0,y0) (x1,y0) / (x0,y1) (x1,y1)) and
  // clamp the borders (a missing tile takes its in-range neighbour's value)
  logic [7:0] row0_e, row0_o, row1_e, row1_o;  // row of tile y0 / y1, even / odd x bank
  logic [7:0] va, vb, vc, vd, va0, vb0, vc0, vd0;

  always_comb begin
    // y0 even -> row y0 in banks 0/1; y0 odd -> banks 2/3
    row0_e = s2r_ctl_q.yodd ? lut_r_q[2] : lut_r_q[0];
    row0_o = s2r_ctl_q.yodd ? lut_r_q[3] : lut_r_q[1];
    row1_e = s2r_ctl_q.yodd ? lut_r_q[0] : lut_r_q[2];
    row1_o = s2r_ctl_q.yodd ? lut_r_q[1] : lut_r_q[3];
    va0 = s2r_ctl_q.xodd ? row0_o : row0_e;
    vb0 = s2r_ctl_q.xodd ? row0_e : row0_o;
    vc0 = s2r_ctl_q.xodd ? row1_o : row1_e;
    vd0 = s2r_ctl_q.xodd ? row1_e : row1_o;
    va = s2r_ctl_q.xl ? vb0 : va0;
    vb = s2r_ctl_q.xr ? va0 : vb0;
    vc = s2r_ctl_q.xl ? vd0 : vc0;
    vd = s2r_ctl_q.xr ? vc0 : vd0;
    if (s2r_ctl_q.yt) begin
      va = vc;
      vb = vd;
    end
    if (s2r_ctl_q.yb) begin
      vc = va;
      vd = vb;
    end
  end

  logic              s3a_v_q;
  logic [7:0]        s3a_a_q, s3a_c_q;
  logic signed [8:0] s3a_dab_q, s3a_dcd_q;
  ctl_t              s3a_ctl_q;
  always_ff @(posedge clk) begin
    if (rst) s3a_v_q <= 1'b0;
    else if (adv) s3a_v_q <= s2r_v_q;
    if (adv) begin
      s3a_a_q   <= va;
      s3a_c_q   <= vc;
      s3a_dab_q <= $signed({1'b0, vb}) - $signed({1'b0, va});
      s3a_dcd_q <= $signed({1'b0, vd}) - $signed({1'b0, vc});
      s3a_ctl_q <= s2r_ctl_q;
    end
  end

  // S3B: lerp in x (exact): top = a*2T + (b - a)*fx
  logic signed [8+FBX+1:0] top_d, bot_d;
  assign top_d = $signed({2'b00, s3a_a_q, {FBX{1'b0}}}) + s3a_dab_q * $signed({1'b0, s3a_ctl_q.fx});
  assign bot_d = $signed({2'b00, s3a_c_q, {FBX{1'b0}}}) + s3a_dcd_q * $signed({1'b0, s3a_ctl_q.fx});

  logic                    s3_v_q;
  logic signed [8+FBX+1:0] s3_top_q, s3_bot_q;
  ctl_t                    s3_ctl_q;
  always_ff @(posedge clk) begin
    if (rst) s3_v_q <= 1'b0;
    else if (adv) s3_v_q <= s3a_v_q;
    if (adv) begin
      s3_top_q <= top_d;
      s3_bot_q <= bot_d;
      s3_ctl_q <= s3a_ctl_q;
    end
  end

  // S4A: the vertical difference; S4B: lerp in y, one rounding (half up) for both axes
  logic                    s4a_v_q;
  logic signed [8+FBX+1:0] s4a_top_q;
  logic signed [8+FBX:0]   s4a_d_q;   // |bot - top| <= 255 * 2^FBX: 18 bits for 256 (one DSP)
  /* verilator lint_off UNUSEDSIGNAL */  // the last stage uses only part of the control word
  ctl_t                    s4a_ctl_q;
  /* verilator lint_on UNUSEDSIGNAL */
  always_ff @(posedge clk) begin
    if (rst) s4a_v_q <= 1'b0;
    else if (adv) s4a_v_q <= s3_v_q;
    if (adv) begin
      s4a_top_q <= s3_top_q;
      s4a_d_q   <= (8 + FBX + 1)'(s3_bot_q - s3_top_q);
      s4a_ctl_q <= s3_ctl_q;
    end
  end

  // S4P: the product and the rounded top registered apart (one DSP, then the adder: the
  // product, 28-bit sum and output mux in one clock were the ECP5 critical path at 119 MHz)
  localparam int AccW = 8 + FBX + FBY + 3;
  logic signed [8+FBX+FBY+1:0] yprod;  // product at its own width: one multiplier
  assign yprod = s4a_d_q * $signed({1'b0, s4a_ctl_q.fy});

  logic                        s4p_v_q;
  logic signed [8+FBX+FBY+1:0] s4p_prod_q;
  logic signed [AccW-1:0]      s4p_base_q;  // top * 2^FBY + the half-up rounding term
  /* verilator lint_off UNUSEDSIGNAL */  // the last stage uses only part of the control word
  ctl_t                        s4p_ctl_q;
  /* verilator lint_on UNUSEDSIGNAL */
  always_ff @(posedge clk) begin
    if (rst) s4p_v_q <= 1'b0;
    else if (adv) s4p_v_q <= s4a_v_q;
    if (adv) begin
      s4p_prod_q <= yprod;
      s4p_base_q <= (AccW'(s4a_top_q) <<< FBY) + (AccW'(1) <<< (FBX + FBY - 1));
      s4p_ctl_q  <= s4a_ctl_q;
    end
  end

  /* verilator lint_off UNUSEDSIGNAL */  // the rounded-off fraction and the sign/guard bits
  logic signed [AccW-1:0] acc;
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]             interp;
  assign acc = s4p_base_q + AccW'(s4p_prod_q);
  assign interp = acc[FBX+FBY +: 8];

  logic [7:0] s4_d_q;
  logic       s4_user_q, s4_last_q;
  always_ff @(posedge clk) begin
    if (rst) s4_v_q <= 1'b0;
    else if (adv) s4_v_q <= s4p_v_q;
    if (adv) begin
      s4_d_q    <= s4p_ctl_q.lkv ? interp : s4p_ctl_q.lin;
      s4_user_q <= s4p_ctl_q.user;
      s4_last_q <= s4p_ctl_q.last;
    end
  end

  logic [9:0] skid_out;
  tarmac_skid_buffer #(.DATA_W(10)) u_skid (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({s4_user_q, s4_last_q, s4_d_q}),
    .s_axis_tvalid (s4_v_q),
    .s_axis_tready (skid_ready),
    .m_axis_tdata  (skid_out),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );
  assign m_axis_tdata = skid_out[7:0];
  assign m_axis_tlast = skid_out[8];
  assign m_axis_tuser = skid_out[9];

  assign status_err       = err_q;
  assign status_busy      = busy;
  assign status_lut_valid = lut_valid_q;

endmodule

// SPDX-License-Identifier: Apache-2.0
// Camera-belt pixel fetcher / combiner (thesis §4.5.2, Fig. 4.25: the pixel fetcher reads the
// classified images through a table into the occupancy grid; beyond the thesis, §7, a cell
// seen by two cameras combines both). The four classified images are held in block RAM; the
// table streams in; one measurement cell leaves per clock.
//
// Two phases, strictly alternating, chosen by the core (the other port's tready is low):
//   LOAD : one image frame on s_img (beat = one pixel position of the four cameras, lane k =
//          bits 8k+7:8k = camera k, nonzero = obstacle) is written, 1 bit per camera, at
//          address = beats since its SOF. It ends with the tlast of line cfg_img_h (captured
//          at its SOF with cfg_cam_en); the stored count min(beats, PIX_N) becomes the size.
//   FETCH: one table frame on s_tab (beat = {secondary[63:32], primary[31:0]}, a source word
//          valid[31] | camera[29:28] | address[21:0]), ends with the tlast of line cfg_grid_h
//          (captured at its SOF with cfg_l_occ / cfg_l_free). Per beat:
//            e(w) = (w[31] && cam_en[cam] && addr < size) ? (pixel ? l_occ : l_free) : 0
//            out  = e(primary) + e(secondary)     (signed 8-bit, exact: l_occ 0..63,
//                                                  l_free signed 7-bit)
//          with the beat's tuser / tlast (the output frame is the table frame, beat for beat).
// In each phase, beats before its port's SOF are dropped (err_sof); a SOF inside an
// unfinished frame restarts it (err_sof); image beats beyond PIX_N are not stored (err_ovf).
// Golden model: tarmac.models.belt.fetch_core (the kernel of fetch_combine). One cell per
// clock, latency 5 clocks (read, camera bit, bank, sum, output slice); one pixel per clock
// while loading.
module tarmac_belt_fetch #(
  parameter int PIX_N = 76800,                  // pixels per camera image (block RAM depth)
  parameter int AW    = $clog2(PIX_N)           // derived: pixel address width
) (
  input  logic              clk,
  input  logic              rst,                // synchronous, active high
  input  logic [31:0]       s_img_axis_tdata,   // four cameras' classified pixels, 8 bits each
  input  logic              s_img_axis_tvalid,
  output logic              s_img_axis_tready,
  input  logic              s_img_axis_tuser,
  input  logic              s_img_axis_tlast,
  /* verilator lint_off UNUSEDSIGNAL */
  input  logic [63:0]       s_tab_axis_tdata,   // {secondary, primary} source words
  /* verilator lint_on UNUSEDSIGNAL */
  input  logic              s_tab_axis_tvalid,
  output logic              s_tab_axis_tready,
  input  logic              s_tab_axis_tuser,
  input  logic              s_tab_axis_tlast,
  output logic [7:0]        m_axis_tdata,       // signed measurement, 1/16 nat
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic [3:0]        cfg_cam_en,         // } captured at the image SOF handshake
  input  logic [11:0]       cfg_img_h,          // }   (lines per image frame; 0 reads as 1)
  input  logic [11:0]       cfg_grid_h,         // } captured at the table SOF handshake
  input  logic [5:0]        cfg_l_occ,          // }   (lines per grid; 0 reads as 1)
  input  logic [6:0]        cfg_l_free,         // }   signed
  output logic              fetch_phase,        // 1: FETCH (the table port may be ready)
  input  logic              err_clear,
  output logic              err_sof,            // sticky: beats dropped before a SOF, SOF inside a frame
  output logic              err_ovf             // sticky: image beats beyond PIX_N
);

  if (PIX_N < 2 || PIX_N > (1 << 22)) begin : gen_bad_size
    $fatal(1, "tarmac_belt_fetch: PIX_N must be in 2 ... 2^22 (got %0d)", PIX_N);
  end

  localparam int CW = AW + 1;                   // stored count 0 ... PIX_N
  localparam logic [CW-1:0] PixN = CW'(PIX_N);

  logic fetch_q, adv, wlast_q;
  logic err_sof_q, err_ovf_q;
  assign fetch_phase = fetch_q;

  // ======================================================================== LOAD
  logic          img_acc, img_sof, img_keep, img_open_q;
  logic [CW-1:0] wcnt_q, waddr, size_q;
  logic [11:0]   irow_q, irow, img_h_q, img_h;
  logic [3:0]    en_q, en_new_q, en_new;
  logic          img_end, img_store;
  logic [3:0]    img_bits;

  assign s_img_axis_tready = !fetch_q;
  assign img_acc  = s_img_axis_tvalid && !fetch_q;
  assign img_sof  = s_img_axis_tuser;
  assign img_keep = img_sof || img_open_q;
  assign waddr    = img_sof ? '0 : wcnt_q;
  assign irow     = img_sof ? '0 : irow_q;
  assign img_h    = img_sof ? cfg_img_h : img_h_q;
  assign en_new   = img_sof ? cfg_cam_en : en_new_q;
  assign img_store = img_acc && img_keep && (waddr < PixN);
  assign img_end   = img_acc && img_keep && s_img_axis_tlast && (13'(irow) + 13'd1 >= 13'(img_h));
  assign img_bits  = {|s_img_axis_tdata[31:24], |s_img_axis_tdata[23:16],
                      |s_img_axis_tdata[15:8], |s_img_axis_tdata[7:0]};

  always_ff @(posedge clk) begin
    if (img_acc && img_keep) begin
      wcnt_q   <= (waddr < PixN) ? waddr + CW'(1) : waddr;
      irow_q   <= s_img_axis_tlast ? irow + 12'd1 : irow;
      img_h_q  <= img_h;
      en_new_q <= en_new;
    end
    if (img_end) begin
      size_q <= (waddr < PixN) ? waddr + CW'(1) : waddr;
      en_q   <= en_new;
    end
  end

  // ======================================================================== FETCH
  logic        tab_acc, tab_sof, tab_keep, tab_open_q, tab_end;
  logic [11:0] trow_q, trow, grid_h_q, grid_h;
  logic [5:0]  occ_q, occ;
  logic [6:0]  free_q, free;
  /* verilator lint_off UNUSEDSIGNAL */
  logic [31:0] w0, w1;                         // bits 30, 27:22 are not used
  /* verilator lint_on UNUSEDSIGNAL */

  // Not in the first FETCH clock: the image's last pixel is written then (the write side is
  // registered), so no read may meet it.
  assign s_tab_axis_tready = fetch_q && !wlast_q && adv;
  assign tab_acc  = s_tab_axis_tvalid && s_tab_axis_tready;
  assign tab_sof  = s_tab_axis_tuser;
  assign tab_keep = tab_sof || tab_open_q;
  assign trow     = tab_sof ? '0 : trow_q;
  assign grid_h   = tab_sof ? cfg_grid_h : grid_h_q;
  assign occ      = tab_sof ? cfg_l_occ : occ_q;
  assign free     = tab_sof ? cfg_l_free : free_q;
  assign tab_end  = tab_acc && tab_keep && s_tab_axis_tlast && (13'(trow) + 13'd1 >= 13'(grid_h));
  assign w0 = s_tab_axis_tdata[31:0];
  assign w1 = s_tab_axis_tdata[63:32];

  always_ff @(posedge clk) begin
    if (tab_acc && tab_keep) begin
      trow_q   <= s_tab_axis_tlast ? trow + 12'd1 : trow;
      grid_h_q <= grid_h;
      occ_q    <= occ;
      free_q   <= free;
    end
  end

  // ======================================================================== control
  always_ff @(posedge clk) begin
    if (rst) begin
      fetch_q    <= 1'b0;
      img_open_q <= 1'b0;
      tab_open_q <= 1'b0;
      err_sof_q  <= 1'b0;
      err_ovf_q  <= 1'b0;
    end else begin
      if (img_end) begin
        fetch_q    <= 1'b1;
        img_open_q <= 1'b0;
      end else if (img_acc && img_sof) begin
        img_open_q <= 1'b1;
      end
      if (tab_end) begin
        fetch_q    <= 1'b0;
        tab_open_q <= 1'b0;
      end else if (tab_acc && tab_sof) begin
        tab_open_q <= 1'b1;
      end
      err_sof_q <= (err_sof_q && !err_clear)
                   || (img_acc && (!img_keep || (img_sof && img_open_q)))
                   || (tab_acc && (!tab_keep || (tab_sof && tab_open_q)));
      err_ovf_q <= (err_ovf_q && !err_clear) || (img_acc && img_keep && !(waddr < PixN));
    end
  end
  assign err_sof = err_sof_q;
  assign err_ovf = err_ovf_q;

  // ======================================================================== image store
  // Two copies (one read port per source), written alike; 1 bit per camera per pixel, in
  // NB banks of BANK words (4096 x 4: one DP16KD each), so that no wide multiplexer follows
  // a block RAM's slow output: each bank's camera bit is registered first (stage 2), the
  // bank is chosen from those registers (stage 3). A read is issued at the table beat's
  // handshake, so the last read of a frame is done before the next image's first write
  // (the phases never overlap: no read-during-write).
  localparam int BANK = (PIX_N < 4096) ? PIX_N : 4096;
  localparam int NB   = (PIX_N + BANK - 1) / BANK;
  localparam int BW   = $clog2(BANK);
  localparam int NBW  = (NB > 1) ? $clog2(NB) : 1;
  logic [NB-1:0][3:0] rd0, rd1;
  logic [NBW-1:0]     wbank, rbank0, rbank1;
  if (NB > 1) begin : gen_banks
    assign wbank  = NBW'(waddr[AW-1:BW]);
    assign rbank0 = NBW'(w0[AW-1:BW]);
    assign rbank1 = NBW'(w1[AW-1:BW]);
  end else begin : gen_one_bank
    assign wbank  = '0;
    assign rbank0 = '0;
    assign rbank1 = '0;
  end
  // The write side is registered (address, data, one enable per bank a clock after the
  // beat): the write counter's compare with PIX_N and the bank decode do not reach the block
  // RAMs' enables in the same clock. The last pixel of an image is therefore written in the
  // first FETCH clock, in which the table port is held (wlast_q).
  logic [NB-1:0]  we_q;
  logic [BW-1:0]  waddr_q;
  logic [3:0]     wbits_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      we_q    <= '0;
      wlast_q <= 1'b0;
    end else begin
      for (int b = 0; b < NB; b++) we_q[b] <= img_store && (wbank == NBW'(b));
      wlast_q <= img_end;
    end
  end
  always_ff @(posedge clk) begin
    waddr_q <= waddr[BW-1:0];
    wbits_q <= img_bits;
  end
  for (genvar b = 0; b < NB; b++) begin : gen_store
    tarmac_sdp_ram #(.DATA_W (4), .DEPTH (BANK), .ADDR_W (BW), .RW_CHECK (1'b0)) u_ram0 (
      .clk (clk), .wr_en (we_q[b]), .wr_addr (waddr_q), .wr_data (wbits_q),
      .rd_en (tab_acc), .rd_addr (w0[BW-1:0]), .rd_data (rd0[b])
    );
    tarmac_sdp_ram #(.DATA_W (4), .DEPTH (BANK), .ADDR_W (BW), .RW_CHECK (1'b0)) u_ram1 (
      .clk (clk), .wr_en (we_q[b]), .wr_addr (waddr_q), .wr_data (wbits_q),
      .rd_en (tab_acc), .rd_addr (w1[BW-1:0]), .rd_data (rd1[b])
    );
  end

  // ---- stage 1 (with the RAM read): which sources count
  logic       v1_q, u1_q, l1_q, ok0_q, ok1_q;
  logic [1:0] cam0_q, cam1_q;
  logic [NBW-1:0] bank0_q, bank1_q;
  logic [5:0] occ1_q;
  logic [6:0] free1_q;
  logic       ok0, ok1;
  assign ok0 = w0[31] && en_q[w0[29:28]] && (23'(w0[21:0]) < 23'(size_q));
  assign ok1 = w1[31] && en_q[w1[29:28]] && (23'(w1[21:0]) < 23'(size_q));
  always_ff @(posedge clk) begin
    if (rst) begin
      v1_q <= 1'b0;
    end else if (adv) begin
      v1_q <= tab_acc && tab_keep;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      ok0_q   <= ok0;
      ok1_q   <= ok1;
      cam0_q  <= w0[29:28];
      cam1_q  <= w1[29:28];
      bank0_q <= rbank0;
      bank1_q <= rbank1;
      occ1_q  <= occ;
      free1_q <= free;
      u1_q    <= s_tab_axis_tuser;
      l1_q    <= s_tab_axis_tlast;
    end
  end

  // ---- stage 2: the camera's bit of every bank's word
  logic              v2_q, u2_q, l2_q, ok0_2q, ok1_2q;
  logic [NB-1:0]     pb0_2q, pb1_2q;
  logic [NBW-1:0]    bank0_2q, bank1_2q;
  logic [5:0]        occ2_q;
  logic [6:0]        free2_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v2_q <= 1'b0;
    end else if (adv) begin
      v2_q <= v1_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      for (int b = 0; b < NB; b++) begin
        pb0_2q[b] <= rd0[b][cam0_q];
        pb1_2q[b] <= rd1[b][cam1_q];
      end
      bank0_2q <= bank0_q;
      bank1_2q <= bank1_q;
      ok0_2q   <= ok0_q;
      ok1_2q   <= ok1_q;
      occ2_q   <= occ1_q;
      free2_q  <= free1_q;
      u2_q     <= u1_q;
      l2_q     <= l1_q;
    end
  end

  // ---- stage 3: the bank's bit (an address below the stored size names an existing bank)
  logic       v3_q, u3_q, l3_q, ok0_3q, ok1_3q, px0_3q, px1_3q;
  logic [5:0] occ3_q;
  logic [6:0] free3_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v3_q <= 1'b0;
    end else if (adv) begin
      v3_q <= v2_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      px0_3q  <= pb0_2q[bank0_2q];
      px1_3q  <= pb1_2q[bank1_2q];
      ok0_3q  <= ok0_2q;
      ok1_3q  <= ok1_2q;
      occ3_q  <= occ2_q;
      free3_q <= free2_q;
      u3_q    <= u2_q;
      l3_q    <= l2_q;
    end
  end

  // ---- stage 4: evidence of each source, the sum
  logic              v4_q, u4_q, l4_q;
  logic signed [7:0] sum4_q, e0, e1;
  assign e0 = !ok0_3q ? 8'sd0 : px0_3q ? $signed({2'b00, occ3_q}) : $signed({free3_q[6], free3_q});
  assign e1 = !ok1_3q ? 8'sd0 : px1_3q ? $signed({2'b00, occ3_q}) : $signed({free3_q[6], free3_q});
  always_ff @(posedge clk) begin
    if (rst) begin
      v4_q <= 1'b0;
    end else if (adv) begin
      v4_q <= v3_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      sum4_q <= e0 + e1;
      u4_q   <= u3_q;
      l4_q   <= l3_q;
    end
  end

  logic [9:0] out_word;
  tarmac_skid_buffer #(
    .DATA_W (10)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u4_q, l4_q, sum4_q}),
    .s_axis_tvalid (v4_q),
    .s_axis_tready (adv),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata = out_word[7:0];
  assign m_axis_tlast = out_word[8];
  assign m_axis_tuser = out_word[9];

endmodule

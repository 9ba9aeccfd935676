// SPDX-License-Identifier: Apache-2.0
// Harris points out of the SART top: the result bank of each published frame as a stream.
//
// When tarmac_harris publishes a frame (res_frame changes) the bank is read at one tile per
// clock into a FIFO, so the points leave as an AXI4-Stream whatever the consumer does and the
// bank is free again long before the next frame is published (a frame takes at least W*H
// clocks, the read NT clocks). A frame's points go out as one packet:
//   header (tuser = 1): [15:0] tiles_x, [31:16] tiles_y, [47:32] res_frame, [63:48] 0
//   one beat per tile, raster order of tiles: [31:0] response (signed), [46:32] x,
//                       [61:47] y, [62] valid, [63] 0
// With descriptors (DW > 0: tarmac_harris BRIEF = 64 * DW) each tile's beat is followed by
// DW descriptor beats, bits [64k+63:64k] of the descriptor in the k-th (bit i = BRIEF pair i;
// 0 where the point is too near the border to have one); a tile then takes 2 + DW clocks.
// tlast on the packet's last beat (the header alone when the frame has no tile). A frame whose
// packet does not fit in the FIFO's free space is dropped whole (dropped count, sticky flag):
// the bank cannot wait, and a partial packet would be worse than none.
module tarmac_sart_points #(
  parameter int XW      = 11,   // bits of a coordinate x (harris XW)
  parameter int YW      = 10,   // bits of y (harris YW)
  parameter int TILES_X = 8,    // tile columns of the bank index (harris TILES_X)
  parameter int TAW     = 6,    // bank address bits (harris RAW, K_BEST = 1)
  parameter int NT      = 48,   // bank entries
  parameter int DW      = 0,    // 64-bit descriptor words per tile (tarmac_harris BRIEF / 64)
  parameter int DEPTH   = 128   // FIFO words, >= NT * (1 + DW) + 2 (one whole packet and a spare)
) (
  input  logic                    clk,
  input  logic                    rst,
  // tarmac_harris result bank
  output logic                    rd_en,
  output logic [TAW-1:0]          rd_addr,
  input  logic [64*DW+1+32+XW+YW-1:0] rd_data,
  input  logic [15:0]             res_frame,
  input  logic [XW-1:0]           res_tiles_x,
  input  logic [YW-1:0]           res_tiles_y,
  // points stream
  output logic [63:0]             m_axis_tdata,
  output logic                    m_axis_tvalid,
  input  logic                    m_axis_tready,
  output logic                    m_axis_tuser,
  output logic                    m_axis_tlast,
  // status
  output logic [15:0]             sent,       // packets written to the FIFO since reset
  output logic [15:0]             dropped,    // packets dropped for want of room
  input  logic                    err_clear,
  output logic                    err_drop    // sticky: a packet was dropped
);
  localparam int CW = $clog2(DEPTH + 1);
  localparam int NW = $clog2(NT * (1 + DW) + 2);
  localparam int EW = 1 + 32 + XW + YW;
  localparam int KW = (DW > 1) ? $clog2(DW + 1) : 1;

  if (DEPTH < NT * (1 + DW) + 2) begin : gen_bad_depth  // a packet plus the one-word margin of room_q
    $fatal(1, "tarmac_sart_points: DEPTH %0d cannot hold a packet of %0d beats and a spare", DEPTH, NT * (1 + DW) + 1);
  end
  if (DW < 0 || DW > 4) begin : gen_bad_dw
    $fatal(1, "tarmac_sart_points: DW must be 0 ... 4 (descriptors of up to 256 bits)");
  end
  if (XW > 15 || YW > 15) begin : gen_bad_coord
    $fatal(1, "tarmac_sart_points: coordinates wider than the 15-bit packet fields");
  end

  logic [15:0]    seen_q;
  logic           busy_q;
  logic [XW-1:0]  tx_q, ntx_q;
  logic [YW-1:0]  ty_q, nty_q;
  logic [TAW-1:0] row_base_q;
  logic           pend_q, pend_last_q;   // a bank read returns this clock
  logic           hdr_v;
  logic [65:0]    push_d;
  logic           push_v;
  logic [CW-1:0]  count;
  logic           fifo_ready;
  logic [65:0]    fifo_out;
  logic           err_q;
  logic [15:0]    sent_q, dropped_q;
  logic           last_tile;
  logic           room;
  logic           issue;                 // a bank read this clock
  // descriptor beats of the tile read last (DW > 0): left_q still to push, desc_q the rest
  logic [KW-1:0]  left_q;
  logic [(DW > 0 ? 64 * DW : 64)-1:0] desc_q;
  logic           desc_last_q;           // they end the packet

  // The bank's frame tag, grid and the FIFO's free space are registered before the header
  // decision: the product and the comparison were the critical path on ECP5 (81.6 MHz,
  // 46 levels from res_tiles_x to the FIFO; then 78.7 MHz through the two multipliers of
  // res_tiles_x * res_tiles_y * (1 + DW) in one clock). The packet length is a per-frame
  // constant, so it is built over three clocks: the grid registered, its product, times the
  // words per tile; the room check one more. settle_q waits for all of them after a new
  // frame tag. room_q keeps one word of margin for the push of the clock before (count lags it).
  logic [15:0]   frame_q;
  logic [XW-1:0] txs_q;
  logic [YW-1:0] tys_q;
  logic [NW-1:0] tiles_q;    // txs_q * tys_q
  logic [NW-1:0] need_q;
  logic          room_q;
  logic [2:0]    stab_q;     // frame_q equal to the bank's tag for the last 1, 2, 3 clocks
  logic          settle_q;   // tiles_q, need_q and room_q are this frame's
  assign settle_q = &stab_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      stab_q  <= '0;
      frame_q <= '0;
      txs_q   <= '0;
      tys_q   <= '0;
      tiles_q <= '0;
      need_q  <= NW'(1);
      room_q  <= 1'b0;
    end else begin
      stab_q  <= {stab_q[1:0], frame_q == res_frame};
      frame_q <= res_frame;
      txs_q   <= res_tiles_x;
      tys_q   <= res_tiles_y;
      tiles_q <= NW'(txs_q) * NW'(tys_q);
      need_q  <= tiles_q * NW'(1 + DW) + NW'(1);
      room_q  <= (CW + 1)'(DEPTH) - (CW + 1)'(count) >= (CW + 1)'(need_q) + (CW + 1)'(1);
    end
  end
  // a newly published frame, once the previous packet's last bank word is in the FIFO and
  // room_q has been computed from this frame's need (one more clock after frame_q changes)
  assign hdr_v     = !busy_q && !pend_q && (left_q == '0) && (frame_q != seen_q) && settle_q;
  assign room      = room_q;
  assign last_tile = (tx_q == ntx_q - XW'(1)) && (ty_q == nty_q - YW'(1));
  // without descriptors a read every clock; with them the next read waits for the tile's
  // descriptor beats (the clock its point beat is pushed and the DW after it)
  assign issue     = busy_q && (DW == 0 || (!pend_q && left_q == '0));
  assign rd_en     = issue;
  assign rd_addr   = row_base_q + TAW'(tx_q);

  always_ff @(posedge clk) begin
    if (rst) begin
      seen_q      <= '0;
      busy_q      <= 1'b0;
      pend_q      <= 1'b0;
      pend_last_q <= 1'b0;
      tx_q        <= '0;
      ty_q        <= '0;
      ntx_q       <= '0;
      nty_q       <= '0;
      row_base_q  <= '0;
      err_q       <= 1'b0;
      sent_q      <= '0;
      dropped_q   <= '0;
    end else begin
      pend_q      <= issue;    // rd_data follows rd_en by one clock
      pend_last_q <= issue && last_tile;
      if (err_clear) err_q <= 1'b0;
      if (hdr_v) begin
        seen_q <= frame_q;
        if (room) begin
          sent_q     <= sent_q + 16'd1;
          busy_q     <= (txs_q != '0) && (tys_q != '0);
          ntx_q      <= txs_q;
          nty_q      <= tys_q;
          tx_q       <= '0;
          ty_q       <= '0;
          row_base_q <= '0;
        end else begin
          dropped_q <= dropped_q + 16'd1;
          err_q     <= 1'b1;
        end
      end else if (issue) begin
        if (last_tile) begin
          busy_q <= 1'b0;
        end else if (tx_q == ntx_q - XW'(1)) begin
          tx_q       <= '0;
          ty_q       <= ty_q + YW'(1);
          row_base_q <= row_base_q + TAW'(TILES_X);
        end else begin
          tx_q <= tx_q + XW'(1);
        end
      end
    end
  end

  // The FIFO word: {tuser, tlast, tdata}. A header and a bank word never meet in one clock
  // (hdr_v waits for the last bank word, pend_q).
  logic hdr_go;
  assign hdr_go = hdr_v && room;

  if (DW > 0) begin : gen_desc
    always_ff @(posedge clk) begin
      if (rst) begin
        left_q      <= '0;
        desc_q      <= '0;
        desc_last_q <= 1'b0;
      end else if (pend_q) begin
        left_q      <= KW'(DW);
        desc_q      <= rd_data[EW +: 64 * DW];
        desc_last_q <= pend_last_q;
      end else if (left_q != '0) begin
        left_q <= left_q - KW'(1);
        desc_q <= desc_q >> 64;
      end
    end
  end else begin : gen_no_desc
    assign left_q      = '0;
    assign desc_q      = '0;
    assign desc_last_q = 1'b0;
  end

  always_comb begin
    push_v = 1'b0;
    push_d = '0;
    if (pend_q) begin
      push_v = 1'b1;
      push_d[63:0] = {1'b0, rd_data[XW+YW+32], 15'(rd_data[YW-1:0]), 15'(rd_data[XW+YW-1:YW]),
                      rd_data[XW+YW+31:XW+YW]};
      push_d[64]   = pend_last_q && DW == 0;
    end else if (left_q != '0) begin
      push_v = 1'b1;
      push_d[63:0] = desc_q[63:0];
      push_d[64]   = desc_last_q && left_q == KW'(1);
    end else if (hdr_go) begin
      push_v = 1'b1;
      push_d[63:0] = {16'd0, frame_q, 16'(tys_q), 16'(txs_q)};
      push_d[65]   = 1'b1;
      push_d[64]   = (txs_q == '0) || (tys_q == '0);
    end
  end

  tarmac_sync_fifo #(.DATA_W(66), .DEPTH(DEPTH)) u_fifo (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  (push_d),
    .s_axis_tvalid (push_v),
    .s_axis_tready (fifo_ready),
    .m_axis_tdata  (fifo_out),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready),
    .count         (count)
  );

  assign m_axis_tdata = fifo_out[63:0];
  assign m_axis_tlast = fifo_out[64];
  assign m_axis_tuser = fifo_out[65];
  assign sent         = sent_q;
  assign dropped      = dropped_q;
  assign err_drop     = err_q;

  wire unused_ok = fifo_ready;  // room was checked for the whole packet before it started
endmodule

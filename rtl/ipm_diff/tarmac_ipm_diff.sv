// SPDX-License-Identifier: Apache-2.0
// IPM difference + threshold (thesis eq. 4.1, §4.5.1): two 8-bit streams in, a 0/255 mask out.
//
//   bn  = clamp(((b * cfg_gain + 128) >> 8) + cfg_offset, 0, 255)   photometric normalisation
//   out = (|a - bn| >= cfg_thresh) ? cfg_hi : cfg_lo
//
// a: the current bird's-eye view (mono) or the right camera's (stereo); b: the previous view
// warped by the ego motion, or the left camera's on the same ground grid. The two inputs are
// joined beat by beat (tarmac_join2: a beat leaves when both are valid); framing is a's,
// and a beat pair whose tuser or tlast differ sets the sticky err_sync (the streams are out
// of step; the output keeps a's framing). Settings are captured at the joined stream's SOF
// handshake and used for the whole frame; beats before the first SOF since reset are
// consumed, dropped and flagged (err_sync). A pixel core: no geometry, tlast passes through.
// Golden model: tarmac.models.ipm_diff. One multiplier (8 x 10 bits).
// Throughput one pixel per clock, latency 5 clocks (product, normalisation, difference,
// threshold, output slice).
module tarmac_ipm_diff (
  input  logic              clk,
  input  logic              rst,            // synchronous, active high
  input  logic [7:0]        s_a_axis_tdata,
  input  logic              s_a_axis_tvalid,
  output logic              s_a_axis_tready,
  input  logic              s_a_axis_tuser,
  input  logic              s_a_axis_tlast,
  input  logic [7:0]        s_b_axis_tdata,
  input  logic              s_b_axis_tvalid,
  output logic              s_b_axis_tready,
  input  logic              s_b_axis_tuser,
  input  logic              s_b_axis_tlast,
  output logic [7:0]        m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic [7:0]        cfg_thresh,     // } captured at the joined SOF handshake
  input  logic [9:0]        cfg_gain,       // } b's gain in 1/256 (256 = 1.0)
  input  logic [8:0]        cfg_offset,     // } signed, added after the gain
  input  logic [7:0]        cfg_lo,         // } value of pixels below the threshold
  input  logic [7:0]        cfg_hi,         // } value of pixels at or above it
  input  logic              err_clear,
  output logic              err_sync        // sticky: inputs out of step, beats before a SOF
);

  localparam int W18 = 18;

  // ---- the join (rtl/common/tarmac_join2.sv): pairs, settings captured at the joined SOF
  // handshake and carried with the pair, err_sync. The pipeline moves when the output slice
  // is ready (adv), which is the join's ready.
  logic        adv, pv, pu, pl;
  logic [7:0]  pa, pb;
  logic [42:0] cfg_word, pcfg;
  logic [7:0]  thr, lo, hi;
  logic [9:0]  gain;
  logic [8:0]  off;
  assign cfg_word = {cfg_hi, cfg_lo, cfg_offset, cfg_gain, cfg_thresh};
  tarmac_join2 #(
    .A_W   (8),
    .B_W   (8),
    .CFG_W (43)
  ) u_join (
    .clk             (clk),
    .rst             (rst),
    .s_a_axis_tdata  (s_a_axis_tdata),
    .s_a_axis_tvalid (s_a_axis_tvalid),
    .s_a_axis_tready (s_a_axis_tready),
    .s_a_axis_tuser  (s_a_axis_tuser),
    .s_a_axis_tlast  (s_a_axis_tlast),
    .s_b_axis_tdata  (s_b_axis_tdata),
    .s_b_axis_tvalid (s_b_axis_tvalid),
    .s_b_axis_tready (s_b_axis_tready),
    .s_b_axis_tuser  (s_b_axis_tuser),
    .s_b_axis_tlast  (s_b_axis_tlast),
    .m_axis_tdata    ({pb, pa}),
    .m_axis_tvalid   (pv),
    .m_axis_tready   (adv),
    .m_axis_tuser    (pu),
    .m_axis_tlast    (pl),
    .cfg_frame       (cfg_word),
    .m_cfg           (pcfg),
    .err_clear       (err_clear),
    .err_sync        (err_sync)
  );
  assign {hi, lo, off, gain, thr} = pcfg;

  // ---- stage 1: b's product
  logic        v1_q, u1_q, l1_q;
  logic [7:0]  a1_q, thr1_q, lo1_q, hi1_q;
  logic [17:0] prod1_q;
  logic [8:0]  off1_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v1_q <= 1'b0;
    end else if (adv) begin
      v1_q <= pv;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      a1_q    <= pa;
      prod1_q <= W18'(pb) * W18'(gain);
      off1_q  <= off;
      thr1_q  <= thr;
      lo1_q   <= lo;
      hi1_q   <= hi;
      u1_q    <= pu;
      l1_q    <= pl;
    end
  end

  // ---- stage 2: normalised b (round, offset, saturate). Normalisation, difference and
  // threshold in one clock gave ECP5 94.8 MHz (25 levels); each has its own clock now.
  logic [9:0]         scaled;     // (prod + 128) >> 8, at most 1019
  logic signed [11:0] sum;
  logic               v2_q, u2_q, l2_q;
  logic [7:0]         a2_q, bn2_q, thr2_q, lo2_q, hi2_q;
  assign scaled = 10'((prod1_q + 18'd128) >> 8);
  assign sum    = $signed({2'b00, scaled}) + 12'($signed(off1_q));
  always_ff @(posedge clk) begin
    if (rst) begin
      v2_q <= 1'b0;
    end else if (adv) begin
      v2_q <= v1_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      bn2_q  <= sum[11] ? 8'd0 : (sum > 12'sd255) ? 8'd255 : sum[7:0];
      a2_q   <= a1_q;
      thr2_q <= thr1_q;
      lo2_q  <= lo1_q;
      hi2_q  <= hi1_q;
      u2_q   <= u1_q;
      l2_q   <= l1_q;
    end
  end

  // ---- stage 3: |a - bn|
  logic       v3_q, u3_q, l3_q;
  logic [7:0] d3_q, thr3_q, lo3_q, hi3_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v3_q <= 1'b0;
    end else if (adv) begin
      v3_q <= v2_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      d3_q   <= (a2_q >= bn2_q) ? a2_q - bn2_q : bn2_q - a2_q;
      thr3_q <= thr2_q;
      lo3_q  <= lo2_q;
      hi3_q  <= hi2_q;
      u3_q   <= u2_q;
      l3_q   <= l2_q;
    end
  end

  // ---- stage 4: threshold
  logic       v4_q, u4_q, l4_q;
  logic [7:0] res4_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v4_q <= 1'b0;
    end else if (adv) begin
      v4_q <= v3_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      res4_q <= (d3_q >= thr3_q) ? hi3_q : lo3_q;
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
    .s_axis_tdata  ({u4_q, l4_q, res4_q}),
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

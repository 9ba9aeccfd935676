// SPDX-License-Identifier: Apache-2.0
// Camera-belt occupancy grid, accumulation stage (thesis §4.5.2 / §5.5.2 future work):
// the stored log-odds grid and this frame's measurement, both signed 8-bit cells in raster
// order, joined beat by beat; out = clamp(g + m, -cfg_lmax, +cfg_lmax).
//
//   g: the accumulated grid read back from external memory (world frame: the world grid
//      itself; robot frame: the previous grid already moved by the rigid frame change)
//   m: the measurement of the cell (fetcher/combiner output, moved into the same frame)
//
// The inputs are joined by tarmac_join2 as in tarmac_ipm_diff: a beat leaves when both are
// valid; framing is g's; a pair whose tuser or tlast differ, and pairs before the first SOF
// since reset, set the sticky err_sync (the latter are dropped). cfg_lmax (1 ... 127; 0 is
// read as 1; it is a 7-bit field) is captured at the joined SOF handshake. Golden model:
// tarmac.models.belt.accumulate. No multiplier; one pixel per clock, latency 3 clocks
// (sum, saturation, output slice).
module tarmac_belt_accum (
  input  logic              clk,
  input  logic              rst,            // synchronous, active high
  input  logic [7:0]        s_g_axis_tdata, // signed log-odds, 1/16 nat
  input  logic              s_g_axis_tvalid,
  output logic              s_g_axis_tready,
  input  logic              s_g_axis_tuser,
  input  logic              s_g_axis_tlast,
  input  logic [7:0]        s_m_axis_tdata, // signed measurement
  input  logic              s_m_axis_tvalid,
  output logic              s_m_axis_tready,
  input  logic              s_m_axis_tuser,
  input  logic              s_m_axis_tlast,
  output logic [7:0]        m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic [6:0]        cfg_lmax,       // captured at the joined SOF handshake
  input  logic              err_clear,
  output logic              err_sync        // sticky: inputs out of step, beats before a SOF
);

  // ---- the join (rtl/common/tarmac_join2.sv), as in tarmac_ipm_diff; 0 is read as 1
  // before the settings word reaches it
  logic       adv, pv, pu, pl;
  logic [7:0] pg, pm;
  logic [6:0] lmax_in, lmax;
  assign lmax_in = (cfg_lmax == 7'd0) ? 7'd1 : cfg_lmax;
  tarmac_join2 #(
    .A_W   (8),
    .B_W   (8),
    .CFG_W (7)
  ) u_join (
    .clk             (clk),
    .rst             (rst),
    .s_a_axis_tdata  (s_g_axis_tdata),
    .s_a_axis_tvalid (s_g_axis_tvalid),
    .s_a_axis_tready (s_g_axis_tready),
    .s_a_axis_tuser  (s_g_axis_tuser),
    .s_a_axis_tlast  (s_g_axis_tlast),
    .s_b_axis_tdata  (s_m_axis_tdata),
    .s_b_axis_tvalid (s_m_axis_tvalid),
    .s_b_axis_tready (s_m_axis_tready),
    .s_b_axis_tuser  (s_m_axis_tuser),
    .s_b_axis_tlast  (s_m_axis_tlast),
    .m_axis_tdata    ({pm, pg}),
    .m_axis_tvalid   (pv),
    .m_axis_tready   (adv),
    .m_axis_tuser    (pu),
    .m_axis_tlast    (pl),
    .cfg_frame       (lmax_in),
    .m_cfg           (lmax),
    .err_clear       (err_clear),
    .err_sync        (err_sync)
  );

  // ---- stage 1: 9-bit signed sum
  logic              v1_q, u1_q, l1_q;
  logic signed [8:0] sum1_q;
  logic [6:0]        lmax1_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v1_q <= 1'b0;
    end else if (adv) begin
      v1_q <= pv;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      sum1_q  <= 9'($signed(pg)) + 9'($signed(pm));
      lmax1_q <= lmax;
      u1_q    <= pu;
      l1_q    <= pl;
    end
  end

  // ---- stage 2: saturation to +-lmax
  logic              v2_q, u2_q, l2_q;
  logic [7:0]        res2_q;
  logic signed [8:0] hi, lo;
  assign hi = $signed({2'b00, lmax1_q});
  assign lo = -hi;
  always_ff @(posedge clk) begin
    if (rst) begin
      v2_q <= 1'b0;
    end else if (adv) begin
      v2_q <= v1_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      res2_q <= (sum1_q > hi) ? hi[7:0] : (sum1_q < lo) ? lo[7:0] : sum1_q[7:0];
      u2_q   <= u1_q;
      l2_q   <= l1_q;
    end
  end

  logic [9:0] out_word;
  tarmac_skid_buffer #(
    .DATA_W (10)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u2_q, l2_q, res2_q}),
    .s_axis_tvalid (v2_q),
    .s_axis_tready (adv),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata = out_word[7:0];
  assign m_axis_tlast = out_word[8];
  assign m_axis_tuser = out_word[9];

endmodule

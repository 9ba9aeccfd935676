// SPDX-License-Identifier: Apache-2.0
// Camera-belt occupancy grid, accumulation stage (thesis §4.5.2 / §5.5.2 future work):
// the stored log-odds grid and this frame's measurement, both signed 8-bit cells in raster
// order, joined beat by beat; out = clamp(g + m, -cfg_lmax, +cfg_lmax).
//
//   g: the accumulated grid read back from external memory (world frame: the world grid
//      itself; robot frame: the previous grid already moved by the rigid frame change)
//   m: the measurement of the cell (fetcher/combiner output, moved into the same frame)
//
// The inputs are joined as in tarmac_ipm_diff: a beat leaves when both are valid; framing is
// g's; a pair whose tuser or tlast differ, and pairs before the first SOF since reset, set
// the sticky err_sync (the latter are dropped). cfg_lmax (1 ... 127; 0 is read as 1; it
// is a 7-bit field) is captured at the joined SOF handshake. Golden model:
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

  logic adv, both, acc, keep, sof;
  logic in_frame_q, err_q;

  assign both            = s_g_axis_tvalid && s_m_axis_tvalid;
  assign s_g_axis_tready = adv && s_m_axis_tvalid;
  assign s_m_axis_tready = adv && s_g_axis_tvalid;
  assign acc             = both && adv;
  assign sof             = s_g_axis_tuser;
  assign keep            = sof || in_frame_q;

  logic [6:0] lmax_q, lmax;
  assign lmax = sof ? ((cfg_lmax == 7'd0) ? 7'd1 : cfg_lmax) : lmax_q;
  always_ff @(posedge clk) begin
    if (acc && sof) lmax_q <= (cfg_lmax == 7'd0) ? 7'd1 : cfg_lmax;
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q <= 1'b0;
      err_q      <= 1'b0;
    end else begin
      if (acc && sof) in_frame_q <= 1'b1;
      err_q <= (err_q && !err_clear)
            || (acc && (!keep || s_g_axis_tuser != s_m_axis_tuser || s_g_axis_tlast != s_m_axis_tlast));
    end
  end
  assign err_sync = err_q;

  // ---- stage 1: 9-bit signed sum
  logic              v1_q, u1_q, l1_q;
  logic signed [8:0] sum1_q;
  logic [6:0]        lmax1_q;
  always_ff @(posedge clk) begin
    if (rst) begin
      v1_q <= 1'b0;
    end else if (adv) begin
      v1_q <= both && keep;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      sum1_q  <= 9'($signed(s_g_axis_tdata)) + 9'($signed(s_m_axis_tdata));
      lmax1_q <= lmax;
      u1_q    <= s_g_axis_tuser;
      l1_q    <= s_g_axis_tlast;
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

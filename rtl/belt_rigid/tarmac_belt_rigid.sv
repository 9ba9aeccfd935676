// SPDX-License-Identifier: Apache-2.0
// Camera-belt rigid frame change, address generator (thesis §4.5.2 step 5, "Dynamic Rotation
// Translation"; the arithmetic of the warp core's numerators, eq. 2.24 with D = 1): for every
// beat of the input frame (the output grid's raster: its data is ignored, its tuser / tlast
// give the cell's position), the source cell it reads:
//
//   X = a00*c + a01*r + a02,  Y = a10*c + a11*r + a12     (2^-16 cell units, exact)
//   sc = (X + 2^15) >>> 16,   sr = (Y + 2^15) >>> 16      (nearest cell, round half up)
//   out = (0 <= sc < cfg_src_w && 0 <= sr < cfg_src_h) ? {1'b1, sr[11:0], sc[11:0]} : 0
//
// No multiplier: X and Y are 48-bit accumulators stepping by a00 / a10 along a row and by
// a01 / a11 from one row start to the next. All settings are captured at the SOF handshake.
// Beats before the first SOF since reset are dropped and set the sticky err_sof.
// Golden model: tarmac.models.belt.rigid_addresses. One beat per clock, latency 3 clocks
// (round, range check, output slice).
module tarmac_belt_rigid (
  input  logic               clk,
  input  logic               rst,            // synchronous, active high
  /* verilator lint_off UNUSEDSIGNAL */
  input  logic [7:0]         s_axis_tdata,   // ignored (the output grid's raster)
  /* verilator lint_on UNUSEDSIGNAL */
  input  logic               s_axis_tvalid,
  output logic               s_axis_tready,
  input  logic               s_axis_tuser,
  input  logic               s_axis_tlast,
  output logic [24:0]        m_axis_tdata,   // {valid, row[11:0], col[11:0]}
  output logic               m_axis_tvalid,
  input  logic               m_axis_tready,
  output logic               m_axis_tuser,
  output logic               m_axis_tlast,
  input  logic signed [31:0] cfg_a00,        // } 2^-16 cell units, captured at the SOF handshake
  input  logic signed [31:0] cfg_a01,        // }
  input  logic signed [31:0] cfg_a02,        // }
  input  logic signed [31:0] cfg_a10,        // }
  input  logic signed [31:0] cfg_a11,        // }
  input  logic signed [31:0] cfg_a12,        // }
  input  logic [11:0]        cfg_src_w,      // } source grid, 1 ... 4095 cells
  input  logic [11:0]        cfg_src_h,      // }
  input  logic               err_clear,
  output logic               err_sof         // sticky: beats before the first SOF
);

  localparam int AW = 48;
  typedef logic signed [AW-1:0] acc_t;

  logic adv, acc, sof, keep;
  logic in_frame_q, err_q;
  assign s_axis_tready = adv;
  assign acc  = s_axis_tvalid && adv;
  assign sof  = s_axis_tuser;
  assign keep = sof || in_frame_q;

  // ---- settings (the SOF beat uses the pins)
  acc_t a00_q, a01_q, a10_q, a11_q, a00, a01, a10, a11;
  logic [11:0] w_q, h_q, w, h;
  assign a00 = sof ? acc_t'(cfg_a00) : a00_q;
  assign a01 = sof ? acc_t'(cfg_a01) : a01_q;
  assign a10 = sof ? acc_t'(cfg_a10) : a10_q;
  assign a11 = sof ? acc_t'(cfg_a11) : a11_q;
  assign w   = sof ? cfg_src_w : w_q;
  assign h   = sof ? cfg_src_h : h_q;
  always_ff @(posedge clk) begin
    if (acc && sof) begin
      a00_q <= acc_t'(cfg_a00);
      a01_q <= acc_t'(cfg_a01);
      a10_q <= acc_t'(cfg_a10);
      a11_q <= acc_t'(cfg_a11);
      w_q   <= cfg_src_w;
      h_q   <= cfg_src_h;
    end
  end

  // ---- accumulators: this beat's X, Y and its row start
  acc_t x_q, y_q, xr_q, yr_q, x, y, xr, yr;
  assign x  = sof ? acc_t'(cfg_a02) : x_q;
  assign y  = sof ? acc_t'(cfg_a12) : y_q;
  assign xr = sof ? acc_t'(cfg_a02) : xr_q;
  assign yr = sof ? acc_t'(cfg_a12) : yr_q;
  always_ff @(posedge clk) begin
    if (acc && keep) begin
      if (s_axis_tlast) begin
        xr_q <= xr + a01;
        yr_q <= yr + a11;
        x_q  <= xr + a01;
        y_q  <= yr + a11;
      end else begin
        xr_q <= xr;
        yr_q <= yr;
        x_q  <= x + a00;
        y_q  <= y + a10;
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q <= 1'b0;
      err_q      <= 1'b0;
    end else begin
      if (acc && sof) in_frame_q <= 1'b1;
      err_q <= (err_q && !err_clear) || (acc && !keep);
    end
  end
  assign err_sof = err_q;

  // ---- stage 1: round to the nearest cell (arithmetic shift of X + 2^15)
  logic               v1_q, u1_q, l1_q;
  logic signed [31:0] sc1_q, sr1_q;
  logic [11:0]        w1_q, h1_q;
  /* verilator lint_off UNUSEDSIGNAL */
  acc_t               xs, ys;              // bits 47:32 are sign copies (|X| < 2^47)
  /* verilator lint_on UNUSEDSIGNAL */
  assign xs = (x + acc_t'(32768)) >>> 16;
  assign ys = (y + acc_t'(32768)) >>> 16;
  always_ff @(posedge clk) begin
    if (rst) begin
      v1_q <= 1'b0;
    end else if (adv) begin
      v1_q <= s_axis_tvalid && keep;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      sc1_q <= xs[31:0];   // |X| < 2^47: the shifted value fits 32 bits
      sr1_q <= ys[31:0];
      w1_q  <= w;
      h1_q  <= h;
      u1_q  <= s_axis_tuser;
      l1_q  <= s_axis_tlast;
    end
  end

  // ---- stage 2: range check, word
  logic        v2_q, u2_q, l2_q;
  logic [24:0] word2_q;
  logic        in_src;
  assign in_src = !sc1_q[31] && !sr1_q[31] && (sc1_q < $signed({20'd0, w1_q})) && (sr1_q < $signed({20'd0, h1_q}));
  always_ff @(posedge clk) begin
    if (rst) begin
      v2_q <= 1'b0;
    end else if (adv) begin
      v2_q <= v1_q;
    end
  end
  always_ff @(posedge clk) begin
    if (adv) begin
      word2_q <= in_src ? {1'b1, sr1_q[11:0], sc1_q[11:0]} : 25'd0;
      u2_q    <= u1_q;
      l2_q    <= l1_q;
    end
  end

  logic [26:0] out_word;
  tarmac_skid_buffer #(
    .DATA_W (27)
  ) u_out (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({u2_q, l2_q, word2_q}),
    .s_axis_tvalid (v2_q),
    .s_axis_tready (adv),
    .m_axis_tdata  (out_word),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata = out_word[24:0];
  assign m_axis_tlast = out_word[25];
  assign m_axis_tuser = out_word[26];

endmodule

// SPDX-License-Identifier: Apache-2.0
// Harris arithmetic unit (thesis Fig. 4.40): response R of one pixel per clock from 5x5 windows.
//
// Ten register stages, all advancing together on `en` (the caller's stall); `s_valid`
// travels beside the data, and an SB_W-bit sideband travels with it unchanged.
// The window (tarmac_window, SIZE 5) ending at input pixel (x, y) gives R of the centre
// (x-2, y-2): its gradient column x-1 (rows y-3 ... y-1) is computed here, and the products
// of the previous two columns are kept in a three-column shift register that moves once per
// valid beat (so only nine multipliers: three rows x Ix^2, Iy^2, IxIy).
// Arithmetic and widths: tarmac.models.harris / docs/cores/harris.md:
//   s1 Ix, Iy s11 (eq. 2.28/2.29)      s2 products u20 / s21       s3 product column shift
//   s4 corner / edge sums, 26 x centre + 2^10
//   s5 A, C u16, B s17 = (sum w.P + 2^10) >> 11 (eq. 4.3)
//   s6 A*C, B*B, T = A + C             s7 D = AC - BB (s32), T^2 u34
//   s8 K_NUM * T^2 in two halves       s9 KT = (K_NUM * T^2) >> K_SHIFT   s10 R = D - KT, s32
module tarmac_harris_response #(
  parameter int K_NUM   = 41,  // k = K_NUM / 2^K_SHIFT, at most 1/8 (R stays in 32 bits)
  parameter int K_SHIFT = 10,
  parameter int SB_W    = 1    // sideband width
) (
  input  logic            clk,
  input  logic            rst,
  input  logic            en,          // all stages advance
  input  logic [199:0]    s_win,       // 5x5 x 8 bits, tarmac_window layout
  input  logic            s_valid,
  input  logic [SB_W-1:0] s_sb,
  output logic signed [31:0] m_r,
  output logic            m_valid,
  output logic [SB_W-1:0] m_sb
);

  if (K_NUM < 1 || K_SHIFT < 0 || K_SHIFT > 24 || (K_NUM * 8) > (1 << K_SHIFT)) begin : gen_bad_k
    $fatal(1, "tarmac_harris_response: k = %0d / 2^%0d must be in (0, 1/8]", K_NUM, K_SHIFT);
  end

  // Size casts go through named widths: Yosys 0.70 reads 11'(x) as a malformed literal.
  localparam int W17 = 17;
  localparam int W20 = 20;
  localparam int W21 = 21;
  localparam int W22 = 22;
  localparam int W23 = 23;
  localparam int W27 = 27;
  localparam int W28 = 28;
  localparam int W32 = 32;
  localparam int W34 = 34;

  localparam int NS = 10;

  logic [NS:1]     v_q;
  logic [SB_W-1:0] sb_q [NS];

  always_ff @(posedge clk) begin
    if (rst) begin
      v_q <= '0;
    end else if (en) begin
      v_q <= {v_q[NS-1:1], s_valid};
    end
  end
  always_ff @(posedge clk) begin
    if (en) begin
      sb_q[0] <= s_sb;
      for (int i = 1; i < NS; i++) sb_q[i] <= sb_q[i-1];
    end
  end

  // ---- s1: gradients of column 3 (pixel x-1), rows 1..3: the 3x3 neighbourhoods of rows
  // k .. k+2, columns 2 .. 4 of the 5x5 window
  logic signed [10:0] ix_q [3], iy_q [3];
  for (genvar k = 0; k < 3; k++) begin : gen_grad
    logic [71:0]        nb;
    logic signed [10:0] gx, gy;
    for (genvar r = 0; r < 3; r++) begin : gen_row
      assign nb[24*r +: 24] = s_win[8*((k + r)*5 + 2) +: 24];
    end
    tarmac_gradient3 #(
      .CW (1)
    ) u_grad (
      .s_pix (nb),
      .m_gx  (gx),
      .m_gy  (gy)
    );
    always_ff @(posedge clk) begin
      if (en) begin
        ix_q[k] <= gx;
        iy_q[k] <= gy;
      end
    end
  end

  // ---- s2: products (one multiplier each)
  logic        [19:0] pxx_q [3], pyy_q [3];
  logic signed [20:0] pxy_q [3];
  always_ff @(posedge clk) begin
    if (en) begin
      for (int k = 0; k < 3; k++) begin
        pxx_q[k] <= W20'(ix_q[k] * ix_q[k]);
        pyy_q[k] <= W20'(iy_q[k] * iy_q[k]);
        pxy_q[k] <= W21'(ix_q[k] * iy_q[k]);
      end
    end
  end

  // ---- s3: three product columns (col 2 = newest, pixel x-1; col 1 = the centre's, x-2)
  logic        [19:0] cxx_q [3][3], cyy_q [3][3];   // [column][row]
  logic signed [20:0] cxy_q [3][3];
  always_ff @(posedge clk) begin
    if (en && v_q[2]) begin
      for (int k = 0; k < 3; k++) begin
        for (int c = 0; c < 2; c++) begin
          cxx_q[c][k] <= cxx_q[c+1][k];
          cyy_q[c][k] <= cyy_q[c+1][k];
          cxy_q[c][k] <= cxy_q[c+1][k];
        end
        cxx_q[2][k] <= pxx_q[k];
        cyy_q[2][k] <= pyy_q[k];
        cxy_q[2][k] <= pxy_q[k];
      end
    end
  end

  // ---- s4: corner, edge and centre sums of the 3x3 products
  logic        [21:0] xx_cor_q, xx_edg_q, yy_cor_q, yy_edg_q;
  logic        [26:0] xx_ctr_q, yy_ctr_q;      // 26 x centre + 2^10 (the rounding term)
  logic signed [22:0] xy_cor_q, xy_edg_q;
  logic signed [27:0] xy_ctr_q;
  always_ff @(posedge clk) begin
    if (en) begin
      xx_cor_q <= W22'(cxx_q[0][0]) + W22'(cxx_q[2][0]) + W22'(cxx_q[0][2]) + W22'(cxx_q[2][2]);
      xx_edg_q <= W22'(cxx_q[1][0]) + W22'(cxx_q[1][2]) + W22'(cxx_q[0][1]) + W22'(cxx_q[2][1]);
      xx_ctr_q <= (W27'(cxx_q[1][1]) << 4) + (W27'(cxx_q[1][1]) << 3)
                + (W27'(cxx_q[1][1]) << 1) + 27'd1024;
      yy_cor_q <= W22'(cyy_q[0][0]) + W22'(cyy_q[2][0]) + W22'(cyy_q[0][2]) + W22'(cyy_q[2][2]);
      yy_edg_q <= W22'(cyy_q[1][0]) + W22'(cyy_q[1][2]) + W22'(cyy_q[0][1]) + W22'(cyy_q[2][1]);
      yy_ctr_q <= (W27'(cyy_q[1][1]) << 4) + (W27'(cyy_q[1][1]) << 3)
                + (W27'(cyy_q[1][1]) << 1) + 27'd1024;
      xy_cor_q <= W23'(cxy_q[0][0]) + W23'(cxy_q[2][0]) + W23'(cxy_q[0][2]) + W23'(cxy_q[2][2]);
      xy_edg_q <= W23'(cxy_q[1][0]) + W23'(cxy_q[1][2]) + W23'(cxy_q[0][1]) + W23'(cxy_q[2][1]);
      xy_ctr_q <= (W28'(cxy_q[1][1]) <<< 4) + (W28'(cxy_q[1][1]) <<< 3)
                + (W28'(cxy_q[1][1]) <<< 1) + 28'sd1024;
    end
  end

  // ---- s5: Gaussian weights 10 / 16 / 26 (eq. 4.3, shifts and adds), /128 and /16, rounded;
  // the centre's 26 x P + 2^10 comes ready from s4, so each sum here has four terms
  logic        [15:0] a_q, c_q;
  logic signed [16:0] b_q;
  logic        [26:0] sxx_r, syy_r;
  logic signed [27:0] sxy_r;
  assign sxx_r = (W27'(xx_cor_q) << 3) + (W27'(xx_cor_q) << 1) + (W27'(xx_edg_q) << 4) + xx_ctr_q;
  assign syy_r = (W27'(yy_cor_q) << 3) + (W27'(yy_cor_q) << 1) + (W27'(yy_edg_q) << 4) + yy_ctr_q;
  assign sxy_r = (W28'(xy_cor_q) <<< 3) + (W28'(xy_cor_q) <<< 1) + (W28'(xy_edg_q) <<< 4)
               + xy_ctr_q;
  always_ff @(posedge clk) begin
    if (en) begin
      a_q <= sxx_r[26:11];
      c_q <= syy_r[26:11];
      b_q <= sxy_r[27:11];
    end
  end

  // ---- s6: A*C, B*B, trace
  logic [31:0] ac_q, bb_q;
  logic [16:0] t_q;
  always_ff @(posedge clk) begin
    if (en) begin
      ac_q <= W32'(a_q) * W32'(c_q);
      bb_q <= W32'(b_q * b_q);
      t_q  <= W17'(a_q) + W17'(c_q);
    end
  end

  // ---- s7: det, trace^2
  logic signed [32:0] d7_q;
  logic        [33:0] tt_q;
  always_ff @(posedge clk) begin
    if (en) begin
      d7_q <= signed'({1'b0, ac_q}) - signed'({1'b0, bb_q});
      tt_q <= W34'(t_q) * W34'(t_q);
    end
  end

  // ---- s8, s9: k * trace^2 as a multiply and a shift, over two clocks: the product's two
  // halves in s8 (T^2 = 2^17 hi + lo, each times K_NUM), their sum and the shift in s9. In one
  // clock this product was the ECP5 critical path (7.1 ns, 140 MHz).
  localparam int KNW = $clog2(K_NUM + 1);
  localparam int PLW = 17 + KNW;             // lo * K_NUM
  localparam int PHW = 17 + KNW;             // hi * K_NUM
  localparam int PSW = PHW + 1;              // hi * K_NUM + the bits of lo above 17
  localparam int KTW = 34 + KNW;             // K_NUM * T^2
  logic signed [32:0]  d8_q, d9_q;
  logic [PLW-1:0]      klo_q;
  logic [PHW-1:0]      khi_q;
  logic [33:0]         kt_q;
  logic [PSW-1:0]      ksum;
  logic [KTW-1:0]      ktf;
  always_ff @(posedge clk) begin
    if (en) begin
      d8_q  <= d7_q;
      klo_q <= PLW'(tt_q[16:0]) * PLW'(K_NUM);
      khi_q <= PHW'(tt_q[33:17]) * PHW'(K_NUM);
    end
  end
  // the low 17 bits of the product are lo's; only the bits above need an adder
  assign ksum = PSW'(khi_q) + PSW'(klo_q[PLW-1:17]);
  assign ktf  = KTW'({ksum, klo_q[16:0]});
  always_ff @(posedge clk) begin
    if (en) begin
      d9_q <= d8_q;
      kt_q <= W34'(ktf >> K_SHIFT);
    end
  end

  // ---- s10: response (fits 32 bits for k <= 1/8)
  logic signed [33:0] r10;
  logic signed [31:0] r_q;
  assign r10 = W34'(d9_q) - signed'({1'b0, kt_q[32:0]});
  always_ff @(posedge clk) begin
    if (en) r_q <= r10[31:0];
  end

  assign m_r     = r_q;
  assign m_valid = v_q[NS];
  assign m_sb    = sb_q[NS-1];

  logic unused;
  assign unused = ^{r10[33:32], kt_q[33], ktf[KTW-1 -: 1], sxx_r[10:0], syy_r[10:0], sxy_r[10:0],
                   s_win};  // (columns 0, 1: their products are kept from earlier beats)

endmodule

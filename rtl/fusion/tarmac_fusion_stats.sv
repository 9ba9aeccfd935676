// SPDX-License-Identifier: Apache-2.0
// IR frame statistics of the fusion core's inlay mode: mean and deviation with 4 fraction bits.
//
// The joint pixel stream of one frame is accumulated (sum, sum of squares, count); when the
// frame's last pixel has been taken (frame_done), a bit-serial engine computes, in
// StatsClocks clocks of vertical blanking,
//   m16     = floor(16 * sum / n)          (12-bit quotient, 12 steps, during q256's last 12)
//   q256    = floor(256 * sumsq / n)       (24-bit quotient, 24 steps)
//   sigma16 = isqrt(max(q256 - m16^2, 0))  (12 steps)
// exactly as tarmac.models.fusion.ir_stats: StatsClocks = 2 + 1 + 24 + 1 + 12 = 40 (the
// first two: the IR^2 ROM read). Long division
// needs no divider: both quotients are bounded (the mean is at most 255), so the remainder
// stays below 2n. A frame_done while the engine runs restarts it with the new frame (the
// unfinished statistics are dropped, never mixed).
module tarmac_fusion_stats #(
  parameter int PIX_W = 20  // bits of the pixel count n (n <= 2^PIX_W - 1)
) (
  input  logic        clk,
  input  logic        rst,
  input  logic        pix_valid,     // one IR pixel of the frame taken this clock
  input  logic        pix_first,     // ... and it is the frame's first (restarts the sums)
  input  logic [7:0]  pix,
  input  logic        frame_done,    // the frame's last pixel was taken (with or after pix_valid)
  output logic        busy,          // engine running
  output logic        stats_valid,   // m16/sigma16 hold the statistics of a finished frame
  output logic [11:0] m16,
  output logic [11:0] sigma16
);

  localparam int S1W = PIX_W + 8;   // sum of 8-bit pixels
  localparam int S2W = PIX_W + 16;  // sum of squares

  logic [S1W-1:0]   acc1_q;
  logic [S2W-1:0]   acc2_q;
  logic [PIX_W-1:0] accn_q;
  logic [S1W-1:0]   sum1;
  logic [S2W-1:0]   sum2;
  logic [PIX_W-1:0] sumn;

  // IR^2 from a 256-entry block-RAM ROM instead of a multiplier. The pixel stream (valid,
  // first, frame_done and the pixel) is delayed by the two clocks of the read: the RAM's own
  // address register, then a fabric register on its output before the 36-bit sum.
  (* rom_style = "block" *) logic [15:0] sq_rom [256];
  initial begin
    for (int k = 0; k < 256; k++) sq_rom[k] = 16'(k * k);
  end
  logic [15:0] sq1_q, sq2_q;
  logic [7:0]  pix1_q, pix2_q;
  logic        v1_q, v2_q, f1_q, f2_q, d1_q, d2_q;
  always_ff @(posedge clk) begin
    sq1_q <= sq_rom[pix];  // alone in its process: a block-RAM read port
  end
  always_ff @(posedge clk) begin
    sq2_q  <= sq1_q;
    pix1_q <= pix;
    pix2_q <= pix1_q;
    f1_q   <= pix_first;
    f2_q   <= f1_q;
    if (rst) begin
      v1_q <= 1'b0;
      v2_q <= 1'b0;
      d1_q <= 1'b0;
      d2_q <= 1'b0;
    end else begin
      v1_q <= pix_valid;
      v2_q <= v1_q;
      d1_q <= frame_done;
      d2_q <= d1_q;
    end
  end

  // Totals including the (delayed) pixel of this clock (frame_done may come with the last
  // pixel).
  always_comb begin
    sum1 = f2_q ? '0 : acc1_q;
    sum2 = f2_q ? '0 : acc2_q;
    sumn = f2_q ? '0 : accn_q;
    if (v2_q) begin
      sum1 = sum1 + S1W'(pix2_q);
      sum2 = sum2 + S2W'(sq2_q);
      sumn = sumn + PIX_W'(1);
    end
  end

  // The engine starts one clock after the frame's (delayed) last pixel, from the registered
  // totals: the end-of-frame decision (line count against cfg_height) then never reaches the
  // engine's 44-bit registers in the same clock.
  logic start_q;
  always_ff @(posedge clk) begin
    if (rst) start_q <= 1'b0;
    else start_q <= d2_q;
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      acc1_q <= '0;
      acc2_q <= '0;
      accn_q <= '0;
    end else if (v2_q) begin
      acc1_q <= sum1;
      acc2_q <= sum2;
      accn_q <= sumn;
    end
  end

  // ----------------------------------------------------------------------- engine
  // Long division with the divisor n held fixed (n_q): both quotients are bounded (the mean
  // is at most 255, the mean square at most 65025), so the dividend's bits above the quotient
  // are below n and form the initial remainder, and each step is one (PIX_W+1)-bit
  // compare-and-subtract on a remainder below 2n (no pre-shifted 32- and 44-bit divisors).
  // The totals and n are taken at the start: the next frame's pixels may arrive meanwhile.
  // m16^2 is built while m16's bits arrive, (2q + b)^2 = 4 q^2 + b (4q + 1), so no multiplier;
  // the root then takes the variance two bits per step, digit by digit, from the register
  // that held q256.
  typedef enum logic [1:0] {S_IDLE, S_DIV, S_VAR, S_ROOT} state_e;
  state_e           state_q;
  logic [4:0]       step_q;
  logic [PIX_W-1:0] n_q;
  logic [PIX_W-1:0] rem_a_q, rem_b_q;  // remainders, below n between steps
  logic [7:0]       dvd_a_q;  // sum[7:0], shifted out MSB first (then zeros)
  logic [23:0]      sh_b_q;   // sumsq bits in at the top, q256 bits out at the bottom; then
                              // the variance, shifted two bits per root step
  logic [11:0]      qa_q;     // m16 as its bits arrive
  logic [23:0]      sq_q;     // (m16 so far)^2
  // Root remainder: at most 2 * root, and the root (sigma16) at most 2040 (an 8-bit frame's
  // deviation is at most 127.5), so 12 bits.
  logic [11:0]      rrem_q;
  logic [11:0]      root_q;
  logic [11:0]      m16_q, sigma16_q;
  logic             valid_q;

  logic [PIX_W:0]   rem_a_sh, rem_b_sh;
  logic [PIX_W+1:0] rem_a_d, rem_b_d;
  logic             ge_a, ge_b;
  logic [24:0]      var_d;
  logic [13:0]      rrem_sh, trial;
  assign rem_a_sh = {rem_a_q, dvd_a_q[7]};  // below 2n
  assign rem_b_sh = {rem_b_q, sh_b_q[23]};
  assign rem_a_d  = {1'b0, rem_a_sh} - {2'b0, n_q};
  assign rem_b_d  = {1'b0, rem_b_sh} - {2'b0, n_q};
  assign ge_a     = !rem_a_d[PIX_W+1];
  assign ge_b     = !rem_b_d[PIX_W+1];
  assign var_d    = {1'b0, sh_b_q} - {1'b0, sq_q};
  assign rrem_sh  = {rrem_q, sh_b_q[23:22]};
  assign trial    = {root_q, 2'b01};

  always_ff @(posedge clk) begin
    if (rst) begin
      state_q   <= S_IDLE;
      step_q    <= '0;
      valid_q   <= 1'b0;
      m16_q     <= '0;
      sigma16_q <= '0;
      n_q       <= '0;
      rem_a_q   <= '0;
      rem_b_q   <= '0;
      dvd_a_q   <= '0;
      sh_b_q    <= '0;
      qa_q      <= '0;
      sq_q      <= '0;
      rrem_q    <= '0;
      root_q    <= '0;
    end else if (start_q && accn_q != '0) begin
      // m16 = floor(16 sum / n): remainder sum >> 8, quotient steps over {sum[7:0], 0000};
      // q256 = floor(256 sumsq / n): remainder sumsq >> 16, steps over {sumsq[15:0], 0^8}.
      state_q <= S_DIV;
      step_q  <= 5'd23;
      n_q     <= accn_q;
      rem_a_q <= PIX_W'(acc1_q >> 8);
      dvd_a_q <= acc1_q[7:0];
      rem_b_q <= PIX_W'(acc2_q >> 16);
      sh_b_q  <= {acc2_q[15:0], 8'd0};
      qa_q    <= '0;
      sq_q    <= '0;
    end else begin
      unique case (state_q)
        S_IDLE: ;
        S_DIV: begin
          // A quotient bit of q256 (24 steps) and, from step 11 down, of m16 (12 steps).
          rem_b_q <= ge_b ? rem_b_d[PIX_W-1:0] : rem_b_sh[PIX_W-1:0];  // below n
          sh_b_q  <= {sh_b_q[22:0], ge_b};
          if (step_q < 5'd12) begin
            rem_a_q <= ge_a ? rem_a_d[PIX_W-1:0] : rem_a_sh[PIX_W-1:0];
            dvd_a_q <= {dvd_a_q[6:0], 1'b0};
            qa_q    <= {qa_q[10:0], ge_a};
            sq_q    <= (sq_q << 2) + (ge_a ? 24'({qa_q, 2'b01}) : 24'd0);
          end
          if (step_q == '0) state_q <= S_VAR;
          else step_q <= step_q - 5'd1;
        end
        S_VAR: begin
          sh_b_q  <= var_d[24] ? 24'd0 : var_d[23:0];  // floors can make it dip below 0
          rrem_q  <= '0;
          root_q  <= '0;
          step_q  <= 5'd11;
          state_q <= S_ROOT;
        end
        S_ROOT: begin
          sh_b_q <= sh_b_q << 2;
          if (rrem_sh >= trial) begin
            rrem_q <= 12'(rrem_sh - trial);
            root_q <= {root_q[10:0], 1'b1};
          end else begin
            rrem_q <= rrem_sh[11:0];
            root_q <= {root_q[10:0], 1'b0};
          end
          if (step_q == '0) begin
            state_q   <= S_IDLE;
            valid_q   <= 1'b1;
            m16_q     <= qa_q;
            sigma16_q <= {root_q[10:0], rrem_sh >= trial};
          end else begin
            step_q <= step_q - 5'd1;
          end
        end
        default: state_q <= S_IDLE;
      endcase
    end
  end

  assign busy        = state_q != S_IDLE || start_q || d1_q || d2_q;  // a start pending counts
  assign stats_valid = valid_q;
  assign m16         = m16_q;
  assign sigma16     = sigma16_q;

endmodule

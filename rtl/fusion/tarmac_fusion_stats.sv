// SPDX-License-Identifier: Apache-2.0
// IR frame statistics of the fusion core's inlay mode: mean and deviation with 4 fraction bits.
//
// The joint pixel stream of one frame is accumulated (sum, sum of squares, count); when the
// frame's last pixel has been taken (frame_done), a bit-serial engine computes, in
// StatsClocks clocks of vertical blanking,
//   m16     = floor(16 * sum / n)                          (12-bit quotient, 12 steps)
//   q256    = floor(256 * sumsq / n)                       (24-bit quotient, 24 steps, in parallel)
//   sigma16 = isqrt(max(q256 - m16^2, 0))                  (12 steps)
// exactly as tarmac.models.fusion.ir_stats: StatsClocks = 24 + 2 + 12 = 38. Restoring division
// needs no divider: both quotients are bounded (the mean is at most 255), so each step compares
// with the divisor shifted by the quotient bit's weight. A frame_done while the engine runs restarts it with the new frame
// (the unfinished statistics are dropped, never mixed).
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
  localparam int NA  = S1W + 4;     // 16 * sum
  localparam int NB  = S2W + 8;     // 256 * sumsq

  logic [S1W-1:0]   acc1_q;
  logic [S2W-1:0]   acc2_q;
  logic [PIX_W-1:0] accn_q;
  logic [S1W-1:0]   sum1;
  logic [S2W-1:0]   sum2;
  logic [PIX_W-1:0] sumn;

  // Totals including the pixel of this clock (frame_done may come with the last pixel).
  always_comb begin
    sum1 = pix_first ? '0 : acc1_q;
    sum2 = pix_first ? '0 : acc2_q;
    sumn = pix_first ? '0 : accn_q;
    if (pix_valid) begin
      sum1 = sum1 + S1W'(pix);
      sum2 = sum2 + S2W'(16'(pix) * 16'(pix));
      sumn = sumn + PIX_W'(1);
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      acc1_q <= '0;
      acc2_q <= '0;
      accn_q <= '0;
    end else if (pix_valid) begin
      acc1_q <= sum1;
      acc2_q <= sum2;
      accn_q <= sumn;
    end
  end

  // ----------------------------------------------------------------------- engine
  // Every step is one compare-and-subtract: the divisors are kept pre-shifted (n << k,
  // shifted right by one each clock) and the root is taken digit by digit, two bits of the
  // variance per step, so no clock holds a barrel shifter or a multiplier in a loop (ECP5:
  // 80 MHz with n << step and cand^2 computed in the step). m16^2 is formed once, over two
  // clocks (registered product, then the subtraction).
  typedef enum logic [2:0] {S_IDLE, S_DIV, S_SQ, S_VAR, S_ROOT} state_e;
  state_e           state_q;
  logic [4:0]       step_q;
  logic [NA-1:0]    rem_a_q, div_a_q;
  logic [NB-1:0]    rem_b_q, div_b_q;
  logic [11:0]      qa_q;
  logic [23:0]      qb_q;
  logic [23:0]      sq_q;     // m16^2
  logic [23:0]      var_q;    // the variance, consumed two bits per root step from the top
  // Root remainder: at most 2 * root, and the root (sigma16) at most 2040 (an 8-bit frame's
  // deviation is at most 127.5), so 12 bits.
  logic [11:0]      rrem_q;
  logic [11:0]      root_q;
  logic [11:0]      m16_q, sigma16_q;
  logic             valid_q;

  logic [24:0] var_d;
  logic [13:0] rrem_sh, trial;
  assign var_d   = {1'b0, qb_q} - {1'b0, sq_q};
  assign rrem_sh = {rrem_q, var_q[23:22]};
  assign trial   = {root_q, 2'b01};

  always_ff @(posedge clk) begin
    if (rst) begin
      state_q   <= S_IDLE;
      step_q    <= '0;
      valid_q   <= 1'b0;
      m16_q     <= '0;
      sigma16_q <= '0;
      rem_a_q   <= '0;
      rem_b_q   <= '0;
      div_a_q   <= '0;
      div_b_q   <= '0;
      qa_q      <= '0;
      qb_q      <= '0;
      sq_q      <= '0;
      var_q     <= '0;
      rrem_q    <= '0;
      root_q    <= '0;
    end else if (frame_done && sumn != '0) begin
      state_q <= S_DIV;
      step_q  <= 5'd23;
      rem_a_q <= NA'(sum1) << 4;
      rem_b_q <= NB'(sum2) << 8;
      div_a_q <= NA'(sumn) << 11;
      div_b_q <= NB'(sumn) << 23;
      qa_q    <= '0;
      qb_q    <= '0;
    end else begin
      unique case (state_q)
        S_IDLE: ;
        S_DIV: begin
          // Quotient bit step of q256 (24 bits) and, from step 11 down, of m16 (12 bits).
          qb_q <= {qb_q[22:0], rem_b_q >= div_b_q};
          if (rem_b_q >= div_b_q) rem_b_q <= rem_b_q - div_b_q;
          div_b_q <= div_b_q >> 1;
          if (step_q < 5'd12) begin
            qa_q <= {qa_q[10:0], rem_a_q >= div_a_q};
            if (rem_a_q >= div_a_q) rem_a_q <= rem_a_q - div_a_q;
            div_a_q <= div_a_q >> 1;
          end
          if (step_q == '0) state_q <= S_SQ;
          else step_q <= step_q - 5'd1;
        end
        S_SQ: begin
          sq_q    <= 24'(qa_q) * 24'(qa_q);
          state_q <= S_VAR;
        end
        S_VAR: begin
          var_q   <= var_d[24] ? 24'd0 : var_d[23:0];  // floors can make it dip below 0
          rrem_q  <= '0;
          root_q  <= '0;
          step_q  <= 5'd11;
          state_q <= S_ROOT;
        end
        S_ROOT: begin
          var_q <= var_q << 2;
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

  assign busy        = state_q != S_IDLE;
  assign stats_valid = valid_q;
  assign m16         = m16_q;
  assign sigma16     = sigma16_q;

endmodule

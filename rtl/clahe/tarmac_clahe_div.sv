// SPDX-License-Identifier: Apache-2.0
// Sequential unsigned divider (restoring, one quotient bit per clock) for the CLAHE LUT build.
//
// The build divides twice per tile (the normalisation reciprocal 255*2^24/n and the excess
// share E/nb); both happen during vertical blanking, so one bit per clock is ample and costs
// one subtractor instead of a combinational array. quo = floor(num / den); den = 0 gives
// all ones (callers never divide by zero). done pulses one clock after the last step;
// quo holds its value until the next start.
module tarmac_clahe_div #(
  parameter int NUM_W = 32,  // dividend width (also the quotient's)
  parameter int DEN_W = 17   // divisor width
) (
  input  logic             clk,
  input  logic             rst,    // synchronous, active high: abandons a division
  input  logic             start,  // load num/den and begin (ignored while busy)
  input  logic [NUM_W-1:0] num,
  input  logic [DEN_W-1:0] den,
  output logic             busy,
  output logic             done,   // one-clock pulse: quo is valid
  output logic [NUM_W-1:0] quo
);

  localparam int CntW = $clog2(NUM_W + 1);

  logic [NUM_W-1:0] q_q;      // dividend bits shifted out into the quotient
  logic [DEN_W-1:0] rem_q;    // partial remainder (always below the divisor)
  logic [DEN_W-1:0] den_q;
  logic [CntW-1:0]  cnt_q;
  logic             busy_q, done_q;
  logic [DEN_W:0]   trial;
  logic             fits;

  // Next remainder candidate: shift in the next dividend bit, try to subtract.
  assign trial = {rem_q, q_q[NUM_W-1]};
  assign fits  = trial >= {1'b0, den_q};

  always_ff @(posedge clk) begin
    if (rst) begin
      busy_q <= 1'b0;
      done_q <= 1'b0;
    end else begin
      done_q <= 1'b0;
      if (!busy_q) begin
        if (start) begin
          busy_q <= 1'b1;
          cnt_q  <= CntW'(NUM_W);
        end
      end else begin
        cnt_q <= cnt_q - 1'b1;
        if (cnt_q == CntW'(1)) begin
          busy_q <= 1'b0;
          done_q <= 1'b1;
        end
      end
    end
  end

  always_ff @(posedge clk) begin
    if (!busy_q) begin
      if (start) begin
        q_q   <= num;
        rem_q <= '0;
        den_q <= den;
      end
    end else begin
      rem_q <= fits ? DEN_W'(trial - {1'b0, den_q}) : DEN_W'(trial);
      q_q   <= {q_q[NUM_W-2:0], fits};
    end
  end

  assign busy = busy_q;
  assign done = done_q;
  assign quo  = q_q;

endmodule

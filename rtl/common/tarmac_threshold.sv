// SPDX-License-Identifier: Apache-2.0
// Pixel threshold: m = (s >= cfg_thresh) ? cfg_hi : cfg_lo, per-frame settings, 1 pixel/clock.
//
// The smallest real video core, kept as a common block and as the worked example of
// docs/harness.md ("Adding a core"). It shows the house rules every core follows:
// * cfg_thresh / cfg_lo / cfg_hi are captured AT THE INPUT PORT'S START-OF-FRAME HANDSHAKE
//   (s_axis_tvalid && s_axis_tready && s_axis_tuser) and used for every pixel of that frame,
//   the SOF pixel included, whatever the pins do afterwards: a one-pixel frame gets its own
//   settings, and settings written while the input is held back apply to the next frame only.
// * Pixels accepted before the first start of frame since reset have no settings: they are
//   consumed and dropped, and status_err is set (sticky until err_clear or rst). A pixel core
//   has no geometry, so tlast is passed through unchanged and never checked.
// * Full throughput, latency one clock: the result goes straight into a tarmac_skid_buffer,
//   so every output and s_axis_tready come from registers.
module tarmac_threshold #(
  parameter int DATA_W = 8  // pixel width in bits (input and output)
) (
  input  logic              clk,
  input  logic              rst,          // synchronous, active high
  input  logic [DATA_W-1:0] s_axis_tdata,
  input  logic              s_axis_tvalid,
  output logic              s_axis_tready,
  input  logic              s_axis_tuser,  // start of frame
  input  logic              s_axis_tlast,  // end of line
  output logic [DATA_W-1:0] m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready,
  output logic              m_axis_tuser,
  output logic              m_axis_tlast,
  input  logic [DATA_W-1:0] cfg_thresh,    // pixels >= cfg_thresh become cfg_hi, others cfg_lo
  input  logic [DATA_W-1:0] cfg_lo,
  input  logic [DATA_W-1:0] cfg_hi,
  input  logic              err_clear,     // clears status_err
  output logic              status_err     // pixels were dropped before the first start of frame
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_threshold: DATA_W must be >= 1 (got %0d)", DATA_W);
  end

  logic              accept;
  logic              in_frame_q;         // a start of frame was accepted since reset
  logic              keep;               // this beat belongs to a frame with settings
  logic [DATA_W-1:0] thresh_q, lo_q, hi_q;
  logic [DATA_W-1:0] thresh, lo, hi;     // the settings of the beat on the port
  logic [DATA_W-1:0] result;
  logic              err_q;

  assign accept = s_axis_tvalid && s_axis_tready;
  assign keep   = s_axis_tuser || in_frame_q;

  // The SOF beat uses the pins themselves (they are what the handshake captures); every
  // later beat of the frame uses the captured copy.
  assign thresh = s_axis_tuser ? cfg_thresh : thresh_q;
  assign lo     = s_axis_tuser ? cfg_lo     : lo_q;
  assign hi     = s_axis_tuser ? cfg_hi     : hi_q;
  assign result = (s_axis_tdata >= thresh) ? hi : lo;

  // The settings registers need no reset: they are read only after a SOF has loaded them.
  always_ff @(posedge clk) begin
    if (accept && s_axis_tuser) begin
      thresh_q <= cfg_thresh;
      lo_q     <= cfg_lo;
      hi_q     <= cfg_hi;
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q <= 1'b0;
      err_q      <= 1'b0;
    end else begin
      if (accept && s_axis_tuser) begin
        in_frame_q <= 1'b1;
      end
      err_q <= (err_q && !err_clear) || (accept && !keep);
    end
  end

  assign status_err = err_q;

  // A dropped beat is still handshaken (tready is the slice's, whatever the beat): the
  // source is never held up by pixels the core throws away.
  tarmac_skid_buffer #(
    .DATA_W (DATA_W + 2)
  ) u_out_skid (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  ({s_axis_tuser, s_axis_tlast, result}),
    .s_axis_tvalid (s_axis_tvalid && keep),
    .s_axis_tready (s_axis_tready),
    .m_axis_tdata  ({m_axis_tuser, m_axis_tlast, m_axis_tdata}),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

endmodule

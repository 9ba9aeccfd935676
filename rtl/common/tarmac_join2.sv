// SPDX-License-Identifier: Apache-2.0
// Two-stream join: two AXI4-Stream video inputs joined beat by beat into one stream of pairs,
// with the per-frame settings captured at the joined start-of-frame handshake and carried
// with every beat, and the sticky out-of-step flag. The front end of the pixel cores with
// two inputs (tarmac_ipm_diff, tarmac_belt_accum); datasheet docs/cores/common.md.
//
// * Join: a pair leaves when both inputs are valid and the output is ready; each input's
//   tready is m_axis_tready and the other input's tvalid, so a pair is taken on both inputs
//   in one clock or on neither. Framing (tuser, tlast) is a's.
// * Settings (the kit's rule, issue 7): cfg_frame is captured AT THE JOINED SOF HANDSHAKE
//   and m_cfg carries it with every beat of that frame, the SOF beat included (the SOF beat
//   carries the pins themselves: they are what its handshake captures). A one-beat frame
//   gets its own settings; settings written while the input is held back apply to the next
//   frame only. The consumer samples m_cfg with the beat, at the output handshake.
// * Malformed input: pairs taken before the first SOF since reset have no settings; they are
//   consumed (the inputs are not blocked) but not passed on (m_axis_tvalid stays low), and set
//   err_sync. A pair whose tuser or tlast differ also sets err_sync and is passed on with a's
//   framing. err_sync is sticky until err_clear or rst.
// * No register on the data path: m_axis_* and m_cfg are combinational from the inputs and
//   the captured copy; s_*_axis_tready is combinational from m_axis_tready and the other
//   tvalid. The consumer registers the pair (both cores load it into their first stage with
//   the output slice's ready as the enable), so its throughput is one pair per clock.
module tarmac_join2 #(
  parameter int A_W   = 8,  // width of a's tdata
  parameter int B_W   = 8,  // width of b's tdata
  parameter int CFG_W = 8   // width of the per-frame settings word
) (
  input  logic                 clk,
  input  logic                 rst,            // synchronous, active high
  input  logic [A_W-1:0]       s_a_axis_tdata,
  input  logic                 s_a_axis_tvalid,
  output logic                 s_a_axis_tready,
  input  logic                 s_a_axis_tuser,
  input  logic                 s_a_axis_tlast,
  input  logic [B_W-1:0]       s_b_axis_tdata,
  input  logic                 s_b_axis_tvalid,
  output logic                 s_b_axis_tready,
  input  logic                 s_b_axis_tuser,
  input  logic                 s_b_axis_tlast,
  output logic [A_W+B_W-1:0]   m_axis_tdata,   // {b, a}
  output logic                 m_axis_tvalid,
  input  logic                 m_axis_tready,
  output logic                 m_axis_tuser,   // a's
  output logic                 m_axis_tlast,   // a's
  input  logic [CFG_W-1:0]     cfg_frame,      // settings of the next frame (captured at its SOF)
  output logic [CFG_W-1:0]     m_cfg,          // settings of the beat on m_axis
  input  logic                 err_clear,
  output logic                 err_sync        // sticky: inputs out of step, pairs before a SOF
);

  if (A_W < 1 || B_W < 1 || CFG_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_join2: A_W, B_W and CFG_W must be >= 1 (got %0d, %0d, %0d)", A_W, B_W, CFG_W);
  end

  logic adv;                  // the consumer takes a pair this clock if there is one
  logic both;                 // both inputs valid
  logic acc;                  // a pair is taken (passed on or dropped)
  logic sof;                  // the pair on the inputs starts a frame (a's tuser)
  logic keep;                 // ... or belongs to a frame with settings
  logic in_frame_q, err_q;
  logic [CFG_W-1:0] cfg_q;

  assign adv             = m_axis_tready;
  assign both            = s_a_axis_tvalid && s_b_axis_tvalid;
  assign s_a_axis_tready = adv && s_b_axis_tvalid;
  assign s_b_axis_tready = adv && s_a_axis_tvalid;
  assign acc             = both && adv;
  assign sof             = s_a_axis_tuser;
  assign keep            = sof || in_frame_q;

  assign m_axis_tdata  = {s_b_axis_tdata, s_a_axis_tdata};
  assign m_axis_tvalid = both && keep;
  assign m_axis_tuser  = s_a_axis_tuser;
  assign m_axis_tlast  = s_a_axis_tlast;

  // The settings copy needs no reset: it is read only after a SOF has loaded it.
  assign m_cfg = sof ? cfg_frame : cfg_q;
  always_ff @(posedge clk) begin
    if (acc && sof) cfg_q <= cfg_frame;
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q <= 1'b0;
      err_q      <= 1'b0;
    end else begin
      if (acc && sof) in_frame_q <= 1'b1;
      err_q <= (err_q && !err_clear)
            || (acc && (!keep || s_a_axis_tuser != s_b_axis_tuser
                              || s_a_axis_tlast != s_b_axis_tlast));
    end
  end
  assign err_sync = err_q;

endmodule

// SPDX-License-Identifier: Apache-2.0
// Flow properties from an input stream to an output stream: beat counting, order and bounded response.
//
// For a block whose output beat n comes from input beat n (FIFO, register slice, line buffer,
// a pixel-wise core), with `in_beat` / `out_beat` the handshake pulses of tarmac_axis_props:
//
// * count_*: beats in = beats out + occupancy, where `occupancy` is what the block itself says
//   it holds (its count port, or its valid bits through a bind), and occupancy <= CAP. A beat
//   lost or invented breaks the equality at once.
// * order_*: a beat picked by the proof (`pick`: a free signal in a proof, every other beat in
//   simulation) leaves as the output beat with the same number, and there its `out_key`
//   equals the `in_key` it came in with (the payload for a FIFO, tuser/tlast for a window
//   core). A beat dropped, duplicated or swapped is caught even when the counts still agree.
// * resp_*: while in_valid && out_ready hold, an output beat comes at least every RESP
//   clocks; while out_ready holds, in_ready is high at least every RESP_IN clocks (0: not
//   checked). RESP is the documented latency bound of the block.
//
// The tracked beat's state is an output (f_track, f_ahead, f_key) so a core's checker can add
// the invariant that says where inside the block the beat sits, which a k-induction proof of
// the block needs.
module tarmac_axis_flow_props #(
  parameter int  KEY_W  = 8,    // bits compared between an input beat and its output beat
  parameter int  CAP    = 2,    // most beats the block holds
  parameter int  OCC_W  = 4,    // width of occupancy and of the counters: holds CAP + 1
  parameter int  RESP    = 4,   // output beat within RESP clocks (in valid, out ready); 0: off
  parameter int  RESP_IN = 4,   // in_ready within RESP_IN clocks (out ready); 0: off
  parameter bit  COUNT  = 1'b1, // check the counting equality
  parameter bit  ORDER  = 1'b1  // check the picked beat
) (
  input  logic             clk,
  input  logic             rst,
  input  logic             pick,       // free choice: track the input beat of this clock
  input  logic             in_beat,
  input  logic [KEY_W-1:0] in_key,
  input  logic             in_valid,
  input  logic             in_ready,
  input  logic             out_beat,
  input  logic [KEY_W-1:0] out_key,
  input  logic             out_ready,
  input  logic [OCC_W-1:0] occupancy,
  output logic             f_track,    // a picked beat is inside the block
  output logic [OCC_W-1:0] f_ahead,    // beats inside that leave before it
  output logic [KEY_W-1:0] f_key,      // its key
  output logic [OCC_W-1:0] f_inside    // beats in - beats out since reset
);

  if ((1 << OCC_W) <= CAP + 1) begin : gen_bad_occ
    $fatal(1, "tarmac_axis_flow_props: OCC_W=%0d cannot hold CAP+1=%0d", OCC_W, CAP + 1);
  end

  logic f_started_q;
  initial f_started_q = 1'b0;  // read once set, like every other register here

  logic [OCC_W-1:0] inside_q;
  logic             track_q;
  logic [OCC_W-1:0] ahead_q;
  logic [KEY_W-1:0] key_q;
  // Counters of consecutive clocks without the awaited event, saturating one past the bound.
  localparam int RespMax = (RESP > RESP_IN) ? RESP : RESP_IN;
  localparam int WaitW   = $clog2(RespMax + 2);
  localparam logic [WaitW-1:0] WaitTop = WaitW'(RespMax + 1);
  logic [WaitW-1:0] wait_q, wait_in_q;
  logic             match;              // the output beat of this clock is the tracked one

  assign match = track_q && out_beat && (ahead_q == '0);

  always_ff @(posedge clk) begin
    f_started_q <= 1'b1;
    if (rst) begin
      inside_q  <= '0;
      track_q   <= 1'b0;
      ahead_q   <= '0;
      wait_q    <= '0;
      wait_in_q <= '0;
    end else begin
      inside_q <= inside_q + OCC_W'(in_beat) - OCC_W'(out_beat);
      if (match) begin
        track_q <= 1'b0;
      end else if (track_q && out_beat) begin
        ahead_q <= ahead_q - OCC_W'(1);
      end
      if (!track_q && pick && in_beat) begin
        // The beats inside before this one, less the one leaving in this same clock.
        track_q <= 1'b1;
        ahead_q <= inside_q - OCC_W'(out_beat);
        key_q   <= in_key;
      end
      if (in_valid && out_ready && !out_beat) begin
        wait_q <= (wait_q == WaitTop) ? wait_q : wait_q + WaitW'(1);
      end else begin
        wait_q <= '0;
      end
      if (out_ready && !in_ready) begin
        wait_in_q <= (wait_in_q == WaitTop) ? wait_in_q : wait_in_q + WaitW'(1);
      end else begin
        wait_in_q <= '0;
      end
    end
  end

  assign f_track  = track_q;
  assign f_ahead  = ahead_q;
  assign f_key    = key_q;
  assign f_inside = inside_q;

  always_ff @(posedge clk) begin
    if (f_started_q && !rst) begin
      if (COUNT) begin
        count_occupancy: assert (inside_q == occupancy);
        count_cap:       assert (inside_q <= OCC_W'(CAP));
      end
      if (ORDER) begin
        order_key:   assert (!match || out_key == key_q);
        order_ahead: assert (!track_q || ahead_q < inside_q);
      end
    end
  end

  if (RESP > 0) begin : gen_resp
    always_ff @(posedge clk) begin
      if (f_started_q && !rst) begin
        resp_out: assert (wait_q < WaitW'(RESP));
      end
    end
  end
  if (RESP_IN > 0) begin : gen_resp_in
    always_ff @(posedge clk) begin
      if (f_started_q && !rst) begin
        resp_in: assert (wait_in_q < WaitW'(RESP_IN));
      end
    end
  end

endmodule

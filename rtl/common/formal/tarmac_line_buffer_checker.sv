// SPDX-License-Identifier: Apache-2.0
// Stream-contract checker of tarmac_line_buffer, bound into every instance (tarmac_line_buffer.formal.yaml).
//
// One output beat per input beat, in order, with the input's tuser/tlast and pixel (slice 0):
// that is the stream contract of the line buffer. The other slices (the rows above) and
// m_rows_valid are its function, checked bit-exactly by tests/rtl/test_common_line_buffer.py;
// here they only have to hold while the output is stalled. The stage registers (by name) and
// the output slice's registers (connected explicitly) feed the induction invariants.
module tarmac_line_buffer_checker #(
  parameter int DATA_W = 8,     // as the bound instance
  parameter int MAX_W  = 1024,
  parameter int LINES  = 3
) (
  input logic                    clk,
  input logic                    rst,
  input logic [DATA_W-1:0]       s_axis_tdata,
  input logic                    s_axis_tvalid,
  input logic                    s_axis_tready,
  input logic                    s_axis_tuser,
  input logic                    s_axis_tlast,
  input logic [LINES*DATA_W-1:0] m_axis_tdata,
  input logic                    m_axis_tvalid,
  input logic                    m_axis_tready,
  input logic                    m_axis_tuser,
  input logic                    m_axis_tlast,
  input logic [LINES-1:0]        m_rows_valid,
  input logic                    b_valid_q,
  input logic [DATA_W-1:0]       b_pix_q,
  input logic                    b_user_q,
  input logic                    b_last_q,
  input logic                    a_valid_q,
  input logic [DATA_W-1:0]       a_pix_q,
  input logic                    a_user_q,
  input logic                    a_last_q,
  input logic                    f_out_valid,   // u_out.out_valid_q
  input logic                    f_skid_valid,  // u_out.skid_valid_q
  input logic [LINES*DATA_W+1:0] f_skid_data    // u_out.skid_data_q without m_rows_valid
);

  localparam int KeyW = DATA_W + 2;  // {tuser, tlast, pixel}
  // Response bound: input stage, RAM output stage, output slice (ready one clock after reset).
  localparam int Resp = 4;
  localparam int MW   = $clog2(MAX_W);  // only to use MAX_W: the contract does not depend on it

`ifdef FORMAL
  (* anyseq *) logic f_pick;
`else
  logic f_pick;
  assign f_pick = 1'b1;
`endif

  logic s_beat, m_beat, s_end, m_end;
  logic f_track;
  logic [3:0] f_ahead, f_inside, n_out;
  logic [KeyW-1:0] f_key, k_out, k_skid, k_a, k_b;

  tarmac_axis_props #(.DATA_W(DATA_W), .INPUT(1'b1)) u_s (
    .clk (clk), .rst (rst), .tdata (s_axis_tdata), .tvalid (s_axis_tvalid),
    .tready (s_axis_tready), .tuser (s_axis_tuser), .tlast (s_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (s_beat), .frame_end (s_end)
  );

  tarmac_axis_props #(.DATA_W(LINES * DATA_W + LINES), .INPUT(1'b0)) u_m (
    .clk (clk), .rst (rst), .tdata ({m_rows_valid, m_axis_tdata}), .tvalid (m_axis_tvalid),
    .tready (m_axis_tready), .tuser (m_axis_tuser), .tlast (m_axis_tlast),
    .frame_w ('0), .frame_h ('0), .beat (m_beat), .frame_end (m_end)
  );

  assign k_out  = {m_axis_tuser, m_axis_tlast, m_axis_tdata[DATA_W-1:0]};
  assign k_skid = {f_skid_data[LINES*DATA_W+1], f_skid_data[LINES*DATA_W], f_skid_data[DATA_W-1:0]};
  assign k_a    = {a_user_q, a_last_q, a_pix_q};
  assign k_b    = {b_user_q, b_last_q, b_pix_q};

  tarmac_axis_flow_props #(
    .KEY_W (KeyW), .CAP (4), .OCC_W (4), .RESP (Resp), .RESP_IN (3)
  ) u_flow (
    .clk (clk), .rst (rst), .pick (f_pick),
    .in_beat (s_beat), .in_key ({s_axis_tuser, s_axis_tlast, s_axis_tdata}),
    .in_valid (s_axis_tvalid), .in_ready (s_axis_tready),
    .out_beat (m_beat), .out_key (k_out), .out_ready (m_axis_tready),
    .occupancy (4'(b_valid_q) + 4'(a_valid_q) + 4'(f_out_valid) + 4'(f_skid_valid)),
    .f_track (f_track), .f_ahead (f_ahead), .f_key (f_key), .f_inside (f_inside)
  );

  // ---- invariants for induction: the stages from oldest to newest are the output register,
  // the skid register, stage A, stage B; a tracked beat with k beats ahead is the k-th valid one.
  logic unused;
  assign unused = ^{s_end, m_end, f_inside, f_skid_data, MW};
  assign n_out  = 4'(f_out_valid) + 4'(f_skid_valid);

`ifndef TARMAC_FORMAL_NO_INV  // broken variants are shown to fail the contract alone
  always_ff @(posedge clk) begin
    if (!rst) begin
      inv_slice: assert (!f_skid_valid || f_out_valid);
      inv_out:   assert (m_axis_tvalid == f_out_valid);
      if (f_track) begin
        if (f_ahead == 4'd0 && f_out_valid) begin
          inv_track_out: assert (k_out == f_key);
        end else if (f_ahead == 4'd1 && f_skid_valid) begin
          inv_track_skid: assert (k_skid == f_key);
        end else if (f_ahead == n_out && a_valid_q) begin
          inv_track_a: assert (k_a == f_key);
        end else begin
          inv_track_b: assert (b_valid_q && f_ahead == n_out + 4'(a_valid_q) && k_b == f_key);
        end
      end
    end
  end
`endif

endmodule

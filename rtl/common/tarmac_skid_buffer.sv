// SPDX-License-Identifier: Apache-2.0
// AXI4-Stream register slice (skid buffer): full throughput, every output and s_axis_tready registered.
//
// Two data registers: the output register (m_axis_tdata) and a skid register that catches the one
// beat accepted in the cycle when m_axis_tready falls while s_axis_tready (a register, so one cycle late)
// is still high. s_axis_tready is computed from the registered state only, so no combinational path
// runs from m_axis_tready to s_axis_tready or from s_axis_tvalid to m_axis_tvalid: the slice cuts both the forward and
// the backward timing paths. Latency is one clock; throughput one beat per clock. Sideband
// signals (tuser, tlast, ...) are packed into the data bus by the user.
module tarmac_skid_buffer #(
  parameter int DATA_W = 8  // width of the payload (tdata plus any packed tuser/tlast)
) (
  input  logic              clk,
  input  logic              rst,      // synchronous, active high; empties the slice
  input  logic [DATA_W-1:0] s_axis_tdata,
  input  logic              s_axis_tvalid,
  output logic              s_axis_tready,
  output logic [DATA_W-1:0] m_axis_tdata,
  output logic              m_axis_tvalid,
  input  logic              m_axis_tready
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_skid_buffer: DATA_W must be >= 1 (got %0d)", DATA_W);
  end

  logic [DATA_W-1:0] out_data_q, out_data_d;
  logic              out_valid_q, out_valid_d;
  logic [DATA_W-1:0] skid_data_q, skid_data_d;
  logic              skid_valid_q, skid_valid_d;
  logic              ready_q, ready_d;

  always_comb begin
    out_data_d   = out_data_q;
    out_valid_d  = out_valid_q;
    skid_data_d  = skid_data_q;
    skid_valid_d = skid_valid_q;

    if (ready_q) begin
      // The source may present a beat; it is accepted when s_axis_tvalid is high.
      if (m_axis_tready || !out_valid_q) begin
        // Output register frees up (or is empty): the beat goes straight to it.
        out_valid_d = s_axis_tvalid;
        out_data_d  = s_axis_tdata;
      end else begin
        // Output is stalled: the beat lands in the skid register.
        skid_valid_d = s_axis_tvalid;
        skid_data_d  = s_axis_tdata;
      end
    end else if (m_axis_tready) begin
      // Not accepting, skid register full: drain it into the output register.
      out_valid_d  = skid_valid_q;
      out_data_d   = skid_data_q;
      skid_valid_d = 1'b0;
    end

    // Ready next cycle exactly when the skid register will be empty: then whatever happens
    // downstream there is room for one more beat.
    ready_d = !skid_valid_d;
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      out_valid_q  <= 1'b0;
      skid_valid_q <= 1'b0;
      ready_q      <= 1'b0;
    end else begin
      out_valid_q  <= out_valid_d;
      skid_valid_q <= skid_valid_d;
      ready_q      <= ready_d;
    end
  end

  // Data registers carry no reset: their contents matter only while the valid bit is set.
  always_ff @(posedge clk) begin
    out_data_q  <= out_data_d;
    skid_data_q <= skid_data_d;
  end

  assign s_axis_tready = ready_q;
  assign m_axis_tdata  = out_data_q;
  assign m_axis_tvalid = out_valid_q;

endmodule

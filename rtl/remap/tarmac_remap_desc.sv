// SPDX-License-Identifier: Apache-2.0
// tarmac_remap frame descriptors: two entries of per-frame settings between input and output.
//
// The input side writes an entry at each start of frame (the frame's size and fill, captured
// at its SOF handshake, and the global index of its row 0); one clock later the entry's
// derived row bounds are computed and it becomes ready. The output side picks it up
// (`out_load`), and the entry is freed when the frame's last pixel leaves the pipeline
// (`exit_eof`, tagged with the entry). Two entries let frame k+1 be written while frame k
// drains; a third frame waits at the input.
module tarmac_remap_desc #(
  parameter int DATA_W  = 8,
  parameter int MAX_W   = 1024,
  parameter int MAX_H   = 1024,
  parameter int N_LINES = 256
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic                       wr,        // write entry wr_ptr (input SOF)
  input  logic                       wr_ptr,
  input  logic [$clog2(MAX_W+1)-1:0] wr_w,
  input  logic [$clog2(MAX_H+1)-1:0] wr_h,
  input  logic [DATA_W-1:0]          wr_fill,
  input  logic [$clog2(MAX_H+N_LINES)+1:0] wr_base,  // global index of the frame's row 0

  input  logic                       out_load,  // the output side takes entry rd_ptr
  input  logic                       rd_ptr,
  output logic [$clog2(MAX_W+1)-1:0] rd_w,
  output logic [$clog2(MAX_H+1)-1:0] rd_h,
  output logic [$clog2(N_LINES)-1:0] rd_slot,  // buffer slot of the frame's row 0
  output logic [$clog2(MAX_H+N_LINES)+1:0] rd_need,  // rows_done needed before output row 0
  output logic [$clog2(MAX_H+N_LINES)+1:0] rd_end,   // base + H

  input  logic                       exit_eof,  // last pixel of the frame of entry exit_tag left
  input  logic                       exit_tag,

  input  logic                       fill_tag,  // entry whose fill is read
  output logic [DATA_W-1:0]          fill,

  output logic [1:0]                 full,      // entry holds a frame not yet fully output
  output logic [1:0]                 ready      // entry complete, not yet picked up
);

  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  localparam int NP = N_LINES / 2;
  localparam int GW = $clog2(MAX_H + N_LINES) + 2;

  logic [1:0]             desc_full_q;
  logic [1:0]             desc_ready_q;
  logic [1:0]             desc_prep_q;   // entry written last clock: derived values pending
  logic [1:0][WW-1:0]     desc_w_q;
  logic [1:0][HW-1:0]     desc_h_q;
  logic [1:0][DATA_W-1:0] desc_fill_q;
  logic [1:0][GW-1:0]     desc_base_q;
  logic [1:0][GW-1:0]     desc_need_q;
  logic [1:0][GW-1:0]     desc_end_q;

  always_ff @(posedge clk) begin
    for (int e = 0; e < 2; e++) begin
      if (wr && wr_ptr == e[0]) begin
        desc_w_q[e]    <= wr_w;
        desc_h_q[e]    <= wr_h;
        desc_fill_q[e] <= wr_fill;
        desc_base_q[e] <= wr_base;
      end
      if (desc_prep_q[e]) begin
        // Output row 0 needs input rows 0 .. min(REACH_DOWN + 1, H - 1).
        desc_need_q[e] <= desc_base_q[e] +
                          ((GW'(desc_h_q[e]) < GW'(NP)) ? GW'(desc_h_q[e]) : GW'(NP));
        desc_end_q[e]  <= desc_base_q[e] + GW'(desc_h_q[e]);
      end
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      desc_full_q  <= '0;
      desc_ready_q <= '0;
      desc_prep_q  <= '0;
    end else begin
      for (int e = 0; e < 2; e++) begin
        desc_prep_q[e] <= wr && wr_ptr == e[0];
        if (wr && wr_ptr == e[0]) begin
          desc_full_q[e] <= 1'b1;
        end else if (exit_eof && exit_tag == e[0]) begin
          desc_full_q[e] <= 1'b0;
        end
        if (desc_prep_q[e]) begin
          desc_ready_q[e] <= 1'b1;
        end else if (out_load && rd_ptr == e[0]) begin
          desc_ready_q[e] <= 1'b0;
        end
      end
    end
  end

  assign rd_w    = desc_w_q[rd_ptr];
  assign rd_h    = desc_h_q[rd_ptr];
  assign rd_slot = desc_base_q[rd_ptr][$clog2(N_LINES)-1:0];
  assign rd_need = desc_need_q[rd_ptr];
  assign rd_end  = desc_end_q[rd_ptr];
  assign fill    = desc_fill_q[fill_tag];
  assign full    = desc_full_q;
  assign ready   = desc_ready_q;

endmodule

// SPDX-License-Identifier: Apache-2.0
// Table-driven remap (lens undistortion, rectification): bilinear, one pixel per clock.
//
// Contract: docs/cores/remap.md (thesis §2.3 eq. 2.3-2.8, §4.2.1). In short:
//
// * Input lines go into a circular buffer of N_LINES lines split into four block-RAM banks by
//   (global row parity, column parity), so the four neighbours A, B, C, D of a source point are
//   always in four different banks and are read in the same clock.
// * Rows are numbered globally (modulo 2^GW) across frames, so the input of frame k+1 can fill
//   the buffer while the output of frame k drains. Two counters arbitrate the buffer:
//   `rows_done_q` (input rows fully written) gates the output, `rel_q` (output rows whose reads
//   have all been issued to the RAM) gates the input.
// * The output pipeline advances as one block whenever the output register slice has room
//   (`adv`, a register), so no combinational path runs from m_axis_tready into the datapath.
// * Per-frame settings travel in a two-entry descriptor table written at the input start of
//   frame and read by the output side; an entry is freed when its last pixel leaves.
//
// Submodules, in the order a pixel meets them:
//   tarmac_remap_writer  input slice, settings capture, row writer (global row count)
//   tarmac_remap_desc    two frame descriptors between input and output
//   tarmac_remap_issue   coefficient slice, output raster, row gating, decode (q1)
//   tarmac_remap_banks   the four block-RAM banks: write stages, read addresses, q2 .. q7
//   tarmac_remap_interp  border rule, weights, bilinear sum (q2 .. q11)
// and here: the side-band delay lines of the read pipeline, row release, output slice,
// status flags.
module tarmac_remap #(
  // Ranges: tarmac.models.remap.PARAMS (the checks below say the same; a test elaborates
  // both sides of every bound).
  parameter int DATA_W  = 8,     // pixel width: 8 (mono8) or 24 (RGB888); a multiple of 8, 8 .. 32
  parameter int MAX_W   = 1024,  // largest run-time width; even, 4 .. 2048
  parameter int MAX_H   = 1024,  // largest run-time height; 1 .. 4096
  parameter int N_LINES = 256    // lines in the circular buffer; power of two, 8 .. 512
) (
  input  logic                       clk,
  input  logic                       rst,

  input  logic [$clog2(MAX_W+1)-1:0] cfg_width,
  input  logic [$clog2(MAX_H+1)-1:0] cfg_height,
  input  logic [DATA_W-1:0]          cfg_fill,

  input  logic [DATA_W-1:0]          s_axis_tdata,
  input  logic                       s_axis_tvalid,
  output logic                       s_axis_tready,
  input  logic                       s_axis_tuser,
  input  logic                       s_axis_tlast,

  input  logic [31:0]                s_coef_tdata,
  input  logic                       s_coef_tvalid,
  output logic                       s_coef_tready,
  input  logic                       s_coef_tuser,

  output logic [DATA_W-1:0]          m_axis_tdata,
  output logic                       m_axis_tvalid,
  input  logic                       m_axis_tready,
  output logic                       m_axis_tuser,
  output logic                       m_axis_tlast,

  input  logic                       err_clear,
  output logic [3:0]                 status_err
);

  // ------------------------------------------------------------------ parameters
  localparam int WW  = $clog2(MAX_W + 1);   // width of cfg_width
  localparam int HW  = $clog2(MAX_H + 1);   // width of cfg_height
  localparam int LW  = $clog2(N_LINES);     // buffer slot index
  localparam int PW  = LW - 1;              // slot-pair index
  localparam int CW  = $clog2(MAX_W / 2);   // bank column index
  // Global row counters: differences stay within MAX_H + N_LINES (see rows_done / rel_q).
  localparam int GW  = $clog2(MAX_H + N_LINES) + 2;

  if (DATA_W < 8 || DATA_W > 32 || DATA_W % 8 != 0) begin : gen_bad_data_w
    $fatal(1, "tarmac_remap: DATA_W must be a multiple of 8 within 8..32 (got %0d)", DATA_W);
  end
  if (MAX_W < 4 || MAX_W > 2048 || MAX_W % 2 != 0) begin : gen_bad_max_w
    $fatal(1, "tarmac_remap: MAX_W must be even and within 4..2048 (got %0d)", MAX_W);
  end
  if (MAX_H < 1 || MAX_H > 4096) begin : gen_bad_max_h
    $fatal(1, "tarmac_remap: MAX_H must be within 1..4096 (got %0d)", MAX_H);
  end
  if (N_LINES < 8 || N_LINES > 512 || (N_LINES & (N_LINES - 1)) != 0) begin : gen_bad_n_lines
    $fatal(1, "tarmac_remap: N_LINES must be a power of two within 8..512 (got %0d)", N_LINES);
  end

  // ------------------------------------------------------------------ input side
  logic [GW-1:0]     rows_done;   // input rows complete (global count)
  logic [GW-1:0]     rel_q;       // output rows whose buffer reads are all issued (global count)
  logic              adv;         // the read pipeline moves this clock
  logic [1:0]        desc_full, desc_ready;
  logic              desc_wr, desc_ptr;
  logic [WW-1:0]     desc_w;
  logic [HW-1:0]     desc_h;
  logic [DATA_W-1:0] desc_fill;
  logic [3:0]        wa_en;
  logic [PW-1:0]     wa_pair;
  logic [CW-1:0]     wa_col;
  logic [DATA_W-1:0] wa_data;
  logic [1:0]        err_in;

  tarmac_remap_writer #(
    .DATA_W  (DATA_W),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_writer (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (cfg_width),
    .cfg_height    (cfg_height),
    .cfg_fill      (cfg_fill),
    .s_axis_tdata  (s_axis_tdata),
    .s_axis_tvalid (s_axis_tvalid),
    .s_axis_tready (s_axis_tready),
    .s_axis_tuser  (s_axis_tuser),
    .s_axis_tlast  (s_axis_tlast),
    .rel           (rel_q),
    .rows_done     (rows_done),
    .desc_full     (desc_full),
    .desc_wr       (desc_wr),
    .desc_ptr      (desc_ptr),
    .desc_w        (desc_w),
    .desc_h        (desc_h),
    .desc_fill     (desc_fill),
    .wa_en         (wa_en),
    .wa_pair       (wa_pair),
    .wa_col        (wa_col),
    .wa_data       (wa_data),
    .err_in        (err_in)
  );

  // ------------------------------------------------------------------ descriptors
  logic              out_load, out_ptr;
  logic [WW-1:0]     rd_w;
  logic [HW-1:0]     rd_h;
  logic [LW-1:0]     rd_slot;
  logic [GW-1:0]     rd_need, rd_end;
  logic              exit_eof;    // last pixel of a frame leaves the pipeline
  logic              exit_tag;
  logic [DATA_W-1:0] q10_fill_data;

  // Pipeline flags carried with every pixel: {tag, sof, eol, eof}.
  localparam int FW = 4;
  logic          q1_v, q4_v, q11_v;
  logic [FW-1:0] q1_f, q4_f, q10_f, q11_f;
  logic          q1_fill, q7_fill;

  tarmac_remap_desc #(
    .DATA_W  (DATA_W),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_desc (
    .clk      (clk),
    .rst      (rst),
    .wr       (desc_wr),
    .wr_ptr   (desc_ptr),
    .wr_w     (desc_w),
    .wr_h     (desc_h),
    .wr_fill  (desc_fill),
    .wr_base  (rows_done),
    .out_load (out_load),
    .rd_ptr   (out_ptr),
    .rd_w     (rd_w),
    .rd_h     (rd_h),
    .rd_slot  (rd_slot),
    .rd_need  (rd_need),
    .rd_end   (rd_end),
    .exit_eof (exit_eof),
    .exit_tag (exit_tag),
    .fill_tag (q10_f[3]),
    .fill     (q10_fill_data),
    .full     (desc_full),
    .ready    (desc_ready)
  );

  // ------------------------------------------------------------------ output issue
  logic          q1_xb, q1_yb;
  logic [5:0]    q1_fx, q1_fy;
  logic [10:0]   q1_x0;
  logic [LW-1:0] q1_slot;
  logic          err_coef, err_reach;

  tarmac_remap_issue #(
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_issue (
    .clk           (clk),
    .rst           (rst),
    .s_coef_tdata  (s_coef_tdata),
    .s_coef_tvalid (s_coef_tvalid),
    .s_coef_tready (s_coef_tready),
    .s_coef_tuser  (s_coef_tuser),
    .adv           (adv),
    .rows_done     (rows_done),
    .desc_ready    (desc_ready),
    .out_load      (out_load),
    .out_ptr_q     (out_ptr),
    .rd_w          (rd_w),
    .rd_h          (rd_h),
    .rd_slot       (rd_slot),
    .rd_need       (rd_need),
    .rd_end        (rd_end),
    .q1_v          (q1_v),
    .q1_f          (q1_f),
    .q1_fill       (q1_fill),
    .q1_xb         (q1_xb),
    .q1_yb         (q1_yb),
    .q1_fx         (q1_fx),
    .q1_fy         (q1_fy),
    .q1_x0         (q1_x0),
    .q1_slot       (q1_slot),
    .err_coef      (err_coef),
    .err_reach     (err_reach)
  );

  // ------------------------------------------------------------------ banks and arithmetic
  logic [3:0][DATA_W-1:0] q7_d;
  logic [DATA_W-1:0]      q11_pix;

  tarmac_remap_banks #(
    .DATA_W  (DATA_W),
    .MAX_W   (MAX_W),
    .N_LINES (N_LINES)
  ) u_banks (
    .clk     (clk),
    .rst     (rst),
    .adv     (adv),
    .wa_en   (wa_en),
    .wa_pair (wa_pair),
    .wa_col  (wa_col),
    .wa_data (wa_data),
    .q1_slot (q1_slot),
    .q1_x0   (q1_x0),
    .q1_fill (q1_fill),
    .q7_d    (q7_d)
  );

  tarmac_remap_interp #(
    .DATA_W (DATA_W)
  ) u_interp (
    .clk       (clk),
    .adv       (adv),
    .q1_fx     (q1_fx),
    .q1_fy     (q1_fy),
    .q1_xb     (q1_xb),
    .q1_yb     (q1_yb),
    .q1_pr     (q1_slot[0]),
    .q1_pc     (q1_x0[0]),
    .q7_d      (q7_d),
    .q7_fill   (q7_fill),
    .fill_data (q10_fill_data),
    .q11_pix   (q11_pix)
  );

  // ------------------------------------------------------------------ side-band delay lines
  // valid q1 -> q4 -> q11 (reset), flags q1 -> q4 -> q10 -> q11, fill flag q1 -> q7 (then
  // inside tarmac_bilinear); q4 and q10 are tapped (row release, fill lookup).
  tarmac_delay #(.DATA_W(1),  .DEPTH(3), .RESET(1'b1)) u_v_q4  (.clk(clk), .rst(rst), .en(adv), .d(q1_v),    .q(q4_v));
  tarmac_delay #(.DATA_W(1),  .DEPTH(7), .RESET(1'b1)) u_v_q11 (.clk(clk), .rst(rst), .en(adv), .d(q4_v),    .q(q11_v));
  tarmac_delay #(.DATA_W(FW), .DEPTH(3))               u_f_q4  (.clk(clk), .rst(rst), .en(adv), .d(q1_f),    .q(q4_f));
  tarmac_delay #(.DATA_W(FW), .DEPTH(6))               u_f_q10 (.clk(clk), .rst(rst), .en(adv), .d(q4_f),    .q(q10_f));
  tarmac_delay #(.DATA_W(FW), .DEPTH(1))               u_f_q11 (.clk(clk), .rst(rst), .en(adv), .d(q10_f),   .q(q11_f));
  tarmac_delay #(.DATA_W(1),  .DEPTH(6))               u_fill  (.clk(clk), .rst(rst), .en(adv), .d(q1_fill), .q(q7_fill));

  // An output row is released when its last pixel leaves q4: from then on no stalled pixel
  // re-reads its rows. The sdp RAM is read-first, so a write in that same edge is harmless.
  always_ff @(posedge clk) begin
    if (rst) begin
      rel_q <= '0;
    end else if (adv && q4_v && q4_f[1]) begin
      rel_q <= rel_q + GW'(1);
    end
  end

  assign exit_eof = adv && q11_v && q11_f[0];
  assign exit_tag = q11_f[3];

  // ---- output slice: its registered ready is the pipeline's advance
  logic [DATA_W+1:0] m_beat;

  tarmac_skid_buffer #(
    .DATA_W(DATA_W + 2)
  ) u_out_skid (
    .clk     (clk),
    .rst     (rst),
    .s_axis_tdata  ({q11_f[2], q11_f[1], q11_pix}),
    .s_axis_tvalid (q11_v),
    .s_axis_tready (adv),
    .m_axis_tdata  (m_beat),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign {m_axis_tuser, m_axis_tlast, m_axis_tdata} = m_beat;

  // ================================================================== status
  // A flag raised in the clock of err_clear survives it.
  logic [3:0] err_set;
  logic [3:0] err_q;

  assign err_set = {err_reach, err_coef, err_in};

  always_ff @(posedge clk) begin
    if (rst) begin
      err_q <= '0;
    end else begin
      err_q <= (err_clear ? 4'b0000 : err_q) | err_set;
    end
  end

  assign status_err = err_q;

endmodule

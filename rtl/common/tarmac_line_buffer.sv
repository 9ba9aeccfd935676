// SPDX-License-Identifier: Apache-2.0
// Line buffer: for every input pixel, the vertical window column of LINES rows at the same x.
//
// For input pixel (x, y) the output beat carries
//   m_axis_tdata[DATA_W*i +: DATA_W] = pixel (x, y - i),  i = 0 ... LINES-1
// (slice 0 is the input pixel itself), with the input's tuser/tlast, and
//   m_rows_valid[i] = 1 when row y - i belongs to the current frame (i <= y).
// Slices whose m_rows_valid bit is 0 hold rows of the previous frame (or power-up garbage):
// border handling (replicate, zero, skip) is the windowed core's choice.
//
// Storage is one tarmac_sdp_ram_oreg of MAX_W words of (LINES-1)*DATA_W bits: word x holds
// the pixels of the last LINES-1 rows at column x. Each accepted pixel reads its word (two
// clocks: the RAM's read latch is stage B, its output register stage A), and when the column
// leaves stage A the word is written back shifted by one row with the new pixel at the bottom.
// The output register keeps the block RAM's slow read latch off every fabric path (ECP5).
// A read can miss a write of the same column that is still in flight (lines of one or two
// pixels, or an over-long line): a bypass carries the newest such word instead, taken at
// the read (the write landing in that clock) and again on the move into stage A (the write
// of the pixel just ahead).
//
// Line length follows the stream: x returns to 0 after tlast and at tuser (start of frame), so
// any run-time width up to MAX_W works without configuration. A line longer than MAX_W keeps
// writing its last column and sets err_long_line (sticky until err_clear or rst).
//
// Throughput one pixel per clock; latency three clocks (RAM read latch, RAM output register,
// output slice); every output comes from a register, s_axis_tready from registers through
// two gates.
module tarmac_line_buffer #(
  parameter int DATA_W = 8,     // pixel width in bits
  parameter int MAX_W  = 1024,  // longest line, >= 2
  parameter int LINES  = 3      // window height (rows per output column), >= 2
) (
  input  logic                      clk,
  input  logic                      rst,
  input  logic [DATA_W-1:0]         s_axis_tdata,
  input  logic                      s_axis_tvalid,
  output logic                      s_axis_tready,
  input  logic                      s_axis_tuser,
  input  logic                      s_axis_tlast,
  output logic [LINES*DATA_W-1:0]   m_axis_tdata,
  output logic                      m_axis_tvalid,
  input  logic                      m_axis_tready,
  output logic                      m_axis_tuser,
  output logic                      m_axis_tlast,
  output logic [LINES-1:0]          m_rows_valid,
  input  logic                      err_clear,
  output logic                      err_long_line
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_line_buffer: DATA_W must be >= 1 (got %0d)", DATA_W);
  end
  if (MAX_W < 2) begin : gen_bad_max_w
    $fatal(1, "tarmac_line_buffer: MAX_W must be >= 2 (got %0d)", MAX_W);
  end
  if (LINES < 2) begin : gen_bad_lines
    $fatal(1, "tarmac_line_buffer: LINES must be >= 2 (got %0d)", LINES);
  end

  localparam int XW     = $clog2(MAX_W);          // column address bits
  localparam int MemW   = (LINES - 1) * DATA_W;   // one RAM word: LINES-1 stored rows
  localparam int RowW   = $clog2(LINES);          // saturating row counter, 0 ... LINES-1
  localparam int SkidW  = LINES * DATA_W + 2 + LINES;  // column, tuser, tlast, rows_valid

  localparam logic [XW-1:0]   LastX   = XW'(MAX_W - 1);
  localparam logic [RowW-1:0] LastRow = RowW'(LINES - 1);

  // ---- input side: column counter and row counter
  logic              accept;
  logic [XW-1:0]     x_q, x_d;          // column of the next pixel (when it is not a SOF)
  logic [RowW-1:0]   row_q, row_d;      // rows completed in this frame, saturated at LINES-1
  logic [XW-1:0]     pix_x;             // column of the pixel being accepted
  logic [RowW-1:0]   pix_row;
  logic              err_q, err_d;

  // ---- stage B (its word is in the RAM's read latch) and stage A (in its output register)
  logic              b_valid_q, b_valid_d;
  logic [DATA_W-1:0] b_pix_q;
  logic [XW-1:0]     b_x_q;
  logic [RowW-1:0]   b_row_q;
  logic              b_user_q, b_last_q;
  logic              b_byp_q;           // its column was written as it was read: b_byp_word_q
  logic [MemW-1:0]   b_byp_word_q;
  logic              b_move;            // B moves into A
  logic              a_valid_q, a_valid_d;
  logic [DATA_W-1:0] a_pix_q;
  logic [XW-1:0]     a_x_q;
  logic [RowW-1:0]   a_row_q;
  logic              a_user_q, a_last_q;
  logic              a_byp_q;           // the RAM word is stale: use a_byp_word_q
  logic [MemW-1:0]   a_byp_word_q;
  logic              a_take;            // the column moves into the output register slice
  logic              hit_b;             // the column written this clock is B's

  logic              wr_en;
  logic [XW-1:0]     wr_addr;
  logic [MemW-1:0]   wr_data;
  logic [MemW-1:0]   rd_data;
  logic [MemW-1:0]   a_word;

  // ---- output register slice
  logic [SkidW-1:0]  skid_in, skid_out;
  logic              skid_ready;
  logic [LINES-1:0]  a_rows_valid;

  assign a_take        = a_valid_q && skid_ready;
  assign b_move        = b_valid_q && (!a_valid_q || a_take);
  assign s_axis_tready = !b_valid_q || b_move;
  assign accept        = s_axis_tvalid && s_axis_tready;

  // A start of frame restarts both counters at this very pixel.
  assign pix_x   = s_axis_tuser ? '0 : x_q;
  assign pix_row = s_axis_tuser ? '0 : row_q;

  always_comb begin
    x_d   = x_q;
    row_d = row_q;
    err_d = err_q && !err_clear;
    if (accept) begin
      if (s_axis_tlast) begin
        x_d   = '0;
        row_d = (pix_row == LastRow) ? pix_row : pix_row + 1'b1;
      end else begin
        row_d = pix_row;
        if (pix_x == LastX) begin
          x_d   = pix_x;  // too long: keep overwriting the last column
          err_d = 1'b1;
        end else begin
          x_d = pix_x + 1'b1;
        end
      end
    end
  end

  // ---- RAM: read on accept, write back when the column leaves stage A
  assign a_word  = a_byp_q ? a_byp_word_q : rd_data;
  assign wr_en   = a_take;
  assign wr_addr = a_x_q;

  if (LINES > 2) begin : gen_shift
    assign wr_data = {a_word[MemW-DATA_W-1:0], a_pix_q};
  end else begin : gen_no_shift
    assign wr_data = a_pix_q;
  end

  // A read of the address being written takes the bypass word (a_byp_q), never the RAM's,
  // so the RAM's read-first rule can be waived (no second bypass after the RAM).
  // A read colliding with the write in the same clock gets an undefined word from the RAM;
  // it is never used (b_byp_q), as the RAM requires.
  tarmac_sdp_ram_oreg #(
    .DATA_W (MemW),
    .DEPTH  (MAX_W)
  ) u_ram (
    .clk     (clk),
    .wr_en   (wr_en),
    .wr_addr (wr_addr),
    .wr_data (wr_data),
    .rd_en   (accept),
    .rd_addr (pix_x),
    .out_en  (b_move),
    .rd_data (rd_data)
  );

  always_comb begin
    b_valid_d = b_valid_q;
    if (accept) begin
      b_valid_d = 1'b1;
    end else if (b_move) begin
      b_valid_d = 1'b0;
    end
    a_valid_d = a_valid_q;
    if (b_move) begin
      a_valid_d = 1'b1;
    end else if (a_take) begin
      a_valid_d = 1'b0;
    end
  end

  always_ff @(posedge clk) begin
    if (rst) begin
      x_q       <= '0;
      row_q     <= '0;
      err_q     <= 1'b0;
      b_valid_q <= 1'b0;
      a_valid_q <= 1'b0;
    end else begin
      x_q       <= x_d;
      row_q     <= row_d;
      err_q     <= err_d;
      b_valid_q <= b_valid_d;
      a_valid_q <= a_valid_d;
    end
  end

  // Stage B loads with the RAM read, stage A with the RAM's output register. The newest
  // write to a stage's column wins: the one landing as A loads, else the one landing at the
  // read.
  assign hit_b = wr_en && (wr_addr == b_x_q);

  always_ff @(posedge clk) begin
    if (accept) begin
      b_pix_q      <= s_axis_tdata;
      b_x_q        <= pix_x;
      b_row_q      <= pix_row;
      b_user_q     <= s_axis_tuser;
      b_last_q     <= s_axis_tlast;
      b_byp_q      <= wr_en && (wr_addr == pix_x);
      b_byp_word_q <= wr_data;
    end
    if (b_move) begin
      a_pix_q      <= b_pix_q;
      a_x_q        <= b_x_q;
      a_row_q      <= b_row_q;
      a_user_q     <= b_user_q;
      a_last_q     <= b_last_q;
      a_byp_q      <= hit_b || b_byp_q;
      a_byp_word_q <= hit_b ? wr_data : b_byp_word_q;
    end
  end

  // ---- output: column, framing and row validity through a register slice
  always_comb begin
    for (int i = 0; i < LINES; i++) begin
      a_rows_valid[i] = (RowW'(i) <= a_row_q);
    end
  end

  assign skid_in = {a_rows_valid, a_user_q, a_last_q, a_word, a_pix_q};

  tarmac_skid_buffer #(
    .DATA_W (SkidW)
  ) u_out (
    .clk     (clk),
    .rst     (rst),
    .s_axis_tdata  (skid_in),
    .s_axis_tvalid (a_valid_q),
    .s_axis_tready (skid_ready),
    .m_axis_tdata  (skid_out),
    .m_axis_tvalid (m_axis_tvalid),
    .m_axis_tready (m_axis_tready)
  );

  assign m_axis_tdata  = skid_out[LINES*DATA_W-1:0];
  assign m_axis_tlast  = skid_out[LINES*DATA_W];
  assign m_axis_tuser  = skid_out[LINES*DATA_W+1];
  assign m_rows_valid  = skid_out[SkidW-1 -: LINES];
  assign err_long_line = err_q;

endmodule

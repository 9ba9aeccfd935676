// SPDX-License-Identifier: Apache-2.0
// Window unit: a SIZE x SIZE neighbourhood per clock for windowed cores (thesis Fig. 4.39).
//
// For every accepted input pixel (x, y) one output beat carries the window whose bottom-right
// corner is that pixel:
//   m_axis_tdata[DATA_W*(r*SIZE + c) +: DATA_W] = pixel (x - (SIZE-1) + c, y - (SIZE-1) + r)
// (r = 0 top row, c = 0 left column), with m_x, m_y = (x, y), m_full = 1 when the whole window
// is inside the frame (x >= SIZE-1 and y >= SIZE-1), m_eof on the frame's last pixel, and the
// frame's settings (m_width, m_height, m_cfg). Slices outside the frame hold older pixels
// (previous row or frame): a core defines its result there from m_full, never from them.
// Model: tarmac.models.window.
//
// Framing. Geometry comes from cfg_width/cfg_height, captured with s_cfg at the start-of-frame
// handshake (s_axis_tvalid && s_axis_tready && s_axis_tuser). The unit regenerates tlast
// itself, so a malformed frame cannot change the geometry downstream; it sets the sticky
// err_frame when an input tlast is misplaced, and drops every beat between the end of a frame
// and the next tuser (a missing start of frame: the line buffer's rows_valid would otherwise
// trust the previous frame's rows). A tuser inside a frame starts a new frame: the cut one
// never shows m_eof. The settings travel with their frame in a small FIFO (one entry per frame
// inside the unit; a frame has at least one beat and the unit holds at most six, so eight
// entries never fill; a full FIFO would hold the start of frame back rather than lose it).
//
// Throughput one pixel per clock, latency four clocks (line buffer three, window register one).
module tarmac_window #(
  parameter int DATA_W = 8,     // pixel width in bits
  parameter int MAX_W  = 1024,  // widest frame, >= 2
  parameter int MAX_H  = 1024,  // tallest frame, >= 1
  parameter int SIZE   = 5,     // window side, 2 ... 31
  parameter int CFG_W  = 1,     // core settings carried with each frame (s_cfg -> m_cfg)
  localparam int XW = $clog2(MAX_W + 1),  // width/column bits (width itself up to MAX_W)
  localparam int YW = $clog2(MAX_H + 1)
) (
  input  logic                          clk,
  input  logic                          rst,
  input  logic [XW-1:0]                 cfg_width,   // 1 ... MAX_W, read at the SOF handshake
  input  logic [YW-1:0]                 cfg_height,  // 1 ... MAX_H, read at the SOF handshake
  input  logic [CFG_W-1:0]              s_cfg,       // read at the SOF handshake
  input  logic [DATA_W-1:0]             s_axis_tdata,
  input  logic                          s_axis_tvalid,
  output logic                          s_axis_tready,
  input  logic                          s_axis_tuser,
  input  logic                          s_axis_tlast,
  output logic [SIZE*SIZE*DATA_W-1:0]   m_axis_tdata,
  output logic                          m_axis_tvalid,
  input  logic                          m_axis_tready,
  output logic                          m_axis_tuser,
  output logic                          m_axis_tlast,
  output logic [XW-1:0]                 m_x,
  output logic [YW-1:0]                 m_y,
  output logic                          m_full,
  output logic                          m_eof,
  output logic [XW-1:0]                 m_width,
  output logic [YW-1:0]                 m_height,
  output logic [CFG_W-1:0]              m_cfg,
  input  logic                          err_clear,
  output logic                          err_frame     // sticky: misplaced tlast, missing tuser
);

  if (SIZE < 2 || SIZE > 31) begin : gen_bad_size
    $fatal(1, "tarmac_window: SIZE must be 2 ... 31 (got %0d)", SIZE);
  end
  if (MAX_W < 2 || MAX_H < 1) begin : gen_bad_geometry
    $fatal(1, "tarmac_window: MAX_W must be >= 2 and MAX_H >= 1 (got %0d x %0d)", MAX_W, MAX_H);
  end
  if (CFG_W < 1) begin : gen_bad_cfg
    $fatal(1, "tarmac_window: CFG_W must be >= 1 (got %0d)", CFG_W);
  end

  localparam int FifoD  = 8;
  localparam int FifoAW = 3;
  localparam int FcfgW  = XW + YW + CFG_W;
  localparam int ColW   = SIZE * DATA_W;

  // ---------------------------------------------------------------- input gate
  logic              in_frame_q;
  logic [XW-1:0]     gx_q, gwm2_q;    // column; width - 2 of the frame in progress
  logic [YW-1:0]     gy_q, ghm2_q;    // row; height - 2
  logic              xl_q, yl_q;      // gx_q == width - 1, gy_q == height - 1 (a beat ahead)
  logic              w1_q, h1_q;      // width == 1, height == 1
  logic [XW-1:0]     gx;
  logic [YW-1:0]     gy;
  logic              sof_last_x, sof_last_y, sof_w2, sof_h2, w1, h1, xl_n, yl_n;
  logic              pass, sof_acc, acc, lb_tready, lb_tlast, frame_end;
  logic              fifo_full;
  logic              err_q;

  assign pass          = s_axis_tuser || in_frame_q;              // beat belongs to a frame
  assign s_axis_tready = pass ? (lb_tready && !(s_axis_tuser && fifo_full)) : 1'b1;
  assign acc           = s_axis_tvalid && s_axis_tready;
  assign sof_acc       = acc && s_axis_tuser;
  assign gx            = s_axis_tuser ? '0 : gx_q;
  assign gy            = s_axis_tuser ? '0 : gy_q;
  // The last column/row flags are registers computed a beat ahead: xl_q == (gx_q == width - 1)
  // and yl_q == (gy_q == height - 1) on every clock (reset included), from the counters' next
  // values: a new line starts at column 0 (last when width == 1), a column advances to gx + 1
  // (last when gx == width - 2, held in a register, modulo 2^XW like width - 1); the row
  // likewise. At the start of frame (x = y = 0) the tests read cfg directly (width == 1,
  // width == 2, ...). Same values as comparing the counters with cfg - 1, for every cfg (0
  // included), without a compare or subtractor on the tuser -> ready -> counter paths.
  assign sof_last_x    = (cfg_width == XW'(1));
  assign sof_last_y    = (cfg_height == YW'(1));
  assign sof_w2        = (cfg_width == XW'(2));
  assign sof_h2        = (cfg_height == YW'(2));
  assign w1            = s_axis_tuser ? sof_last_x : w1_q;
  assign h1            = s_axis_tuser ? sof_last_y : h1_q;
  assign lb_tlast      = s_axis_tuser ? sof_last_x : xl_q;
  assign frame_end     = lb_tlast && (s_axis_tuser ? sof_last_y : yl_q);
  assign xl_n          = lb_tlast ? w1 : (s_axis_tuser ? sof_w2 : (gx_q == gwm2_q));
  assign yl_n          = lb_tlast ? (s_axis_tuser ? sof_h2 : (gy_q == ghm2_q))
                                  : (s_axis_tuser ? sof_last_y : yl_q);

  always_ff @(posedge clk) begin
    if (rst) begin
      in_frame_q <= 1'b0;
      gx_q       <= '0;
      gy_q       <= '0;
      gwm2_q     <= '1;                    // as a width of 1: width - 2 = -1 modulo 2^XW
      ghm2_q     <= '1;
      xl_q       <= 1'b1;
      yl_q       <= 1'b1;
      w1_q       <= 1'b1;
      h1_q       <= 1'b1;
      err_q      <= 1'b0;
    end else begin
      if (err_clear) err_q <= 1'b0;
      if (acc && pass) begin
        if (s_axis_tuser) begin
          gwm2_q <= cfg_width - XW'(2);
          ghm2_q <= cfg_height - YW'(2);
          w1_q   <= sof_last_x;
          h1_q   <= sof_last_y;
        end
        if (s_axis_tlast != lb_tlast) err_q <= 1'b1;
        if (s_axis_tuser && in_frame_q) err_q <= 1'b1;   // frame cut short
        if (frame_end) begin
          in_frame_q <= 1'b0;
          gx_q       <= '0;
          gy_q       <= '0;
          xl_q       <= w1;
          yl_q       <= h1;
        end else begin
          in_frame_q <= 1'b1;
          gx_q       <= lb_tlast ? '0 : gx + 1'b1;
          gy_q       <= lb_tlast ? gy + 1'b1 : gy;
          xl_q       <= xl_n;
          yl_q       <= yl_n;
        end
      end else if (acc) begin
        err_q <= 1'b1;                                    // beat outside any frame: dropped
      end
    end
  end

  // ---------------------------------------------------------------- settings FIFO
  // fifo_full is a register: (wp - rp) == FifoD after this clock's push and pop, chosen
  // among three compares of the registered pointers, so the handshake (push = sof_acc,
  // pop) only drives the last LUT. The slot at wp is free unless the FIFO is full, so it is
  // written whenever a start of frame is offered (not only when it is taken): the value
  // left there is the one of the beat taken, and the memory's enable does not wait for
  // s_axis_tready. Same contents in every occupied slot, clock for clock.
  logic [FcfgW-1:0]  fifo_mem [FifoD];
  logic [FifoAW:0]   fifo_wp_q, fifo_rp_q, fifo_cnt;
  logic              fifo_pop, fifo_full_q;
  logic [FcfgW-1:0]  fifo_head;

  assign fifo_cnt  = fifo_wp_q - fifo_rp_q;
  assign fifo_full = fifo_full_q;
  assign fifo_head = fifo_mem[fifo_rp_q[FifoAW-1:0]];

  always_ff @(posedge clk) begin
    if (s_axis_tvalid && s_axis_tuser && !fifo_full_q) begin
      fifo_mem[fifo_wp_q[FifoAW-1:0]] <= {cfg_width, cfg_height, s_cfg};
    end
  end
  always_ff @(posedge clk) begin
    if (rst) begin
      fifo_wp_q   <= '0;
      fifo_rp_q   <= '0;
      fifo_full_q <= 1'b0;
    end else begin
      if (sof_acc) fifo_wp_q <= fifo_wp_q + 1'b1;
      if (fifo_pop) fifo_rp_q <= fifo_rp_q + 1'b1;
      if (sof_acc && !fifo_pop)      fifo_full_q <= (fifo_cnt == (FifoAW + 1)'(FifoD - 1));
      else if (fifo_pop && !sof_acc) fifo_full_q <= (fifo_cnt == (FifoAW + 1)'(FifoD + 1));
      else                           fifo_full_q <= (fifo_cnt == (FifoAW + 1)'(FifoD));
    end
  end

  // ---------------------------------------------------------------- line buffer
  logic [ColW-1:0]   col;
  logic              col_valid, col_ready, col_user, col_last;
  logic [SIZE-1:0]   col_rows_valid;
  logic              lb_err;

  tarmac_line_buffer #(
    .DATA_W (DATA_W),
    .MAX_W  (MAX_W),
    .LINES  (SIZE)
  ) u_lines (
    .clk           (clk),
    .rst           (rst),
    .s_axis_tdata  (s_axis_tdata),
    .s_axis_tvalid (s_axis_tvalid && pass && !(s_axis_tuser && fifo_full)),
    .s_axis_tready (lb_tready),
    .s_axis_tuser  (s_axis_tuser),
    .s_axis_tlast  (lb_tlast),
    .m_axis_tdata  (col),
    .m_axis_tvalid (col_valid),
    .m_axis_tready (col_ready),
    .m_axis_tuser  (col_user),
    .m_axis_tlast  (col_last),
    .m_rows_valid  (col_rows_valid),
    .err_clear     (err_clear),
    .err_long_line (lb_err)         // cannot happen: the gate's lines are at most MAX_W
  );

  // ---------------------------------------------------------------- window register
  localparam int RW = $clog2(SIZE);   // a row or column index
`ifndef TARMAC_FAST_WINDOW
  logic [DATA_W-1:0] win_q [SIZE][SIZE];   // [row][column]
`else
  // Fast-path simulation only (tarmac.sart.host sets this define; synthesis and every other
  // simulation build the unpacked register above). The same registers packed, win_q[r][c] at
  // bits DATA_W*(r*SIZE + c), which is m_axis_tdata's layout: each row shifts as one
  // part-select ({new pixel, columns SIZE-1 ... 1}), so win_q[r][c] takes win_q[r][c+1] and
  // win_q[r][SIZE-1] the line buffer's slice on every take, as in the loop below, and
  // m_axis_tdata is win_q itself. Verilator built the loop as one delayed assignment per
  // element (a value, a flag and a test for each of SIZE*SIZE registers every clock: 625
  // for the BRIEF patch); the part-selects are a few word moves per row.
  logic [SIZE-1:0][SIZE-1:0][DATA_W-1:0] win_q;   // [row][column]
  // A large window (SIZE >= 16: BRIEF's 25x25 patch) keeps no shifting register at all but a
  // ring of its SIZE columns, each as the line buffer gave it (slice i = window row SIZE-1-i):
  // a take writes one column, ring_q[wp_q], and moves wp_q on, so ring_q[(wp_q + c) mod SIZE]
  // is window column c. The shifted packed register still moved every one of its 5625 bits
  // a clock (Verilator copied the whole vector into a shadow and back, 352 words, then
  // shifted each row); the ring moves one column. Its reader, BRIEF's fast variant, takes
  // pixels through pix() in the few clocks it compares, and m_axis_tdata is gathered from
  // the ring (the same values as the register's, read by no core in the fast build, so the
  // generated model drops it). wp_q is reset so every index is in range; the columns, like the
  // register, are not: until a line has written them they hold older pixels, which no core
  // reads (m_full).
  localparam bit Ring = (SIZE >= 16);
  logic [ColW-1:0] ring_q [SIZE];
  logic [RW-1:0]   wp_q;
`endif

  // Window pixel (row r, column c), for a core that reads single pixels hierarchically
  // (BRIEF's fast variant: u_patch.pix(r, c)); the same element as m_axis_tdata's slice.
  // Simulation only: no synthesized core calls it (and Yosys parses no such function).
`ifndef SYNTHESIS
  function automatic logic [DATA_W-1:0] pix(logic [RW-1:0] r, logic [RW-1:0] c);
`ifndef TARMAC_FAST_WINDOW
    return win_q[r][c];
`else
    if (Ring) begin
      logic [RW:0] k;
      k = (RW + 1)'(wp_q) + (RW + 1)'(c);
      if (k >= (RW + 1)'(SIZE)) k = k - (RW + 1)'(SIZE);
      return ring_q[k[RW-1:0]][DATA_W*(SIZE-1-int'(r)) +: DATA_W];
    end else begin
      return win_q[r][c];
    end
`endif
  endfunction
`endif
  logic              valid_q, user_q, last_q, full_q, eof_q;
  logic [XW-1:0]     x_q, nx_q, w_q;
  logic [YW-1:0]     y_q, ny_q, h_q, hm1_q;
  logic [CFG_W-1:0]  cfg_q;
  logic              take;
  logic [XW-1:0]     cx, cw;
  logic [YW-1:0]     cy, ch;

  assign col_ready = !valid_q || m_axis_tready;
  assign take      = col_valid && col_ready;
  assign fifo_pop  = take && col_user;
  assign cx        = col_user ? '0 : nx_q;
  assign cy        = col_user ? '0 : ny_q;
  assign cw        = col_user ? fifo_head[FcfgW-1 -: XW] : w_q;
  assign ch        = col_user ? fifo_head[CFG_W +: YW] : h_q;

  always_ff @(posedge clk) begin
    if (rst) begin
      valid_q <= 1'b0;
      nx_q    <= '0;
      ny_q    <= '0;
    end else begin
      if (take) begin
        valid_q <= 1'b1;
        nx_q    <= col_last ? '0 : cx + 1'b1;
        ny_q    <= col_last ? cy + 1'b1 : cy;
      end else if (m_axis_tready) begin
        valid_q <= 1'b0;
      end
    end
  end

  always_ff @(posedge clk) begin
    if (take) begin
`ifndef TARMAC_FAST_WINDOW
      for (int r = 0; r < SIZE; r++) begin
        for (int c = 0; c < SIZE - 1; c++) begin
          win_q[r][c] <= win_q[r][c+1];
        end
        // line buffer slice i is row y - i: the bottom window row is slice 0
        win_q[r][SIZE-1] <= col[DATA_W*(SIZE-1-r) +: DATA_W];
      end
`else
      if (Ring) begin
        ring_q[wp_q] <= col;
      end else begin
        for (int r = 0; r < SIZE; r++) begin
          win_q[r] <= {col[DATA_W*(SIZE-1-r) +: DATA_W], win_q[r][SIZE-1:1]};
        end
      end
`endif
      user_q <= col_user;
      last_q <= col_last;
      x_q    <= cx;
      y_q    <= cy;
      w_q    <= cw;
      h_q    <= ch;
      hm1_q  <= ch - 1'b1;
      full_q <= (cx >= XW'(SIZE - 1)) && (cy >= YW'(SIZE - 1));
      // cy == ch - 1: at a start of frame cy = 0, so the head's height == 1; else hm1_q
      eof_q  <= col_last && (col_user ? (fifo_head[CFG_W +: YW] == YW'(1)) : (ny_q == hm1_q));
      if (col_user) cfg_q <= fifo_head[CFG_W-1:0];
    end
  end

`ifndef TARMAC_FAST_WINDOW
  always_comb begin
    for (int r = 0; r < SIZE; r++) begin
      for (int c = 0; c < SIZE; c++) begin
        m_axis_tdata[DATA_W*(r*SIZE + c) +: DATA_W] = win_q[r][c];
      end
    end
  end
`else
  always_ff @(posedge clk) begin
    if (rst) wp_q <= '0;
    else if (Ring && take) wp_q <= (wp_q == RW'(SIZE - 1)) ? '0 : wp_q + 1'b1;
  end
  if (Ring) begin : gen_ring_out
    always_comb begin
      for (int r = 0; r < SIZE; r++) begin
        for (int c = 0; c < SIZE; c++) begin
          m_axis_tdata[DATA_W*(r*SIZE + c) +: DATA_W] = pix(RW'(r), RW'(c));
        end
      end
    end
  end else begin : gen_reg_out
    assign m_axis_tdata = win_q;
  end
`endif

  assign m_axis_tvalid = valid_q;
  assign m_axis_tuser  = user_q;
  assign m_axis_tlast  = last_q;
  assign m_x           = x_q;
  assign m_y           = y_q;
  assign m_full        = full_q;
  assign m_eof         = eof_q;
  assign m_width       = w_q;
  assign m_height      = h_q;
  assign m_cfg         = cfg_q;
  assign err_frame     = err_q || lb_err;

  // The unit holds at most six frames' beats, so the settings FIFO never fills.
`ifndef SYNTHESIS
  always_ff @(posedge clk) begin
    if (!rst && sof_acc && fifo_pop == 1'b0 && fifo_full) begin
      $error("tarmac_window: settings FIFO full");
    end
  end
`endif

  logic unused;
  assign unused = ^{col_rows_valid};

endmodule

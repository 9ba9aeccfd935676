// SPDX-License-Identifier: Apache-2.0
// tarmac_remap line buffer: N_LINES lines in four block-RAM banks, four reads per clock.
//
// Bank k = {row parity, column parity}: the four neighbours A, B, C, D of a source point
// always sit in four different banks and are read in the same clock. Each bank holds
// N_LINES/2 slot pairs x MAX_W/2 columns, built of sub-RAMs of SUB_DEPTH words spread over
// the die, with the block RAMs' own output registers and a pipelined multiplexer tree.
//
// Write side: stage A (from the writer) -> B: address (a constant multiply) -> C: one
// registered write enable per sub-RAM (placed next to it), address and data.
// Read side: q1 (slot of row y0, column x0) -> q2: row bases and bank columns -> q3: bank
// addresses -> q4 read latches -> q5 output registers -> q6 one of four sub-RAMs -> q7 one
// word per bank, `q7_d[k]` from bank k. Every read stage loads on `adv`.
module tarmac_remap_banks #(
  parameter int DATA_W  = 8,
  parameter int MAX_W   = 1024,
  parameter int N_LINES = 256
) (
  input  logic                       clk,
  input  logic                       rst,
  input  logic                       adv,

  input  logic [3:0]                 wa_en,     // write stage A (tarmac_remap_writer)
  input  logic [$clog2(N_LINES)-2:0] wa_pair,
  input  logic [$clog2(MAX_W/2)-1:0] wa_col,
  input  logic [DATA_W-1:0]          wa_data,

  input  logic [$clog2(N_LINES)-1:0] q1_slot,   // buffer slot of row y0
  input  logic [10:0]                q1_x0,
  input  logic                       q1_fill,   // filled pixel: read column 0 (discarded)

  output logic [3:0][DATA_W-1:0]     q7_d       // bank k's word of the pixel now in q7
);

  localparam int LW        = $clog2(N_LINES);
  localparam int NP        = N_LINES / 2;
  localparam int PW        = LW - 1;
  localparam int HALF_W    = MAX_W / 2;
  localparam int CW        = $clog2(HALF_W);
  localparam int DEPTH     = NP * HALF_W;
  localparam int AW        = $clog2(DEPTH);
  // Banks are built of sub-RAMs of SUB_DEPTH words (2048: one DP16KD / RAMB18 at 9 bits).
  localparam int SUB_AW    = (AW < 11) ? AW : 11;
  localparam int SUB_DEPTH = 1 << SUB_AW;
  localparam int NSUB      = (DEPTH + SUB_DEPTH - 1) / SUB_DEPTH;
  localparam int NGRP      = (NSUB + 3) / 4;             // first multiplexer level: 4 to 1
  localparam int SW        = (NSUB > 4) ? $clog2(NSUB) : 2;

  // (pair * HALF_W) as a sum of shifted copies: a constant multiply that synthesis turns into
  // at most popcount(HALF_W) - 1 adders (one for 640 pixels, none for powers of two).
  function automatic logic [AW-1:0] pair_base(input logic [PW-1:0] pair);
    logic [AW-1:0] acc;
    acc = '0;
    for (int i = 0; i < 12; i++) begin
      if (((HALF_W >> i) & 1) != 0) begin
        acc = acc + (AW'(pair) << i);
      end
    end
    pair_base = acc;
  endfunction

  // ---- write stages B and C
  logic [3:0]        wr_en_q;
  logic [AW-1:0]     wr_addr_q;
  logic [DATA_W-1:0] wr_data_q;
  logic [SUB_AW-1:0] wc_addr_q;
  logic [DATA_W-1:0] wc_data_q;

  always_ff @(posedge clk) begin
    if (rst) begin
      wr_en_q <= '0;
    end else begin
      wr_en_q <= wa_en;
    end
  end

  always_ff @(posedge clk) begin
    wr_addr_q <= pair_base(wa_pair) + AW'(wa_col);
    wr_data_q <= wa_data;
    wc_addr_q <= SUB_AW'(wr_addr_q);
    wc_data_q <= wr_data_q;
  end

  // ---- q1 -> q2: bank row bases and columns; q2 -> q3: bank addresses
  // Bank {r, c}: r = slot parity, c = column parity. A sits in bank {slot[0], x0[0]}; the
  // bank of the other parity holds the neighbour row (B) or column (C).
  logic [1:0][AW-1:0] q2_base;       // (slot pair) * HALF_W per row parity
  logic [1:0][CW-1:0] q2_col;
  logic [3:0][AW-1:0] q3_addr;
  logic [PW-1:0]      pair_b;  // slot pair of row y0 + 1
  logic [10:0]        col_c;   // column index of x0 + 1 in its bank (1024 for x0 = 2047)

  assign pair_b = PW'((q1_slot + LW'(1)) >> 1);
  assign col_c  = 11'((12'(q1_x0) + 12'd1) >> 1);

  always_ff @(posedge clk) begin
    if (adv) begin
      // Even-slot bank: row y0 if its slot is even, else row y0 + 1 (wraps modulo N_LINES).
      q2_base[0] <= pair_base(pair_b);
      q2_base[1] <= pair_base(q1_slot[LW-1:1]);
      // Reads of filled pixels, and the absent right neighbour of column MAX_W - 1, use
      // column 0: in range, and weighted 0 or discarded.
      q2_col[0] <= (q1_fill || (col_c >= 11'(HALF_W))) ? '0 : CW'(col_c);
      q2_col[1] <= (q1_fill || ({1'b0, q1_x0[10:1]} >= 11'(HALF_W))) ? '0 : CW'(q1_x0[10:1]);
      for (int k = 0; k < 4; k++) begin
        q3_addr[k] <= q2_base[k / 2] + AW'(q2_col[k % 2]);
      end
    end
  end

  // ---- q3: read the four banks; q4: block-RAM read latches; q5: the block RAMs' own output
  //      registers; q6: one of each four sub-RAMs; q7: one word per bank. A bank is built of
  //      sub-RAMs of SUB_DEPTH words (one ECP5 DP16KD in 9-bit mode, one RAMB18) spread over
  //      the die: the slow read latch (4.3 ns clock to output on ECP5) drives only the
  //      output register inside the same block RAM (0.7 ns), and the multiplexer tree that
  //      gathers the words is pipelined. The latches read every clock (rd_en high); during a
  //      stall they re-read the address of the pixel in q4, whose rows cannot be overwritten
  //      yet (released only after q4), and the output registers hold (out_en = adv).
  logic [3:0][AW-1:0] q4_addr, ram_addr;

  always_ff @(posedge clk) begin
    if (adv) begin
      q4_addr <= q3_addr;
    end
  end

  assign ram_addr = adv ? q3_addr : q4_addr;

`ifdef TARMAC_FAST_FLAT_BANKS
  // Fast-path simulation only (tarmac.sart.host sets this define; synthesis and every other
  // simulation build the sub-RAMs below). Each bank is one RAM of DEPTH words read at the
  // full address, with the same q4 -> q5 -> q6 -> q7 stages: the same q7_d as the sub-RAMs,
  // cycle for cycle. The sub-RAM selected by q5_sel/q6_sel is the one the full address
  // names, its latch read that address, and a colliding write poisons it exactly when the
  // full addresses are equal (wc_en_q of that sub-RAM and the same low address). What it
  // saves: the 32 sub-RAMs per bank of a full-size build are 256 RAM reads, collision checks
  // and write decodes per clock that Verilator evaluates whether or not they are selected.
  for (genvar k = 0; k < 4; k++) begin : gen_bank
    logic              wf_en_q;
    logic [AW-1:0]     wf_addr_q;
    logic [DATA_W-1:0] q5_w, q6_w;

    always_ff @(posedge clk) begin
      if (rst) begin
        wf_en_q <= 1'b0;
      end else begin
        wf_en_q <= wr_en_q[k];
      end
    end
    always_ff @(posedge clk) begin
      wf_addr_q <= wr_addr_q;
    end

    tarmac_sdp_ram_oreg #(
      .DATA_W (DATA_W),
      .DEPTH  (DEPTH),
      .ADDR_W (AW)
    ) u_ram (
      .clk     (clk),
      .wr_en   (wf_en_q),
      .wr_addr (wf_addr_q),
      .wr_data (wc_data_q),
      .rd_en   (1'b1),
      .rd_addr (ram_addr[k]),
      .out_en  (adv),
      .rd_data (q5_w)
    );

    always_ff @(posedge clk) begin
      if (adv) begin
        q6_w    <= q5_w;
        q7_d[k] <= q6_w;
      end
    end
  end
  /* verilator lint_off UNUSEDSIGNAL */
  logic unused_flat;
  assign unused_flat = ^wc_addr_q;
  /* verilator lint_on UNUSEDSIGNAL */
`else
  for (genvar k = 0; k < 4; k++) begin : gen_bank
    logic [NSUB*DATA_W-1:0] q5_sub;     // flat: Yosys cannot size packed arrays declared here
    logic [NGRP*DATA_W-1:0] q6_grp;
    logic [SW-1:0]          q4_sel, q5_sel, q6_sel;
    logic [SW-1:0]          wr_sel;
    logic [SW-1:0]          rd_sel;

    logic [NSUB-1:0]        wc_en_q;

    assign wr_sel = SW'(wr_addr_q >> SUB_AW);

    always_ff @(posedge clk) begin
      if (rst) begin
        wc_en_q <= '0;
      end else begin
        for (int s = 0; s < NSUB; s++) begin
          wc_en_q[s] <= wr_en_q[k] && (NSUB == 1 || wr_sel == SW'(s));
        end
      end
    end
    assign rd_sel = SW'(q3_addr[k] >> SUB_AW);  // of the pixel moving into q4

    // The row being written is never in reach, so a read colliding with a write (whose
    // word the RAM leaves undefined) is never used.
    for (genvar s = 0; s < NSUB; s++) begin : gen_sub
      tarmac_sdp_ram_oreg #(
        .DATA_W (DATA_W),
        .DEPTH  ((s == NSUB - 1) ? DEPTH - s * SUB_DEPTH : SUB_DEPTH),
        .ADDR_W (SUB_AW)
      ) u_ram (
        .clk     (clk),
        .wr_en   (wc_en_q[s]),
        .wr_addr (wc_addr_q),
        .wr_data (wc_data_q),
        .rd_en   (1'b1),
        .rd_addr (SUB_AW'(ram_addr[k])),
        .out_en  (adv),
        .rd_data (q5_sub[s*DATA_W +: DATA_W])
      );
    end

    always_ff @(posedge clk) begin
      if (adv) begin
        q4_sel <= rd_sel;
        q5_sel <= q4_sel;
        q6_sel <= q5_sel >> 2;
        for (int g = 0; g < NGRP; g++) begin
          q6_grp[g*DATA_W +: DATA_W] <= q5_sub[(4*g)*DATA_W +: DATA_W];
          for (int j = 1; j < 4; j++) begin
            if (4 * g + j < NSUB && q5_sel[1:0] == 2'(j)) begin
              q6_grp[g*DATA_W +: DATA_W] <= q5_sub[(4*g+j)*DATA_W +: DATA_W];
            end
          end
        end
        q7_d[k] <= q6_grp[32'(q6_sel)*DATA_W +: DATA_W];
      end
    end
  end

`endif

endmodule

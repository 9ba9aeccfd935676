// SPDX-License-Identifier: Apache-2.0
// Simple dual-port RAM with the block RAM's own output register: two-clock read, one clock.
//
// Read: at a rising edge with rd_en high the word at rd_addr is read from the array into the
// RAM's read latch; at a rising edge with out_en high the output register takes the latch.
// With both enables high, rd_data shows mem[rd_addr] two clocks after the address. The two
// enables are separate so a pipeline can hold the output register (out_en = advance) while
// the latch re-reads (rd_en = 1), or stall both.
//
// Why: a block RAM read without its output register is slow (ECP5 DP16KD: 4.26 ns clock to
// output with REGMODE NOREG, 0.72 ns with OUTREG), and Yosys never maps a fabric register
// after the RAM into that output register. So the vendor branches below instantiate the
// primitive with the register enabled; elsewhere the register is an ordinary flip-flop and
// the behaviour is the same.
//
//   define TARMAC_TARGET_ECP5: DP16KD, REGMODE_B = OUTREG (x9 for DEPTH <= 2048, x18 <= 1024)
//   define TARMAC_TARGET_XC6V: RAMB18E1, DOB_REG = 1     (same widths)
//   neither, or DEPTH > 2048:   inferred array + a fabric output register
// `tarmac synth` sets the define of its target. The pin mapping of both primitives follows
// Yosys's own block-RAM mapping (tests/test_sdp_ram_oreg_synth.py compares the two netlists).
//
// A read that collides with a write to the same address returns an undefined word (the array
// carries Yosys's no_rw_check). Callers must never use it; simulation returns the inverse of
// the word being written, so a caller that does fails its bit-exact tests.
// No reset, no initial value: callers track validity.
module tarmac_sdp_ram_oreg #(
  parameter int DATA_W = 8,               // word width in bits
  parameter int DEPTH  = 2048,            // number of words (need not be a power of two)
  parameter int ADDR_W = $clog2(DEPTH)    // address width; derived, override only to widen
) (
  input  logic              clk,
  input  logic              wr_en,
  /* verilator lint_off UNUSEDSIGNAL */  // high address bits are unused when ADDR_W is widened
  input  logic [ADDR_W-1:0] wr_addr,
  input  logic [DATA_W-1:0] wr_data,
  input  logic              rd_en,
  input  logic [ADDR_W-1:0] rd_addr,
  /* verilator lint_on UNUSEDSIGNAL */
  input  logic              out_en,
  output logic [DATA_W-1:0] rd_data
);

  if (DATA_W < 1) begin : gen_bad_width
    $fatal(1, "tarmac_sdp_ram_oreg: DATA_W must be >= 1 (got %0d)", DATA_W);
  end
  if (DEPTH < 2) begin : gen_bad_depth
    $fatal(1, "tarmac_sdp_ram_oreg: DEPTH must be >= 2 (got %0d)", DEPTH);
  end
  if ((64'd1 << ADDR_W) < 64'(DEPTH)) begin : gen_bad_addr
    $fatal(1, "tarmac_sdp_ram_oreg: ADDR_W=%0d cannot address DEPTH=%0d words", ADDR_W, DEPTH);
  end

  localparam int IdxW = $clog2(DEPTH);                    // bits that select a word
  localparam int TW   = (DEPTH <= 1024) ? 18 : 9;         // primitive data width per tile
  localparam int TAW  = (TW == 18) ? 10 : 11;             // primitive word-address bits
  localparam int NT   = (DATA_W + TW - 1) / TW;           // tiles side by side

`ifdef TARMAC_TARGET_ECP5
  localparam bit Vendor = (DEPTH <= 2048);
  localparam bit ByteEnInAddr = 1'b1;
`elsif TARMAC_TARGET_XC6V
  localparam bit Vendor = (DEPTH <= 2048);
  localparam bit ByteEnInAddr = 1'b0;
`else
  localparam bit Vendor = 1'b0;
  localparam bit ByteEnInAddr = 1'b0;
`endif

  if (Vendor) begin : gen_prim
    // Tiles of TW bits; the top tile's spare bits are written 0 and never read.
    logic [NT*TW-1:0] wr_word, rd_word;
    logic [TAW-1:0]   wa, ra;
    logic [IdxW-1:0]  wr_idx, rd_idx;

    assign wr_idx  = wr_addr[IdxW-1:0];
    assign rd_idx  = rd_addr[IdxW-1:0];

    assign wr_word = (NT * TW)'(wr_data);
    assign wa      = TAW'(wr_idx);
    assign ra      = TAW'(rd_idx);
    assign rd_data = rd_word[DATA_W-1:0];

    for (genvar t = 0; t < NT; t++) begin : gen_tile
      logic [17:0] di, dout;
      logic [13:0] ad_w, ad_r;

      assign di = 18'(wr_word[t*TW +: TW]);
      assign rd_word[t*TW +: TW] = dout[TW-1:0];
      // The primitives take a bit-granular 14-bit address: a x9 word address sits in [13:3],
      // a x18 one in [13:4]; ECP5 uses [1:0] of a x18 port as byte enables (both = wr_en).
      assign ad_w = (TW == 18) ? {wa, 2'b00, {2{wr_en & ByteEnInAddr}}} : {wa, 3'b000};
      assign ad_r = (TW == 18) ? {ra, 4'b0000} : {ra, 3'b000};

`ifdef TARMAC_TARGET_ECP5
      DP16KD #(
        .DATA_WIDTH_A (TW),
        .DATA_WIDTH_B (TW),
        .REGMODE_A    ("NOREG"),
        .REGMODE_B    ("OUTREG"),
        .RESETMODE    ("SYNC"),
        .ASYNC_RESET_RELEASE ("SYNC"),
        .CSDECODE_A   ("0b000"),
        .CSDECODE_B   ("0b000"),
        .WRITEMODE_A  ("READBEFOREWRITE"),
        .WRITEMODE_B  ("READBEFOREWRITE"),
        .GSR          ("AUTO")
      ) u_ebr (
        .CLKA (clk), .CEA (1'b1), .OCEA (1'b1), .WEA (wr_en), .RSTA (1'b0),
        .CSA0 (1'b0), .CSA1 (1'b0), .CSA2 (1'b0),
        .ADA0 (ad_w[0]), .ADA1 (ad_w[1]), .ADA2 (ad_w[2]), .ADA3 (ad_w[3]), .ADA4 (ad_w[4]),
        .ADA5 (ad_w[5]), .ADA6 (ad_w[6]), .ADA7 (ad_w[7]), .ADA8 (ad_w[8]), .ADA9 (ad_w[9]),
        .ADA10 (ad_w[10]), .ADA11 (ad_w[11]), .ADA12 (ad_w[12]), .ADA13 (ad_w[13]),
        .DIA0 (di[0]), .DIA1 (di[1]), .DIA2 (di[2]), .DIA3 (di[3]), .DIA4 (di[4]),
        .DIA5 (di[5]), .DIA6 (di[6]), .DIA7 (di[7]), .DIA8 (di[8]), .DIA9 (di[9]),
        .DIA10 (di[10]), .DIA11 (di[11]), .DIA12 (di[12]), .DIA13 (di[13]), .DIA14 (di[14]),
        .DIA15 (di[15]), .DIA16 (di[16]), .DIA17 (di[17]),
        .DOA0 (), .DOA1 (), .DOA2 (), .DOA3 (), .DOA4 (), .DOA5 (), .DOA6 (), .DOA7 (),
        .DOA8 (), .DOA9 (), .DOA10 (), .DOA11 (), .DOA12 (), .DOA13 (), .DOA14 (), .DOA15 (),
        .DOA16 (), .DOA17 (),
        .CLKB (clk), .CEB (rd_en), .OCEB (out_en), .WEB (1'b0), .RSTB (1'b0),
        .CSB0 (1'b0), .CSB1 (1'b0), .CSB2 (1'b0),
        .ADB0 (ad_r[0]), .ADB1 (ad_r[1]), .ADB2 (ad_r[2]), .ADB3 (ad_r[3]), .ADB4 (ad_r[4]),
        .ADB5 (ad_r[5]), .ADB6 (ad_r[6]), .ADB7 (ad_r[7]), .ADB8 (ad_r[8]), .ADB9 (ad_r[9]),
        .ADB10 (ad_r[10]), .ADB11 (ad_r[11]), .ADB12 (ad_r[12]), .ADB13 (ad_r[13]),
        .DIB0 (1'b0), .DIB1 (1'b0), .DIB2 (1'b0), .DIB3 (1'b0), .DIB4 (1'b0), .DIB5 (1'b0),
        .DIB6 (1'b0), .DIB7 (1'b0), .DIB8 (1'b0), .DIB9 (1'b0), .DIB10 (1'b0), .DIB11 (1'b0),
        .DIB12 (1'b0), .DIB13 (1'b0), .DIB14 (1'b0), .DIB15 (1'b0), .DIB16 (1'b0), .DIB17 (1'b0),
        .DOB0 (dout[0]), .DOB1 (dout[1]), .DOB2 (dout[2]), .DOB3 (dout[3]), .DOB4 (dout[4]),
        .DOB5 (dout[5]), .DOB6 (dout[6]), .DOB7 (dout[7]), .DOB8 (dout[8]), .DOB9 (dout[9]),
        .DOB10 (dout[10]), .DOB11 (dout[11]), .DOB12 (dout[12]), .DOB13 (dout[13]),
        .DOB14 (dout[14]), .DOB15 (dout[15]), .DOB16 (dout[16]), .DOB17 (dout[17])
      );
`elsif TARMAC_TARGET_XC6V
      // Port A writes, port B reads. A word is bytes with their parity bit interleaved:
      // {DIP[1], DI[15:8], DIP[0], DI[7:0]} (x9 uses the low half).
      logic [15:0] dob;
      logic [1:0]  dopb;

      assign dout = {dopb[1], dob[15:8], dopb[0], dob[7:0]};
      RAMB18E1 #(
        .RAM_MODE      ("TDP"),
        .READ_WIDTH_A  (0),
        .WRITE_WIDTH_A (TW),
        .READ_WIDTH_B  (TW),
        .WRITE_WIDTH_B (0),
        .DOA_REG       (0),
        .DOB_REG       (1),
        .WRITE_MODE_A  ("READ_FIRST"),
        .WRITE_MODE_B  ("READ_FIRST")
      ) u_bram (
        .CLKARDCLK (clk), .ENARDEN (1'b1), .REGCEAREGCE (1'b0), .RSTRAMARSTRAM (1'b0),
        .RSTREGARSTREG (1'b0), .WEA ({2{wr_en}}), .ADDRARDADDR (ad_w),
        .DIADI ({di[16:9], di[7:0]}), .DIPADIP ({di[17], di[8]}),
        .DOADO (), .DOPADOP (),
        .CLKBWRCLK (clk), .ENBWREN (rd_en), .REGCEB (out_en), .RSTRAMB (1'b0),
        .RSTREGB (1'b0), .WEBWE (4'b0000), .ADDRBWRADDR (ad_r),
        .DIBDI (16'h0000), .DIPBDIP (2'b00),
        .DOBDO (dob), .DOPBDOP (dopb)
      );
`endif
    end
  end else begin : gen_infer
    // The read latch is tarmac_sdp_ram's registered read (collision rule waived, and
    // poisoned in simulation there); the output register is an ordinary flip-flop.
    logic [DATA_W-1:0] lat;

    tarmac_sdp_ram #(
      .DATA_W   (DATA_W),
      .DEPTH    (DEPTH),
      .ADDR_W   (ADDR_W),
      .RW_CHECK (1'b0)
    ) u_array (
      .clk     (clk),
      .wr_en   (wr_en),
      .wr_addr (wr_addr),
      .wr_data (wr_data),
      .rd_en   (rd_en),
      .rd_addr (rd_addr),
      .rd_data (lat)
    );

    always_ff @(posedge clk) begin
      if (out_en) begin
        rd_data <= lat;
      end
    end
  end

endmodule

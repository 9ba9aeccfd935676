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
// No reset. No initial value unless HAS_INIT = 1 (then callers track validity).
//
// Initial contents (HAS_INIT = 1, INIT; a table when the caller ties the write port off, as
// the texture core does): word i is INIT[DATA_W*i +: DATA_W]. On ECP5 the tiles are then x18
// for DEPTH <= 1024 and x4 up to 4096 (not x9), and the INITVALs are written in the layout of
// Yosys's own DP16KD mapping (share/lattice/brams_map_16kd.v): 1024 rows of 18 bits, row r in
// INITVAL_(r / 16) bits 20 (r % 16) ... + 17; a x18 word w is row w; a x4 word w sits in row
// w / 4, nibble j = w % 4 at bits 9 (j / 2) + 4 (j % 2) ... + 3 (two nibbles to each 9-bit
// byte). tests/test_texture_rom_synth.py checks both widths against Yosys's mapping. On xc6v
// (and in simulation) the array is inferred with INIT as its initial value, plus the fabric
// output register. HAS_INIT = 0 (every other caller): nothing changes.
module tarmac_sdp_ram_oreg #(
  parameter int DATA_W = 8,               // word width in bits
  parameter int DEPTH  = 2048,            // number of words (need not be a power of two)
  parameter int ADDR_W = $clog2(DEPTH),   // address width; derived, override only to widen
  parameter bit HAS_INIT = 1'b0,          // 1: the array starts as INIT (see the header)
  // the whole table in one parameter: its '0 default is a fill wider than Verilator's
  // replication limit (8192 bits), which it flags as suspect
  /* verilator lint_off WIDTHCONCAT */
  parameter logic [DATA_W*DEPTH-1:0] INIT = '0   // word i in bits DATA_W*i +: DATA_W
  /* verilator lint_on WIDTHCONCAT */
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
  // primitive data width per tile (x4 instead of x9 with contents: the tested ROM layout)
  localparam int TW   = (DEPTH <= 1024) ? 18 : HAS_INIT ? 4 : 9;
  localparam int TAW  = (TW == 18) ? 10 : (TW == 9) ? 11 : 12;   // primitive word-address bits
  localparam int NT   = (DATA_W + TW - 1) / TW;           // tiles side by side
  localparam int WPR  = 18 / TW;                          // words in an 18-bit INITVAL row

`ifdef TARMAC_TARGET_ECP5
  localparam bit Vendor = (DEPTH <= (HAS_INIT ? 4096 : 2048));
  localparam bit ByteEnInAddr = 1'b1;
`elsif TARMAC_TARGET_XC6V
  localparam bit Vendor = (DEPTH <= 2048) && !HAS_INIT;
  localparam bit ByteEnInAddr = 1'b0;
`else
  localparam bit Vendor = 1'b0;
  localparam bit ByteEnInAddr = 1'b0;
`endif

  // INITVAL_k of tile t: rows 16 k ... 16 k + 15, bits TW t ... TW t + TW - 1 of each word
  // (one part-select per word, not per bit: Yosys evaluates these 64 x NT calls itself;
  // HAS_INIT = 0 skips the loop body)
  /* verilator lint_off WIDTHCONCAT */
  localparam logic [DATA_W*DEPTH+TW-1:0] InitP = {TW'(0), INIT};   // the top tile's spare bits 0
  /* verilator lint_on WIDTHCONCAT */
  function automatic logic [319:0] initval(input int t, input int k);
    logic [319:0] v;
    logic [TW-1:0] m;
    int w, nb;
    v  = '0;
    nb = DATA_W - TW * t;                                    // bits of tile t that exist
    m  = (nb >= TW) ? '1 : TW'((1 << nb) - 1);
    for (int i = 0; i < 16; i++) begin
      for (int j = 0; j < WPR; j++) begin
        w = WPR * (16 * k + i) + j;
        if (HAS_INIT && w < DEPTH) begin   // HAS_INIT = 0: all zero (the DP16KD default)
          v[20 * i + ((TW == 18) ? 0 : 9 * (j / 2) + 4 * (j % 2)) +: TW] =
            InitP[DATA_W * w + TW * t +: TW] & m;
        end
      end
    end
    initval = v;
  endfunction

  if (HAS_INIT && TW == 9) begin : gen_bad_init
    $fatal(1, "tarmac_sdp_ram_oreg: no x9 INIT layout");   // unreachable: TW is 4 then
  end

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
      // (x4: [13:2])
      if (TW == 18) begin : gen_a18
        assign ad_w = {wa, 2'b00, {2{wr_en & ByteEnInAddr}}};
        assign ad_r = {ra, 4'b0000};
      end else if (TW == 9) begin : gen_a9
        assign ad_w = {wa, 3'b000};
        assign ad_r = {ra, 3'b000};
      end else begin : gen_a4
        assign ad_w = {wa, 2'b00};
        assign ad_r = {ra, 2'b00};
      end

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
        .GSR          ("AUTO"),
        .INITVAL_00 (initval(t, 8'h00)), .INITVAL_01 (initval(t, 8'h01)), .INITVAL_02 (initval(t, 8'h02)),
        .INITVAL_03 (initval(t, 8'h03)), .INITVAL_04 (initval(t, 8'h04)), .INITVAL_05 (initval(t, 8'h05)),
        .INITVAL_06 (initval(t, 8'h06)), .INITVAL_07 (initval(t, 8'h07)), .INITVAL_08 (initval(t, 8'h08)),
        .INITVAL_09 (initval(t, 8'h09)), .INITVAL_0A (initval(t, 8'h0a)), .INITVAL_0B (initval(t, 8'h0b)),
        .INITVAL_0C (initval(t, 8'h0c)), .INITVAL_0D (initval(t, 8'h0d)), .INITVAL_0E (initval(t, 8'h0e)),
        .INITVAL_0F (initval(t, 8'h0f)), .INITVAL_10 (initval(t, 8'h10)), .INITVAL_11 (initval(t, 8'h11)),
        .INITVAL_12 (initval(t, 8'h12)), .INITVAL_13 (initval(t, 8'h13)), .INITVAL_14 (initval(t, 8'h14)),
        .INITVAL_15 (initval(t, 8'h15)), .INITVAL_16 (initval(t, 8'h16)), .INITVAL_17 (initval(t, 8'h17)),
        .INITVAL_18 (initval(t, 8'h18)), .INITVAL_19 (initval(t, 8'h19)), .INITVAL_1A (initval(t, 8'h1a)),
        .INITVAL_1B (initval(t, 8'h1b)), .INITVAL_1C (initval(t, 8'h1c)), .INITVAL_1D (initval(t, 8'h1d)),
        .INITVAL_1E (initval(t, 8'h1e)), .INITVAL_1F (initval(t, 8'h1f)), .INITVAL_20 (initval(t, 8'h20)),
        .INITVAL_21 (initval(t, 8'h21)), .INITVAL_22 (initval(t, 8'h22)), .INITVAL_23 (initval(t, 8'h23)),
        .INITVAL_24 (initval(t, 8'h24)), .INITVAL_25 (initval(t, 8'h25)), .INITVAL_26 (initval(t, 8'h26)),
        .INITVAL_27 (initval(t, 8'h27)), .INITVAL_28 (initval(t, 8'h28)), .INITVAL_29 (initval(t, 8'h29)),
        .INITVAL_2A (initval(t, 8'h2a)), .INITVAL_2B (initval(t, 8'h2b)), .INITVAL_2C (initval(t, 8'h2c)),
        .INITVAL_2D (initval(t, 8'h2d)), .INITVAL_2E (initval(t, 8'h2e)), .INITVAL_2F (initval(t, 8'h2f)),
        .INITVAL_30 (initval(t, 8'h30)), .INITVAL_31 (initval(t, 8'h31)), .INITVAL_32 (initval(t, 8'h32)),
        .INITVAL_33 (initval(t, 8'h33)), .INITVAL_34 (initval(t, 8'h34)), .INITVAL_35 (initval(t, 8'h35)),
        .INITVAL_36 (initval(t, 8'h36)), .INITVAL_37 (initval(t, 8'h37)), .INITVAL_38 (initval(t, 8'h38)),
        .INITVAL_39 (initval(t, 8'h39)), .INITVAL_3A (initval(t, 8'h3a)), .INITVAL_3B (initval(t, 8'h3b)),
        .INITVAL_3C (initval(t, 8'h3c)), .INITVAL_3D (initval(t, 8'h3d)), .INITVAL_3E (initval(t, 8'h3e)),
        .INITVAL_3F (initval(t, 8'h3f))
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
    // poisoned in simulation there; its initial value INIT with HAS_INIT); the output
    // register is an ordinary flip-flop.
    logic [DATA_W-1:0] lat;

    tarmac_sdp_ram #(
      .DATA_W   (DATA_W),
      .DEPTH    (DEPTH),
      .ADDR_W   (ADDR_W),
      .RW_CHECK (1'b0),
      .HAS_INIT (HAS_INIT),
      .INIT     (INIT)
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

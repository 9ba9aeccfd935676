// SPDX-License-Identifier: Apache-2.0
// Read-only table with the block RAM's own output register (two-clock read).
//
// At a rising edge with rd_en high the word at addr enters the read latch; at a rising edge with
// out_en high the output register takes the latch. With both high every clock, rd_data shows
// INIT's word addr two clocks after the address (the texture core's f1 / f1b stages).
//
// Why not an inferred array: Yosys maps the array's registered read into a DP16KD but never the
// fabric register after it into the RAM's output register, so the 4.1 ns clock-to-output of a
// DP16KD without that register (REGMODE NOREG) plus the wire to the fabric was the texture
// core's ECP5 critical path (seed 3 at aabddd6: 6.76 ns). With TARMAC_TARGET_ECP5 the primitive
// is instantiated with REGMODE_B = OUTREG, tiles side by side (x18 for DEPTH <= 1024, x4 for
// DEPTH <= 4096); the initial contents are written in the layout Yosys's own DP16KD mapping
// uses (share/lattice/brams_map_16kd.v): 1024 rows of 18 bits, row r in INITVAL_(r / 16) bits
// 20 (r % 16) ... + 17; a x18 word w is row w; a x4 word w is in row w / 4, nibble j = w % 4
// at bits 9 (j / 2) + 4 (j % 2) ... + 3 of the row (two nibbles to each 9-bit byte).
// tests/test_texture_rom_synth.py checks both branches against Yosys's own mapping.
// Elsewhere (simulation, xc6v) the table is an inferred array plus a fabric register.
module tarmac_texture_rom #(
  parameter int DATA_W = 72,
  parameter int DEPTH  = 256,     // <= 4096 for the ECP5 branch (one tile deep)
  // the whole table in one parameter: its '0 default is a fill wider than Verilator's
  // replication limit (8192 bits), which it flags as suspect
  /* verilator lint_off WIDTHCONCAT */
  parameter logic [DATA_W*DEPTH-1:0] INIT = '0,  // word i in bits DATA_W*i +: DATA_W
  /* verilator lint_on WIDTHCONCAT */
  localparam int AW = $clog2(DEPTH)
) (
  input  logic              clk,
  input  logic              rd_en,
  input  logic              out_en,
  input  logic [AW-1:0]     addr,
  output logic [DATA_W-1:0] rd_data
);
  localparam int TW  = (DEPTH <= 1024) ? 18 : 4;   // tile width (x18 or x4)
  localparam int WPR = 18 / TW;                     // words in an 18-bit row: 1 or 4
  localparam int NT  = (DATA_W + TW - 1) / TW;      // tiles side by side
`ifdef TARMAC_TARGET_ECP5
  localparam bit Vendor = (DEPTH <= 4096);
`else
  localparam bit Vendor = 1'b0;
`endif

  // INITVAL_k of tile t: rows 16 k ... 16 k + 15, bits TW t ... TW t + TW - 1 of each word
  function automatic logic [319:0] initval(input int t, input int k);
    logic [319:0] v;
    int w, pos;
    v = '0;
    for (int i = 0; i < 16; i++) begin
      for (int j = 0; j < WPR; j++) begin
        w = WPR * (16 * k + i) + j;
        for (int b = 0; b < TW; b++) begin
          pos = (TW == 18) ? b : 9 * (j / 2) + 4 * (j % 2) + b;
          if (w < DEPTH && TW * t + b < DATA_W) begin
            v[20 * i + pos] = INIT[DATA_W * w + TW * t + b];
          end
        end
      end
    end
    initval = v;
  endfunction

  if (Vendor) begin : gen_prim
    logic [NT*TW-1:0] rd_word;
    logic [13:0]      ad;
    // the word address in [13:4] (x18) or [13:2] (x4)
    assign ad      = (TW == 18) ? {10'(addr), 4'b0000} : {12'(addr), 2'b00};
    assign rd_data = rd_word[DATA_W-1:0];
    for (genvar t = 0; t < NT; t++) begin : gen_tile
      logic [17:0] dout;
      assign rd_word[TW*t +: TW] = dout[TW-1:0];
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
        .WRITEMODE_A  ("NORMAL"),
        .WRITEMODE_B  ("NORMAL"),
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
        .CLKA (1'b0), .CEA (1'b0), .OCEA (1'b0), .WEA (1'b0), .RSTA (1'b0),
        .CSA0 (1'b0), .CSA1 (1'b0), .CSA2 (1'b0),
        .ADA0 (1'b0), .ADA1 (1'b0), .ADA2 (1'b0), .ADA3 (1'b0), .ADA4 (1'b0), .ADA5 (1'b0),
        .ADA6 (1'b0), .ADA7 (1'b0), .ADA8 (1'b0), .ADA9 (1'b0), .ADA10 (1'b0), .ADA11 (1'b0),
        .ADA12 (1'b0), .ADA13 (1'b0),
        .DIA0 (1'b0), .DIA1 (1'b0), .DIA2 (1'b0), .DIA3 (1'b0), .DIA4 (1'b0), .DIA5 (1'b0),
        .DIA6 (1'b0), .DIA7 (1'b0), .DIA8 (1'b0), .DIA9 (1'b0), .DIA10 (1'b0), .DIA11 (1'b0),
        .DIA12 (1'b0), .DIA13 (1'b0), .DIA14 (1'b0), .DIA15 (1'b0), .DIA16 (1'b0), .DIA17 (1'b0),
        .DOA0 (), .DOA1 (), .DOA2 (), .DOA3 (), .DOA4 (), .DOA5 (), .DOA6 (), .DOA7 (),
        .DOA8 (), .DOA9 (), .DOA10 (), .DOA11 (), .DOA12 (), .DOA13 (), .DOA14 (), .DOA15 (),
        .DOA16 (), .DOA17 (),
        .CLKB (clk), .CEB (rd_en), .OCEB (out_en), .WEB (1'b0), .RSTB (1'b0),
        .CSB0 (1'b0), .CSB1 (1'b0), .CSB2 (1'b0),
        .ADB0 (ad[0]), .ADB1 (ad[1]), .ADB2 (ad[2]), .ADB3 (ad[3]), .ADB4 (ad[4]),
        .ADB5 (ad[5]), .ADB6 (ad[6]), .ADB7 (ad[7]), .ADB8 (ad[8]), .ADB9 (ad[9]),
        .ADB10 (ad[10]), .ADB11 (ad[11]), .ADB12 (ad[12]), .ADB13 (ad[13]),
        .DIB0 (1'b0), .DIB1 (1'b0), .DIB2 (1'b0), .DIB3 (1'b0), .DIB4 (1'b0), .DIB5 (1'b0),
        .DIB6 (1'b0), .DIB7 (1'b0), .DIB8 (1'b0), .DIB9 (1'b0), .DIB10 (1'b0), .DIB11 (1'b0),
        .DIB12 (1'b0), .DIB13 (1'b0), .DIB14 (1'b0), .DIB15 (1'b0), .DIB16 (1'b0), .DIB17 (1'b0),
        .DOB0 (dout[0]), .DOB1 (dout[1]), .DOB2 (dout[2]), .DOB3 (dout[3]), .DOB4 (dout[4]),
        .DOB5 (dout[5]), .DOB6 (dout[6]), .DOB7 (dout[7]), .DOB8 (dout[8]), .DOB9 (dout[9]),
        .DOB10 (dout[10]), .DOB11 (dout[11]), .DOB12 (dout[12]), .DOB13 (dout[13]),
        .DOB14 (dout[14]), .DOB15 (dout[15]), .DOB16 (dout[16]), .DOB17 (dout[17])
      );
`endif
    end
  end else begin : gen_infer
    logic [DATA_W-1:0] mem [DEPTH];
    initial begin
      for (int i = 0; i < DEPTH; i++) mem[i] = INIT[DATA_W*i +: DATA_W];
    end
    logic [DATA_W-1:0] lat;
    always_ff @(posedge clk) begin
      if (rd_en) lat <= mem[addr];
    end
    always_ff @(posedge clk) begin
      if (out_en) rd_data <= lat;
    end
  end
endmodule

// SPDX-License-Identifier: Apache-2.0
// Unsigned multiplier with the DSP block's own operand registers (and, OREG = 1, its own
// product register): p = (a * b) mod 2^P_W.
//
// At a rising edge with en high the operand registers take a and b and (OREG = 1) the product
// register takes the product of the operands held before that edge. So with en high on every
// clock p shows a * b two clocks (OREG = 1) or one clock (OREG = 0) after the operands; with
// gaps in en, p is the product of the operands taken at the en edge before the last one
// (OREG = 1), or of those taken at the last en edge (OREG = 0): a pipeline stage pair that
// advances with en. No reset; the registers start undefined.
//
// Why: Yosys's synth_ecp5 maps `*` to a MULT18X18D with every register off and never moves
// a fabric flip-flop before or after it into the block, so a product between two fabric
// registers spends about 3 ns inside the multiplier plus the routing into and out of the
// DSP column. nextpnr-ecp5 times a MULT18X18D with its registers on by its registered timing
// classes (MULT18X18D_REGS_INPUT / _ALL: setup at A/B, clock to output at P), so the
// multiplier's own delay leaves the fabric paths.
//
//   define TARMAC_TARGET_ECP5: one MULT18X18D, REG_INPUTA_CLK = REG_INPUTB_CLK = CLK0,
//                              REG_OUTPUT_CLK = CLK0 (OREG = 1) or NONE, CE0 = en, RST0 = 0,
//                              unsigned operands (SIGNEDA = SIGNEDB = 0, SOURCEA/B = 0)
//   otherwise:                 flip-flops + an inferred product (xc6v: Yosys packs them
//                              into the DSP48E1's own registers itself)
// All registers of the MULT18X18D share CE0: nextpnr writes no per-register output enable,
// hence one enable for the operand and product registers. The pin mapping follows Yosys's
// own $__MUL18X18 mapping (share/lattice/dsp_map_18x18.v); tests/test_mult_reg_synth.py
// compares the two netlists (Yosys ships no simulation model of MULT18X18D, only a black box).
module tarmac_mult_reg #(
  parameter int A_W  = 18,          // operand a width, 1 ... 18
  parameter int B_W  = 18,          // operand b width, 1 ... 18
  parameter int P_W  = A_W + B_W,   // product bits kept (the low ones), 1 ... A_W + B_W
  parameter bit OREG = 1'b1         // 1: product register too (latency 2), 0: latency 1
) (
  input  logic           clk,
  input  logic           en,
  input  logic [A_W-1:0] a,
  input  logic [B_W-1:0] b,
  output logic [P_W-1:0] p
);

  if (A_W < 1 || A_W > 18 || B_W < 1 || B_W > 18) begin : gen_bad_width
    $fatal(1, "tarmac_mult_reg: operands must be 1 ... 18 bits (got %0d x %0d)", A_W, B_W);
  end
  if (P_W < 1 || P_W > A_W + B_W) begin : gen_bad_pw
    $fatal(1, "tarmac_mult_reg: P_W must be 1 ... A_W + B_W (got %0d)", P_W);
  end

`ifdef TARMAC_TARGET_ECP5
  logic [17:0] a18, b18;
  logic [35:0] p36;
  assign a18 = 18'(a);
  assign b18 = 18'(b);
  assign p   = p36[P_W-1:0];

  MULT18X18D #(
    .REG_INPUTA_CLK   ("CLK0"),
    .REG_INPUTA_CE    ("CE0"),
    .REG_INPUTA_RST   ("RST0"),
    .REG_INPUTB_CLK   ("CLK0"),
    .REG_INPUTB_CE    ("CE0"),
    .REG_INPUTB_RST   ("RST0"),
    .REG_INPUTC_CLK   ("NONE"),
    .REG_PIPELINE_CLK ("NONE"),
    .REG_OUTPUT_CLK   (OREG ? "CLK0" : "NONE"),
    .REG_OUTPUT_CE    ("CE0"),
    .REG_OUTPUT_RST   ("RST0"),
    .CLK0_DIV         ("ENABLED"),
    .GSR              ("DISABLED"),
    .RESETMODE        ("SYNC"),
    .SOURCEB_MODE     ("B_SHIFT"),
    .MULT_BYPASS      ("DISABLED")
  ) u_mult (
    .A0 (a18[0]), .A1 (a18[1]), .A2 (a18[2]), .A3 (a18[3]), .A4 (a18[4]), .A5 (a18[5]),
    .A6 (a18[6]), .A7 (a18[7]), .A8 (a18[8]), .A9 (a18[9]), .A10 (a18[10]), .A11 (a18[11]),
    .A12 (a18[12]), .A13 (a18[13]), .A14 (a18[14]), .A15 (a18[15]), .A16 (a18[16]),
    .A17 (a18[17]),
    .B0 (b18[0]), .B1 (b18[1]), .B2 (b18[2]), .B3 (b18[3]), .B4 (b18[4]), .B5 (b18[5]),
    .B6 (b18[6]), .B7 (b18[7]), .B8 (b18[8]), .B9 (b18[9]), .B10 (b18[10]), .B11 (b18[11]),
    .B12 (b18[12]), .B13 (b18[13]), .B14 (b18[14]), .B15 (b18[15]), .B16 (b18[16]),
    .B17 (b18[17]),
    .C0 (1'b0), .C1 (1'b0), .C2 (1'b0), .C3 (1'b0), .C4 (1'b0), .C5 (1'b0), .C6 (1'b0),
    .C7 (1'b0), .C8 (1'b0), .C9 (1'b0), .C10 (1'b0), .C11 (1'b0), .C12 (1'b0), .C13 (1'b0),
    .C14 (1'b0), .C15 (1'b0), .C16 (1'b0), .C17 (1'b0),
    .SIGNEDA (1'b0), .SIGNEDB (1'b0), .SOURCEA (1'b0), .SOURCEB (1'b0),
    // Clock, enable and reset 1 ... 3 and the shift inputs SRIA / SRIB left unconnected, as
    // Yosys's own mapping leaves them: with all of them tied to 0 (a6e422e) nextpnr's router
    // found no route for the constant net to one of these pins (not isolated which; the shift
    // inputs come by the DSP chain's own wires), and the design failed to route.
    .CLK0 (clk), .CE0 (en), .RST0 (1'b0),
    .P0 (p36[0]), .P1 (p36[1]), .P2 (p36[2]), .P3 (p36[3]), .P4 (p36[4]), .P5 (p36[5]),
    .P6 (p36[6]), .P7 (p36[7]), .P8 (p36[8]), .P9 (p36[9]), .P10 (p36[10]), .P11 (p36[11]),
    .P12 (p36[12]), .P13 (p36[13]), .P14 (p36[14]), .P15 (p36[15]), .P16 (p36[16]),
    .P17 (p36[17]), .P18 (p36[18]), .P19 (p36[19]), .P20 (p36[20]), .P21 (p36[21]),
    .P22 (p36[22]), .P23 (p36[23]), .P24 (p36[24]), .P25 (p36[25]), .P26 (p36[26]),
    .P27 (p36[27]), .P28 (p36[28]), .P29 (p36[29]), .P30 (p36[30]), .P31 (p36[31]),
    .P32 (p36[32]), .P33 (p36[33]), .P34 (p36[34]), .P35 (p36[35]),
    .SROA0 (), .SROA1 (), .SROA2 (), .SROA3 (), .SROA4 (), .SROA5 (), .SROA6 (), .SROA7 (),
    .SROA8 (), .SROA9 (), .SROA10 (), .SROA11 (), .SROA12 (), .SROA13 (), .SROA14 (),
    .SROA15 (), .SROA16 (), .SROA17 (),
    .SROB0 (), .SROB1 (), .SROB2 (), .SROB3 (), .SROB4 (), .SROB5 (), .SROB6 (), .SROB7 (),
    .SROB8 (), .SROB9 (), .SROB10 (), .SROB11 (), .SROB12 (), .SROB13 (), .SROB14 (),
    .SROB15 (), .SROB16 (), .SROB17 (),
    .ROA0 (), .ROA1 (), .ROA2 (), .ROA3 (), .ROA4 (), .ROA5 (), .ROA6 (), .ROA7 (), .ROA8 (),
    .ROA9 (), .ROA10 (), .ROA11 (), .ROA12 (), .ROA13 (), .ROA14 (), .ROA15 (), .ROA16 (),
    .ROA17 (),
    .ROB0 (), .ROB1 (), .ROB2 (), .ROB3 (), .ROB4 (), .ROB5 (), .ROB6 (), .ROB7 (), .ROB8 (),
    .ROB9 (), .ROB10 (), .ROB11 (), .ROB12 (), .ROB13 (), .ROB14 (), .ROB15 (), .ROB16 (),
    .ROB17 (),
    .ROC0 (), .ROC1 (), .ROC2 (), .ROC3 (), .ROC4 (), .ROC5 (), .ROC6 (), .ROC7 (), .ROC8 (),
    .ROC9 (), .ROC10 (), .ROC11 (), .ROC12 (), .ROC13 (), .ROC14 (), .ROC15 (), .ROC16 (),
    .ROC17 (),
    .SIGNEDP ()
  );
`else
  logic [A_W-1:0] a_q;
  logic [B_W-1:0] b_q;
  logic [A_W+B_W-1:0] prod;
  always_ff @(posedge clk) begin
    if (en) begin
      a_q <= a;
      b_q <= b;
    end
  end
  assign prod = (A_W + B_W)'(a_q) * (A_W + B_W)'(b_q);

  if (OREG) begin : gen_oreg
    always_ff @(posedge clk) begin
      if (en) p <= prod[P_W-1:0];
    end
  end else begin : gen_comb
    assign p = prod[P_W-1:0];
  end
  if (P_W < A_W + B_W) begin : gen_unused
    logic unused_hi;
    assign unused_hi = ^prod[A_W+B_W-1:P_W];
  end
`endif

endmodule

// SPDX-License-Identifier: Apache-2.0
// Fast path of the SART top, the testbench half (simulation only, Verilator): tarmac_sart_top
// with every input but clk and rst driven from registers of this wrapper, which one DPI call
// per clock (tb_step, in sart_main.cpp) sets for the next clock.
//
// Why: with the inputs at the model's top, Verilator evaluates every piece of logic that reads
// an input twice a clock: once in the input-combinational (ico) region when the harness sets
// the inputs, once more in the NBA region after the edge (1452 nodes of the xga build, 6.5 %
// of the instructions of a clock). Driven from registers here, that logic is evaluated once,
// in the NBA region, like the rest. tb_step runs in the clocked block, so it sees the values
// of this edge before it, exactly as the harness sampled them before the edge when it drove
// the top's ports itself: the same handshakes, clock for clock.
module tarmac_sart_fast_tb #(
  // the top's parameters, passed through (SartHost gives them with -G)
  parameter int MAX_W        = 1024,
  parameter int MAX_H        = 768,
  parameter int CLAHE_TILE   = 256,
  parameter int N_LINES      = 256,
  parameter int HARRIS_TILE  = 7,
  parameter int BRIEF        = 256,
  parameter int PTS_DEPTH    = 512,
  parameter int CFG_DEPTH    = 4,
  parameter int AS_PW        = 11,
  parameter int AS_PH        = 11,
  parameter int AS_NREQ      = 16,
  parameter int AS_CAP_AW    = 11,
  parameter int AS_POS_AW    = 10,
  parameter int BEV_LINES    = 256,
  parameter int EGO_LINES    = 32,
  parameter int MORPH_ERODE  = 3,
  parameter int MORPH_DILATE = 5
) (
  input logic clk,
  input logic rst
);

  // What the harness sees of one edge, before it (bit numbers of `seen`, sart_main.cpp's
  // SEEN_* constants): the input handshakes' readies, the outputs' valids and side bits.
  // What it drives for the next clock (bits of `drive`, its DRIVE_* constants).
  import "DPI-C" function void tb_step(
    input  int unsigned seen,
    input  int unsigned m_data,    // m_axis_tdata (display, RGB)
    input  longint unsigned p_data,  // m_pts_axis_tdata
    input  int unsigned c_data,    // m_cnt_axis_tdata
    input  int unsigned r_data,    // m_res_axis_tdata
    input  int unsigned err,       // status_err
    input  int unsigned tap_ir8,   // CLAHE out (ce), IR remap out (ri), visible remap out (rv)
    input  int unsigned tap_ir,
    input  int unsigned tap_vis,
    output int unsigned drive,
    output int unsigned ir_data,
    output int unsigned vis_data,
    output int unsigned irc_data,
    output int unsigned visc_data,
    output int unsigned req_data,
    output int unsigned axil_addr,
    output int unsigned axil_wdata
  );

  logic [31:0] drive_q, ir_q, vis_q, irc_q, visc_q, req_q, addr_q, wdata_q;

  logic        s_axil_awready, s_axil_wready, s_axil_bvalid, s_axil_arready, s_axil_rvalid;
  logic [1:0]  s_axil_bresp, s_axil_rresp;
  logic [31:0] s_axil_rdata;
  logic        s_ir_axis_tready, s_vis_axis_tready, s_ir_coef_tready, s_vis_coef_tready;
  logic        s_req_axis_tready, s_prev_axis_tready;
  logic [23:0] m_axis_tdata;
  logic        m_axis_tvalid, m_axis_tuser, m_axis_tlast;
  logic [7:0]  m_cnt_axis_tdata;
  logic        m_cnt_axis_tvalid, m_cnt_axis_tuser, m_cnt_axis_tlast;
  logic [31:0] m_res_axis_tdata;
  logic        m_res_axis_tvalid, m_res_axis_tlast;
  logic [63:0] m_pts_axis_tdata;
  logic        m_pts_axis_tvalid, m_pts_axis_tuser, m_pts_axis_tlast;
  logic [7:0]  m_fb_axis_tdata, m_obs_axis_tdata;
  logic        m_fb_axis_tvalid, m_fb_axis_tuser, m_fb_axis_tlast;
  logic        m_obs_axis_tvalid, m_obs_axis_tuser, m_obs_axis_tlast;
  logic [28:0] status_err;
  logic        status_busy;

  tarmac_sart_top #(
    .MAX_W(MAX_W), .MAX_H(MAX_H), .CLAHE_TILE(CLAHE_TILE), .N_LINES(N_LINES),
    .HARRIS_TILE(HARRIS_TILE), .BRIEF(BRIEF), .PTS_DEPTH(PTS_DEPTH), .CFG_DEPTH(CFG_DEPTH),
    .AS_PW(AS_PW), .AS_PH(AS_PH), .AS_NREQ(AS_NREQ), .AS_CAP_AW(AS_CAP_AW),
    .AS_POS_AW(AS_POS_AW), .BEV_LINES(BEV_LINES), .EGO_LINES(EGO_LINES),
    .MORPH_ERODE(MORPH_ERODE), .MORPH_DILATE(MORPH_DILATE)
  ) u_top (
    .clk, .rst,
    .s_axil_awvalid(drive_q[16]), .s_axil_awready, .s_axil_awaddr(addr_q[7:0]), .s_axil_awprot(3'd0),
    .s_axil_wvalid(drive_q[17]), .s_axil_wready, .s_axil_wdata(wdata_q), .s_axil_wstrb(4'hF),
    .s_axil_bvalid, .s_axil_bready(drive_q[18]), .s_axil_bresp,
    .s_axil_arvalid(1'b0), .s_axil_arready, .s_axil_araddr(8'd0), .s_axil_arprot(3'd0),
    .s_axil_rvalid, .s_axil_rready(1'b1), .s_axil_rdata, .s_axil_rresp,
    .s_ir_axis_tdata(ir_q[15:0]), .s_ir_axis_tvalid(drive_q[0]), .s_ir_axis_tready,
    .s_ir_axis_tuser(drive_q[1]), .s_ir_axis_tlast(drive_q[2]),
    .s_vis_axis_tdata(vis_q[23:0]), .s_vis_axis_tvalid(drive_q[3]), .s_vis_axis_tready,
    .s_vis_axis_tuser(drive_q[4]), .s_vis_axis_tlast(drive_q[5]),
    .s_ir_coef_tdata(irc_q), .s_ir_coef_tvalid(drive_q[6]), .s_ir_coef_tready,
    .s_ir_coef_tuser(drive_q[7]),
    .s_vis_coef_tdata(visc_q), .s_vis_coef_tvalid(drive_q[8]), .s_vis_coef_tready,
    .s_vis_coef_tuser(drive_q[9]),
    .m_axis_tdata, .m_axis_tvalid, .m_axis_tready(drive_q[12]), .m_axis_tuser, .m_axis_tlast,
    .m_cnt_axis_tdata, .m_cnt_axis_tvalid, .m_cnt_axis_tready(drive_q[14]), .m_cnt_axis_tuser,
    .m_cnt_axis_tlast,
    .s_req_axis_tdata(req_q), .s_req_axis_tvalid(drive_q[10]), .s_req_axis_tready,
    .s_req_axis_tlast(drive_q[11]),
    .m_res_axis_tdata, .m_res_axis_tvalid, .m_res_axis_tready(drive_q[15]), .m_res_axis_tlast,
    .m_pts_axis_tdata, .m_pts_axis_tvalid, .m_pts_axis_tready(drive_q[13]), .m_pts_axis_tuser,
    .m_pts_axis_tlast,
    // no frame buffer here: the fast path runs IPM.enable = 0 frames only (SartHost.run)
    .s_prev_axis_tdata(8'd0), .s_prev_axis_tvalid(1'b0), .s_prev_axis_tready,
    .s_prev_axis_tuser(1'b0), .s_prev_axis_tlast(1'b0),
    .m_fb_axis_tdata, .m_fb_axis_tvalid, .m_fb_axis_tready(1'b1), .m_fb_axis_tuser, .m_fb_axis_tlast,
    .m_obs_axis_tdata, .m_obs_axis_tvalid, .m_obs_axis_tready(1'b1), .m_obs_axis_tuser,
    .m_obs_axis_tlast,
    .status_err, .status_busy
  );

  // the handshakes of the top's internal streams, for the taps (sart_main.cpp's TAPS)
  wire tap_ce = u_top.ce_tvalid && u_top.ce_tready;
  wire tap_ri = u_top.ri_tvalid && u_top.ri_tready;
  wire tap_rv = u_top.rv_tvalid && u_top.rv_tready;

  always_ff @(posedge clk) begin
    if (rst) begin
      drive_q <= '0;
    end else begin
      automatic int unsigned d, a, b, c, e, f, g, h;
      tb_step({12'd0, tap_rv, tap_ri, tap_ce,
               s_axil_bvalid, s_axil_wready, s_axil_awready,
               m_res_axis_tlast, m_res_axis_tvalid, m_cnt_axis_tvalid,
               m_pts_axis_tlast, m_pts_axis_tuser, m_pts_axis_tvalid, m_axis_tvalid,
               2'd0, s_req_axis_tready, s_vis_coef_tready, s_ir_coef_tready,
               s_vis_axis_tready, s_ir_axis_tready},
              {8'd0, m_axis_tdata}, m_pts_axis_tdata, {24'd0, m_cnt_axis_tdata}, m_res_axis_tdata,
              {3'd0, status_err}, {24'd0, u_top.ce_tdata},
              {24'd0, u_top.ri_tdata}, {8'd0, u_top.rv_tdata},
              d, a, b, c, e, f, g, h);
      drive_q <= d;
      ir_q    <= a;
      vis_q   <= b;
      irc_q   <= c;
      visc_q  <= e;
      req_q   <= f;
      addr_q  <= g;
      wdata_q <= h;
    end
  end

endmodule

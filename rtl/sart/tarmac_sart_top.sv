// SPDX-License-Identifier: Apache-2.0
// The SART accelerator (thesis §5.10, Fig. 5.37): the IR + visible front end of one camera pair.
//
//   s_ir_axis (16-bit) ─► tarmac_clahe (pre-histogram 16→10, CLAHE 10→8) ─► tarmac_remap (IR
//   table from s_ir_coef) ─► fork ─┬─► tarmac_fusion ◄─ tarmac_remap (visible, RGB888, table
//                                  │        │               from s_vis_coef) ◄─ s_vis_axis
//                                  │        │                      └─► fork ─► grey ─► tarmac_active_search
//                                  │        │                   (s_req_axis requests, m_res_axis results) ◄─┘
//                                  │        └─► fork ─┬─► m_axis (display, RGB888)
//                                  │                  └─► fork ─┬─► tarmac_sobel ─► m_cnt_axis (contours)
//                                  │                            └─► gate (IPM.enable) ─► grey ─► tarmac_warp
//                                  │                                (bird's-eye grid) ─► fork ─┬─► m_fb_axis
//                                  │   s_prev_axis ─► tarmac_warp (ego motion) ─► tarmac_ipm_diff ◄─┘
//                                  │                  ─► tarmac_morph (erode) ─► tarmac_morph (dilate) ─► m_obs_axis
//                                  └─► tarmac_harris (+ BRIEF) ─► tarmac_sart_points ─► m_pts_axis
//
// Mono IPM (thesis eq. 4.1, §4.5.1) on the bird's-eye grid, as tarmac.sart.detect does it: the
// current frame's grid (the grey level of the display warped by the BEV_* homography) goes out
// on m_fb_axis to be written to the frame buffer; the previous frame's grid comes back from it
// on s_prev_axis, is warped onto the current grid by the ego motion (EGO_*), normalised and
// differenced against the current grid, thresholded, eroded and dilated: m_obs_axis.
//
// Every link is AXI4-Stream with backpressure; nothing in the top buffers a frame. Control is
// the AXI4-Lite register block generated from tarmac_sart_regs.rdl (datasheet docs/cores/sart.md).
//
// Per-frame settings: the registers may be written at any time. At the IR camera's
// start-of-frame handshake the top copies them into one queue per core
// (tarmac_sart_cfg_queue); each core takes its entry at its own SOF handshake, so every core
// processes frame N with the values that stood when frame N entered, although behind the
// remap line buffers a core may start frame N after frame N+1 has entered. CLAHE sits at the
// camera port and reads the registers directly (its SOF handshake is the camera's).
//
// Flow control at the camera ports, both at a start of frame only:
// * the IR camera's SOF waits while CLAHE builds its LUTs (status_busy), so the LUT build
//   always finishes (the core alone would flag a short blanking and skip the build), and
//   while a settings queue is full;
// * the visible camera's SOF waits until the IR frame of the same index has entered (its
//   settings are queued), which keeps the two chains in frame step for fusion.
module tarmac_sart_top #(
  parameter int MAX_W       = 1024,  // widest frame (both cameras, the display)
  parameter int MAX_H       = 768,   // tallest frame
  parameter int CLAHE_TILE  = 256,   // CLAHE tile side (thesis: 256), power of two
  parameter int N_LINES     = 256,   // remap line buffer of each camera (its vertical reach)
  parameter int HARRIS_TILE = 7,     // Harris tile side 2^HARRIS_TILE (thesis: 128)
  parameter int BRIEF       = 256,   // BRIEF descriptor bits per point: 0, 128 or 256
  parameter int PTS_DEPTH   = 512,   // points FIFO words (>= tiles * (1 + BRIEF / 64) + 2)
  parameter int CFG_DEPTH   = 4,     // frames a settings queue holds (power of two)
  // active search on the grey level of the remapped visible view (the view SLAM tracks in)
  parameter int AS_PW       = 11,    // patch width
  parameter int AS_PH       = 11,    // patch height
  parameter int AS_NREQ     = 16,    // requests per frame
  parameter int AS_CAP_AW   = 11,    // capture bytes per request: 2^AS_CAP_AW >= (nx+PW-1)*(ny+PH-1)
  parameter int AS_POS_AW   = 10,    // positions per request: nx*ny <= 2^AS_POS_AW
  // mono IPM on the bird's-eye grid
  parameter int BEV_LINES   = 256,   // line cache of the bird's-eye warp (its vertical reach)
  parameter int EGO_LINES   = 32,    // line cache of the ego-motion warp of the previous grid
  parameter int MORPH_ERODE = 3,     // erosion square side (3, 5, 7)
  parameter int MORPH_DILATE = 5     // dilation square side (3, 5, 7)
) (
  input  logic        clk,
  input  logic        rst,
  // AXI4-Lite control (tarmac_sart_regs.rdl)
  input  logic        s_axil_awvalid,
  output logic        s_axil_awready,
  input  logic [7:0]  s_axil_awaddr,
  input  logic [2:0]  s_axil_awprot,
  input  logic        s_axil_wvalid,
  output logic        s_axil_wready,
  input  logic [31:0] s_axil_wdata,
  input  logic [3:0]  s_axil_wstrb,
  output logic        s_axil_bvalid,
  input  logic        s_axil_bready,
  output logic [1:0]  s_axil_bresp,
  input  logic        s_axil_arvalid,
  output logic        s_axil_arready,
  input  logic [7:0]  s_axil_araddr,
  input  logic [2:0]  s_axil_arprot,
  output logic        s_axil_rvalid,
  input  logic        s_axil_rready,
  output logic [31:0] s_axil_rdata,
  output logic [1:0]  s_axil_rresp,
  // IR camera, 16-bit thermal
  input  logic [15:0] s_ir_axis_tdata,
  input  logic        s_ir_axis_tvalid,
  output logic        s_ir_axis_tready,
  input  logic        s_ir_axis_tuser,
  input  logic        s_ir_axis_tlast,
  // visible camera, RGB888 (R in [7:0])
  input  logic [23:0] s_vis_axis_tdata,
  input  logic        s_vis_axis_tvalid,
  output logic        s_vis_axis_tready,
  input  logic        s_vis_axis_tuser,
  input  logic        s_vis_axis_tlast,
  // remap coefficient tables, one word per output pixel, read from memory (tuser: first word)
  input  logic [31:0] s_ir_coef_tdata,
  input  logic        s_ir_coef_tvalid,
  output logic        s_ir_coef_tready,
  input  logic        s_ir_coef_tuser,
  input  logic [31:0] s_vis_coef_tdata,
  input  logic        s_vis_coef_tvalid,
  output logic        s_vis_coef_tready,
  input  logic        s_vis_coef_tuser,
  // display: the fused view, RGB888
  output logic [23:0] m_axis_tdata,
  output logic        m_axis_tvalid,
  input  logic        m_axis_tready,
  output logic        m_axis_tuser,
  output logic        m_axis_tlast,
  // Sobel contour byte of the display (SOBEL register), W x H per frame; position (x, y)
  // carries the contour of display pixel (x-1, y-1), 0 in row 0 and column 0 (tarmac_sobel)
  output logic [7:0]  m_cnt_axis_tdata,
  output logic        m_cnt_axis_tvalid,
  input  logic        m_cnt_axis_tready,
  output logic        m_cnt_axis_tuser,
  output logic        m_cnt_axis_tlast,
  // active search requests (tarmac_active_search packets, tlast ends a request) for the
  // visible frame after the set's last request is taken, and one 8-word result per request
  input  logic [31:0] s_req_axis_tdata,
  input  logic        s_req_axis_tvalid,
  output logic        s_req_axis_tready,
  input  logic        s_req_axis_tlast,
  output logic [31:0] m_res_axis_tdata,
  output logic        m_res_axis_tvalid,
  input  logic        m_res_axis_tready,
  output logic        m_res_axis_tlast,
  // Harris points and their BRIEF descriptors, one packet per frame (tarmac_sart_points)
  output logic [63:0] m_pts_axis_tdata,
  output logic        m_pts_axis_tvalid,
  input  logic        m_pts_axis_tready,
  output logic        m_pts_axis_tuser,
  output logic        m_pts_axis_tlast,
  // previous frame's bird's-eye grid (8-bit grey), read from the frame buffer: one frame per
  // IPM-enabled frame (its start of frame waits until that frame has entered the top)
  input  logic [7:0]  s_prev_axis_tdata,
  input  logic        s_prev_axis_tvalid,
  output logic        s_prev_axis_tready,
  input  logic        s_prev_axis_tuser,
  input  logic        s_prev_axis_tlast,
  // current frame's bird's-eye grid (8-bit grey), to be written to the frame buffer
  output logic [7:0]  m_fb_axis_tdata,
  output logic        m_fb_axis_tvalid,
  input  logic        m_fb_axis_tready,
  output logic        m_fb_axis_tuser,
  output logic        m_fb_axis_tlast,
  // obstacle map on the grid, 0 / 255 (position (x, y): the cleaned mask at (x - r, y - r),
  // r = (MORPH_ERODE + MORPH_DILATE) / 2 - 1, the two streaming windows' shift)
  output logic [7:0]  m_obs_axis_tdata,
  output logic        m_obs_axis_tvalid,
  input  logic        m_obs_axis_tready,
  output logic        m_obs_axis_tuser,
  output logic        m_obs_axis_tlast,
  // status (also in the STATUS register)
  output logic [28:0] status_err,    // sticky flags, bit map in the datasheet
  output logic        status_busy    // CLAHE LUT build in progress
);
  localparam int WW = $clog2(MAX_W + 1);
  localparam int HW = $clog2(MAX_H + 1);
  // tarmac_harris's bank geometry (K_BEST = 1)
  localparam int HT      = 1 << HARRIS_TILE;
  localparam int TILES_X = (MAX_W - 2 + HT - 1) / HT;
  localparam int TILES_Y = (MAX_H - 2 + HT - 1) / HT;
  localparam int NT      = TILES_X * TILES_Y;
  localparam int TAW     = (NT > 1) ? $clog2(NT) : 1;
  localparam int EW      = 1 + 32 + WW + HW + BRIEF;

  if (MAX_W > 2046 || MAX_W < 4 || MAX_W % 2 != 0) begin : gen_bad_max_w
    $fatal(1, "tarmac_sart_top: MAX_W must be even within 4..2046 (got %0d)", MAX_W);
  end
  if (MAX_H < 3 || MAX_H > 4096) begin : gen_bad_max_h
    $fatal(1, "tarmac_sart_top: MAX_H must be within 3..4096 (got %0d)", MAX_H);
  end

  // ------------------------------------------------------------------ registers
  tarmac_sart_regs_pkg::tarmac_sart_regs__in_t  hwif_in;
  tarmac_sart_regs_pkg::tarmac_sart_regs__out_t hwif_out;

  tarmac_sart_regs u_regs (
    .clk            (clk),
    .rst            (rst),
    .s_axil_awready (s_axil_awready),
    .s_axil_awvalid (s_axil_awvalid),
    .s_axil_awaddr  (s_axil_awaddr),
    .s_axil_awprot  (s_axil_awprot),
    .s_axil_wready  (s_axil_wready),
    .s_axil_wvalid  (s_axil_wvalid),
    .s_axil_wdata   (s_axil_wdata),
    .s_axil_wstrb   (s_axil_wstrb),
    .s_axil_bready  (s_axil_bready),
    .s_axil_bvalid  (s_axil_bvalid),
    .s_axil_bresp   (s_axil_bresp),
    .s_axil_arready (s_axil_arready),
    .s_axil_arvalid (s_axil_arvalid),
    .s_axil_araddr  (s_axil_araddr),
    .s_axil_arprot  (s_axil_arprot),
    .s_axil_rready  (s_axil_rready),
    .s_axil_rvalid  (s_axil_rvalid),
    .s_axil_rdata   (s_axil_rdata),
    .s_axil_rresp   (s_axil_rresp),
    .hwif_in        (hwif_in),
    .hwif_out       (hwif_out)
  );

  logic [WW-1:0] reg_w;
  logic [HW-1:0] reg_h;
  logic          err_clear;
  assign reg_w     = WW'(hwif_out.FRAME.width.value);
  assign reg_h     = HW'(hwif_out.FRAME.height.value);
  assign err_clear = hwif_out.CTRL.err_clear.value;

  // ------------------------------------------------------------------ settings queues
  localparam int QR_W = WW + HW + 8;        // IR remap: width, height, fill
  localparam int QV_W = WW + HW + 24;       // visible remap
  localparam int QF_W = 2 + 9 + 4 + HW;     // fusion: mode, weight, k4, height
  localparam int QH_W = WW + HW + 32;       // harris: width, height, threshold
  localparam int QS_W = WW + HW + 8;        // sobel: width, height, threshold
  localparam int QW_W = 6 * 48 + 3 * 40 + 8 + WW + HW;  // a warp: m00 .. m22, fill, width, height
  localparam int QI_W = 8 + 10 + 9;         // ipm_diff: threshold, gain, offset
  localparam int QM_W = WW + HW;            // morphology: width, height

  logic            ir_sof_hs;
  logic [4:0]      q_full;
  logic            qv_empty;
  logic [4:0]      q_empty;   // [1] is qv_empty; the others are never empty at their core's SOF
  logic [QR_W-1:0] qr_out;
  logic [QV_W-1:0] qv_out;
  logic [QF_W-1:0] qf_out;
  logic [QH_W-1:0] qh_out;
  logic [QS_W-1:0] qs_out;
  logic            pop_r, pop_v, pop_f, pop_h, pop_s;
  // the IPM chain's queues: gate (every frame), then only frames with IPM.enable
  logic            ipm_en, ipm_push;
  logic [5:0]      qi_full, qi_empty;
  logic            qg_out;
  logic [QW_W-1:0] qw_out, qe_out;
  logic [QI_W-1:0] qi_out;
  logic [QM_W-1:0] qm_out, qd_out;
  logic            pop_g, pop_w, pop_e, pop_i, pop_m, pop_d;

  tarmac_sart_cfg_queue #(.W(QR_W), .DEPTH(CFG_DEPTH)) u_q_remap_ir (
    .clk (clk), .rst (rst), .push (ir_sof_hs),
    .din ({reg_w, reg_h, hwif_out.FILL_IR.fill.value}),
    .pop (pop_r), .dout (qr_out), .empty (q_empty[0]), .full (q_full[0])
  );
  tarmac_sart_cfg_queue #(.W(QV_W), .DEPTH(CFG_DEPTH)) u_q_remap_vis (
    .clk (clk), .rst (rst), .push (ir_sof_hs),
    .din ({reg_w, reg_h, hwif_out.FILL_VIS.fill.value}),
    .pop (pop_v), .dout (qv_out), .empty (q_empty[1]), .full (q_full[1])
  );
  tarmac_sart_cfg_queue #(.W(QF_W), .DEPTH(CFG_DEPTH)) u_q_fusion (
    .clk (clk), .rst (rst), .push (ir_sof_hs),
    .din ({hwif_out.FUSION.mode.value, hwif_out.FUSION.weight.value, hwif_out.FUSION.k4.value, reg_h}),
    .pop (pop_f), .dout (qf_out), .empty (q_empty[2]), .full (q_full[2])
  );
  tarmac_sart_cfg_queue #(.W(QH_W), .DEPTH(CFG_DEPTH)) u_q_harris (
    .clk (clk), .rst (rst), .push (ir_sof_hs),
    .din ({reg_w, reg_h, hwif_out.HARRIS.threshold.value}),
    .pop (pop_h), .dout (qh_out), .empty (q_empty[3]), .full (q_full[3])
  );
  tarmac_sart_cfg_queue #(.W(QS_W), .DEPTH(CFG_DEPTH)) u_q_sobel (
    .clk (clk), .rst (rst), .push (ir_sof_hs),
    .din ({reg_w, reg_h, hwif_out.SOBEL.threshold.value}),
    .pop (pop_s), .dout (qs_out), .empty (q_empty[4]), .full (q_full[4])
  );

  assign ipm_en   = hwif_out.IPM.enable.value;
  assign ipm_push = ir_sof_hs && ipm_en;

  // a warp's settings: its matrix from 18 registers (rows 0, 1 48-bit, row 2 40-bit, two's
  // complement, HI:LO), its fill, the frame size
  logic [QW_W-1:0] bev_set, ego_set;
  assign bev_set = {
      hwif_out.BEV_M00_HI.value.value, hwif_out.BEV_M00_LO.value.value, hwif_out.BEV_M01_HI.value.value, hwif_out.BEV_M01_LO.value.value, hwif_out.BEV_M02_HI.value.value, hwif_out.BEV_M02_LO.value.value,
      hwif_out.BEV_M10_HI.value.value, hwif_out.BEV_M10_LO.value.value, hwif_out.BEV_M11_HI.value.value, hwif_out.BEV_M11_LO.value.value, hwif_out.BEV_M12_HI.value.value, hwif_out.BEV_M12_LO.value.value,
      hwif_out.BEV_M20_HI.value.value, hwif_out.BEV_M20_LO.value.value, hwif_out.BEV_M21_HI.value.value, hwif_out.BEV_M21_LO.value.value, hwif_out.BEV_M22_HI.value.value, hwif_out.BEV_M22_LO.value.value,
      hwif_out.IPM.fill_bev.value, reg_w, reg_h};
  assign ego_set = {
      hwif_out.EGO_M00_HI.value.value, hwif_out.EGO_M00_LO.value.value, hwif_out.EGO_M01_HI.value.value, hwif_out.EGO_M01_LO.value.value, hwif_out.EGO_M02_HI.value.value, hwif_out.EGO_M02_LO.value.value,
      hwif_out.EGO_M10_HI.value.value, hwif_out.EGO_M10_LO.value.value, hwif_out.EGO_M11_HI.value.value, hwif_out.EGO_M11_LO.value.value, hwif_out.EGO_M12_HI.value.value, hwif_out.EGO_M12_LO.value.value,
      hwif_out.EGO_M20_HI.value.value, hwif_out.EGO_M20_LO.value.value, hwif_out.EGO_M21_HI.value.value, hwif_out.EGO_M21_LO.value.value, hwif_out.EGO_M22_HI.value.value, hwif_out.EGO_M22_LO.value.value,
      hwif_out.IPM.fill_ego.value, reg_w, reg_h};

  // The IPM chain's clock (its comment at the chain below). The five queues that only frames
  // with IPM.enable push (warps, IPM difference, erosion, dilation) take it too: in the
  // TARMAC_FAST_NO_IPM build ipm_push is 0 on every clock (u_ipm_clk checks it), so their counters
  // keep the reset value (empty, not full: the IR SOF is never held by them) and their pops
  // change nothing; only the gate's queue, pushed at every IR SOF, stays on clk.
  // The fast path's held parts (host.py's build flags; tarmac_sart_hold_clk)
`ifdef TARMAC_FAST_NO_IPM
  localparam bit HOLD_IPM = 1'b1;
`else
  localparam bit HOLD_IPM = 1'b0;
`endif
`ifdef TARMAC_FAST_NO_SEARCH
  localparam bit HOLD_SEARCH = 1'b1;
`else
  localparam bit HOLD_SEARCH = 1'b0;
`endif
  logic ipm_clk;
  tarmac_sart_hold_clk #(.HOLD(HOLD_IPM)) u_ipm_clk (
    .clk (clk), .rst (rst), .beat (ipm_push || s_prev_axis_tvalid), .gclk (ipm_clk)
  );

  tarmac_sart_cfg_queue #(.W(1), .DEPTH(CFG_DEPTH)) u_q_gate (
    .clk (clk), .rst (rst), .push (ir_sof_hs), .din (ipm_en),
    .pop (pop_g), .dout (qg_out), .empty (qi_empty[0]), .full (qi_full[0])
  );
  tarmac_sart_cfg_queue #(.W(QW_W), .DEPTH(CFG_DEPTH)) u_q_warp_bev (
    .clk (ipm_clk), .rst (rst), .push (ipm_push),
    .din (bev_set),
    .pop (pop_w), .dout (qw_out), .empty (qi_empty[1]), .full (qi_full[1])
  );
  tarmac_sart_cfg_queue #(.W(QW_W), .DEPTH(CFG_DEPTH)) u_q_warp_ego (
    .clk (ipm_clk), .rst (rst), .push (ipm_push),
    .din (ego_set),
    .pop (pop_e), .dout (qe_out), .empty (qi_empty[2]), .full (qi_full[2])
  );
  tarmac_sart_cfg_queue #(.W(QI_W), .DEPTH(CFG_DEPTH)) u_q_ipm (
    .clk (ipm_clk), .rst (rst), .push (ipm_push),
    .din ({hwif_out.IPM.thresh.value, hwif_out.IPM_NORM.gain.value, hwif_out.IPM_NORM.offset.value}),
    .pop (pop_i), .dout (qi_out), .empty (qi_empty[3]), .full (qi_full[3])
  );
  tarmac_sart_cfg_queue #(.W(QM_W), .DEPTH(CFG_DEPTH)) u_q_erode (
    .clk (ipm_clk), .rst (rst), .push (ipm_push), .din ({reg_w, reg_h}),
    .pop (pop_m), .dout (qm_out), .empty (qi_empty[4]), .full (qi_full[4])
  );
  tarmac_sart_cfg_queue #(.W(QM_W), .DEPTH(CFG_DEPTH)) u_q_dilate (
    .clk (ipm_clk), .rst (rst), .push (ipm_push), .din ({reg_w, reg_h}),
    .pop (pop_d), .dout (qd_out), .empty (qi_empty[5]), .full (qi_full[5])
  );

  // ------------------------------------------------------------------ IR chain: CLAHE
  logic clahe_busy, clahe_lut_valid, ir_hold;
  logic clahe_in_valid, clahe_in_ready;
  logic [2:0] clahe_err;
  logic [7:0] ce_tdata;
  logic       ce_tvalid, ce_tready, ce_tuser, ce_tlast;

  assign ir_hold          = s_ir_axis_tuser && (clahe_busy || (|q_full) || (|qi_full));
  assign clahe_in_valid   = s_ir_axis_tvalid && !ir_hold;
  assign s_ir_axis_tready = clahe_in_ready && !ir_hold;
  assign ir_sof_hs        = s_ir_axis_tvalid && s_ir_axis_tready && s_ir_axis_tuser;

  tarmac_clahe #(
    .MAX_W  (MAX_W),
    .MAX_H  (MAX_H),
    .TILE_W (CLAHE_TILE),
    .TILE_H (CLAHE_TILE)
  ) u_clahe (
    .clk              (clk),
    .rst              (rst),
    .cfg_width        (16'(reg_w)),
    .cfg_height       (16'(reg_h)),
    .cfg_clip         (hwif_out.CLAHE.clip.value),
    .cfg_smooth       (hwif_out.CLAHE.smooth.value),
    .cfg_flat_bins    (hwif_out.CLAHE.flat_bins.value),
    .s_axis_tdata     (s_ir_axis_tdata),
    .s_axis_tvalid    (clahe_in_valid),
    .s_axis_tready    (clahe_in_ready),
    .s_axis_tuser     (s_ir_axis_tuser),
    .s_axis_tlast     (s_ir_axis_tlast),
    .m_axis_tdata     (ce_tdata),
    .m_axis_tvalid    (ce_tvalid),
    .m_axis_tready    (ce_tready),
    .m_axis_tuser     (ce_tuser),
    .m_axis_tlast     (ce_tlast),
    .status_err       (clahe_err),
    .err_clear        (err_clear),
    .status_busy      (clahe_busy),
    .status_lut_valid (clahe_lut_valid)
  );

  // ------------------------------------------------------------------ IR chain: remap
  logic [7:0] ri_tdata;
  logic       ri_tvalid, ri_tready, ri_tuser, ri_tlast;
  logic [3:0] remap_ir_err;

  assign pop_r = ce_tvalid && ce_tready && ce_tuser;

  tarmac_remap #(
    .DATA_W  (8),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_remap_ir (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (qr_out[QR_W-1 -: WW]),
    .cfg_height    (qr_out[8 +: HW]),
    .cfg_fill      (qr_out[7:0]),
    .s_axis_tdata  (ce_tdata),
    .s_axis_tvalid (ce_tvalid),
    .s_axis_tready (ce_tready),
    .s_axis_tuser  (ce_tuser),
    .s_axis_tlast  (ce_tlast),
    .s_coef_tdata  (s_ir_coef_tdata),
    .s_coef_tvalid (s_ir_coef_tvalid),
    .s_coef_tready (s_ir_coef_tready),
    .s_coef_tuser  (s_ir_coef_tuser),
    .m_axis_tdata  (ri_tdata),
    .m_axis_tvalid (ri_tvalid),
    .m_axis_tready (ri_tready),
    .m_axis_tuser  (ri_tuser),
    .m_axis_tlast  (ri_tlast),
    .err_clear     (err_clear),
    .status_err    (remap_ir_err)
  );

  // ------------------------------------------------------------------ fork: fusion, Harris
  logic [9:0] fi_word, hi_word;
  logic       fi_tvalid, fi_tready, hi_tvalid, hi_tready;

  tarmac_sart_fork #(.W(10)) u_fork (
    .clk            (clk),
    .rst            (rst),
    .s_axis_tdata   ({ri_tuser, ri_tlast, ri_tdata}),
    .s_axis_tvalid  (ri_tvalid),
    .s_axis_tready  (ri_tready),
    .m0_axis_tdata  (fi_word),
    .m0_axis_tvalid (fi_tvalid),
    .m0_axis_tready (fi_tready),
    .m1_axis_tdata  (hi_word),
    .m1_axis_tvalid (hi_tvalid),
    .m1_axis_tready (hi_tready)
  );

  // ------------------------------------------------------------------ visible chain: remap
  logic        vis_hold, vis_in_ready;
  logic [23:0] rv_tdata;
  logic        rv_tvalid, rv_tready, rv_tuser, rv_tlast;
  logic [3:0]  remap_vis_err;

  // the completer closes a visible frame cut short before its SOF is held (below)
  logic [23:0] vc_tdata;
  logic        vc_tvalid, vc_tready, vc_tuser, vc_tlast, vis_cut;

  tarmac_sart_complete #(.DATA_W(24), .WW(WW), .HW(HW)) u_vis_complete (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (qv_out[QV_W-1 -: WW]),
    .cfg_height    (qv_out[24 +: HW]),
    .s_axis_tdata  (s_vis_axis_tdata),
    .s_axis_tvalid (s_vis_axis_tvalid),
    .s_axis_tready (s_vis_axis_tready),
    .s_axis_tuser  (s_vis_axis_tuser),
    .s_axis_tlast  (s_vis_axis_tlast),
    .m_axis_tdata  (vc_tdata),
    .m_axis_tvalid (vc_tvalid),
    .m_axis_tready (vc_tready),
    .m_axis_tuser  (vc_tuser),
    .m_axis_tlast  (vc_tlast),
    .err_clear     (err_clear),
    .err_cut       (vis_cut)
  );

  assign qv_empty  = q_empty[1];
  assign vis_hold  = vc_tuser && qv_empty;
  assign vc_tready = vis_in_ready && !vis_hold;
  assign pop_v     = vc_tvalid && vc_tready && vc_tuser;

  tarmac_remap #(
    .DATA_W  (24),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (N_LINES)
  ) u_remap_vis (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (qv_out[QV_W-1 -: WW]),
    .cfg_height    (qv_out[24 +: HW]),
    .cfg_fill      (qv_out[23:0]),
    .s_axis_tdata  (vc_tdata),
    .s_axis_tvalid (vc_tvalid && !vis_hold),
    .s_axis_tready (vis_in_ready),
    .s_axis_tuser  (vc_tuser),
    .s_axis_tlast  (vc_tlast),
    .s_coef_tdata  (s_vis_coef_tdata),
    .s_coef_tvalid (s_vis_coef_tvalid),
    .s_coef_tready (s_vis_coef_tready),
    .s_coef_tuser  (s_vis_coef_tuser),
    .m_axis_tdata  (rv_tdata),
    .m_axis_tvalid (rv_tvalid),
    .m_axis_tready (rv_tready),
    .m_axis_tuser  (rv_tuser),
    .m_axis_tlast  (rv_tlast),
    .err_clear     (err_clear),
    .status_err    (remap_vis_err)
  );

  // ------------------------------------------------------------------ visible view: fusion, search
  logic [25:0] fv_word, av_word;
  logic        fv_tvalid, fv_tready, av_tvalid, av_tready;
  logic [15:0] av_ysum;
  logic        as_err, as_busy;

  tarmac_sart_fork #(.W(26)) u_fork_vis (
    .clk            (clk),
    .rst            (rst),
    .s_axis_tdata   ({rv_tuser, rv_tlast, rv_tdata}),
    .s_axis_tvalid  (rv_tvalid),
    .s_axis_tready  (rv_tready),
    .m0_axis_tdata  (fv_word),
    .m0_axis_tvalid (fv_tvalid),
    .m0_axis_tready (fv_tready),
    .m1_axis_tdata  (av_word),
    .m1_axis_tvalid (av_tvalid),
    .m1_axis_tready (av_tready)
  );

  // grey level (29 B + 150 G + 77 R + 128) >> 8, as the host's SLAM takes it (tarmac.sart.detect.grey)
  assign av_ysum = 16'(av_word[7:0]) * 16'd77 + 16'(av_word[15:8]) * 16'd150
                 + 16'(av_word[23:16]) * 16'd29 + 16'd128;

  // The search's clock. Fast-path simulation only (tarmac.sart.host sets TARMAC_FAST_NO_SEARCH
  // for a run without request sets; synthesis, every other simulation and the fast path's runs
  // with requests clock the core with clk): with s_req_axis_tvalid 0 on every clock the core's
  // loader never takes a beat, so `sealed`, `lcount` and status_err keep their reset values,
  // `busy` is never set (it needs a SOF handshake while sealed with lcount != 0) and e_state
  // stays E_IDLE. Its outputs are then the reset-state values on every clock: s_axis_tready =
  // !(tuser && busy) = 1, s_req_tready = !sealed = 1, m_axis_tvalid = (e_state == E_OUT) = 0,
  // status_err = status_busy = 0 (m_axis_tdata is read by no one while m_axis_tvalid is 0).
  // Held in its reset (search_clk ticks with clk while rst is high) it gives those same values
  // and Verilator no longer evaluates its capture memories, window compares and engine on
  // every clock; u_search_clk stops the run if a request beat ever comes.
  logic search_clk;
  tarmac_sart_hold_clk #(.HOLD(HOLD_SEARCH)) u_search_clk (
    .clk (clk), .rst (rst), .beat (s_req_axis_tvalid), .gclk (search_clk)
  );

  tarmac_active_search #(
    .PW     (AS_PW),
    .PH     (AS_PH),
    .NREQ   (AS_NREQ),
    .CAP_AW (AS_CAP_AW),
    .POS_AW (AS_POS_AW),
    .XW     (12)
  ) u_search (
    .clk           (search_clk),
    .rst           (rst),
    .s_axis_tdata  (av_ysum[15:8]),
    .s_axis_tvalid (av_tvalid),
    .s_axis_tready (av_tready),
    .s_axis_tuser  (av_word[25]),
    .s_axis_tlast  (av_word[24]),
    .s_req_tdata   (s_req_axis_tdata),
    .s_req_tvalid  (s_req_axis_tvalid),
    .s_req_tready  (s_req_axis_tready),
    .s_req_tlast   (s_req_axis_tlast),
    .m_axis_tdata  (m_res_axis_tdata),
    .m_axis_tvalid (m_res_axis_tvalid),
    .m_axis_tready (m_res_axis_tready),
    .m_axis_tlast  (m_res_axis_tlast),
    .err_clear     (err_clear),
    .status_err    (as_err),
    .status_busy   (as_busy)
  );

  // ------------------------------------------------------------------ fusion -> display, Sobel
  logic [2:0]  fusion_err;
  logic [23:0] fu_tdata;
  logic        fu_tvalid, fu_tready, fu_tuser, fu_tlast;

  assign pop_f = fi_tvalid && fi_tready && fi_word[9];

  tarmac_fusion #(
    .MAX_W (MAX_W),
    .MAX_H (MAX_H)
  ) u_fusion (
    .clk               (clk),
    .rst               (rst),
    .cfg_mode          (qf_out[QF_W-1 -: 2]),
    .cfg_weight        (qf_out[QF_W-3 -: 9]),
    .cfg_k4            (qf_out[HW +: 4]),
    .cfg_height        (qf_out[HW-1:0]),
    .s_ir_axis_tdata   (fi_word[7:0]),
    .s_ir_axis_tvalid  (fi_tvalid),
    .s_ir_axis_tready  (fi_tready),
    .s_ir_axis_tuser   (fi_word[9]),
    .s_ir_axis_tlast   (fi_word[8]),
    .s_vis_axis_tdata  (fv_word[23:0]),
    .s_vis_axis_tvalid (fv_tvalid),
    .s_vis_axis_tready (fv_tready),
    .s_vis_axis_tuser  (fv_word[25]),
    .s_vis_axis_tlast  (fv_word[24]),
    .m_axis_tdata      (fu_tdata),
    .m_axis_tvalid     (fu_tvalid),
    .m_axis_tready     (fu_tready),
    .m_axis_tuser      (fu_tuser),
    .m_axis_tlast      (fu_tlast),
    .err_clear         (err_clear),
    .status_err        (fusion_err)
  );

  logic [25:0] so_word, dx_word, gx_word;
  logic        so_tvalid, so_tready, dx_tvalid, dx_tready, gx_tvalid, gx_tready;
  logic [31:0] so_out;
  logic        sobel_err;

  tarmac_sart_fork #(.W(26)) u_fork_disp (
    .clk            (clk),
    .rst            (rst),
    .s_axis_tdata   ({fu_tuser, fu_tlast, fu_tdata}),
    .s_axis_tvalid  (fu_tvalid),
    .s_axis_tready  (fu_tready),
    .m0_axis_tdata  ({m_axis_tuser, m_axis_tlast, m_axis_tdata}),
    .m0_axis_tvalid (m_axis_tvalid),
    .m0_axis_tready (m_axis_tready),
    .m1_axis_tdata  (dx_word),
    .m1_axis_tvalid (dx_tvalid),
    .m1_axis_tready (dx_tready)
  );

  // the display once more: Sobel, and the bird's-eye branch
  tarmac_sart_fork #(.W(26)) u_fork_cnt (
    .clk            (clk),
    .rst            (rst),
    .s_axis_tdata   (dx_word),
    .s_axis_tvalid  (dx_tvalid),
    .s_axis_tready  (dx_tready),
    .m0_axis_tdata  (so_word),
    .m0_axis_tvalid (so_tvalid),
    .m0_axis_tready (so_tready),
    .m1_axis_tdata  (gx_word),
    .m1_axis_tvalid (gx_tvalid),
    .m1_axis_tready (gx_tready)
  );

  assign pop_s = so_tvalid && so_tready && so_word[25];

  tarmac_sobel #(
    .MAX_W (MAX_W),
    .MAX_H (MAX_H)
  ) u_sobel (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (qs_out[QS_W-1 -: WW]),
    .cfg_height    (qs_out[8 +: HW]),
    .cfg_threshold (qs_out[7:0]),
    .s_axis_tdata  (so_word[23:0]),
    .s_axis_tvalid (so_tvalid),
    .s_axis_tready (so_tready),
    .s_axis_tuser  (so_word[25]),
    .s_axis_tlast  (so_word[24]),
    .m_axis_tdata  (so_out),
    .m_axis_tvalid (m_cnt_axis_tvalid),
    .m_axis_tready (m_cnt_axis_tready),
    .m_axis_tuser  (m_cnt_axis_tuser),
    .m_axis_tlast  (m_cnt_axis_tlast),
    .err_clear     (err_clear),
    .err_frame     (sobel_err)
  );
  // the contour byte only: the centre's RGB beside it is the display stream's, one line back
  assign m_cnt_axis_tdata = so_out[31:24];

  // ------------------------------------------------------------------ bird's-eye grid + mono IPM
  // The chain's clock. Fast-path simulation only (tarmac.sart.host sets TARMAC_FAST_NO_IPM;
  // synthesis and every other simulation clock the chain with clk): the fast harness has no
  // frame buffer (s_prev_axis idle, m_fb_axis and m_obs_axis never ready) and runs every
  // frame with IPM.enable = 0 (SartHost refuses others), so no beat ever enters the chain:
  // gw_tvalid = gx_tvalid && g_en is 0 (every gate entry is 0) and s_prev_axis_tvalid is 0.
  // The six cores then take their reset (ipm_clk ticks with clk while rst is high) and hold
  // it: their outputs stay at the reset values they keep anyway while no beat arrives (no
  // m_*valid, no error, no queue pop: pop_w, pop_e, pop_i, pop_m, pop_d need a valid beat),
  // and the rest of the top reads nothing else of them (gx_tready takes gw_tready only when
  // g_en). Verilator evaluated the two warps, IPM difference and both morphology windows
  // every clock (about 30 % of a full-size frame's CPU time); u_ipm_clk (above) stops the run
  // if a beat ever comes.

  // The gate takes the frame's IPM.enable from its queue at the branch's start of frame: an
  // enabled frame goes on to the bird's-eye warp, a disabled one is consumed here (and no
  // settings of it are in the IPM queues, nor does it take a previous frame).
  logic g_sof, g_en, g_en_q, gw_tvalid, gw_tready;
  logic [15:0] gw_ysum;

  assign g_sof     = gx_word[25];
  assign g_en      = g_sof ? qg_out : g_en_q;
  assign gw_tvalid = gx_tvalid && g_en;
  assign gx_tready = g_en ? gw_tready : 1'b1;
  assign pop_g     = gx_tvalid && gx_tready && g_sof;

  always_ff @(posedge clk) begin
    if (rst)        g_en_q <= 1'b0;
    else if (pop_g) g_en_q <= qg_out;
  end

  // grey level of the display, (29 B + 150 G + 77 R + 128) >> 8 (tarmac.sart.detect.grey)
  assign gw_ysum = 16'(gx_word[7:0]) * 16'd77 + 16'(gx_word[15:8]) * 16'd150
                 + 16'(gx_word[23:16]) * 16'd29 + 16'd128;

  // the warps' settings entries: m00 .. m22, fill, width, height (bev_set's layout)
  localparam int QO_M = QW_W - 1;
  localparam int QO_F = WW + HW;        // fill at [QO_F +: 8]

  logic [7:0] bv_tdata;
  logic       bv_tvalid, bv_tready, bv_tuser, bv_tlast;
  logic [3:0] warp_bev_err;

  assign pop_w = gw_tvalid && gw_tready && g_sof;

  tarmac_warp #(
    .DATA_W  (8),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (BEV_LINES)
  ) u_warp_bev (
    .clk            (ipm_clk),
    .rst            (rst),
    .cfg_width      (qw_out[HW +: WW]),
    .cfg_height     (qw_out[HW-1:0]),
    .cfg_src_width  (qw_out[HW +: WW]),
    .cfg_src_height (qw_out[HW-1:0]),
    .cfg_fill       (qw_out[QO_F +: 8]),
    .cfg_m00        (qw_out[QO_M -: 48]),
    .cfg_m01        (qw_out[QO_M - 48 -: 48]),
    .cfg_m02        (qw_out[QO_M - 96 -: 48]),
    .cfg_m10        (qw_out[QO_M - 144 -: 48]),
    .cfg_m11        (qw_out[QO_M - 192 -: 48]),
    .cfg_m12        (qw_out[QO_M - 240 -: 48]),
    .cfg_m20        (qw_out[QO_M - 288 -: 40]),
    .cfg_m21        (qw_out[QO_M - 328 -: 40]),
    .cfg_m22        (qw_out[QO_M - 368 -: 40]),
    .s_axis_tdata   (gw_ysum[15:8]),
    .s_axis_tvalid  (gw_tvalid),
    .s_axis_tready  (gw_tready),
    .s_axis_tuser   (gx_word[25]),
    .s_axis_tlast   (gx_word[24]),
    .m_axis_tdata   (bv_tdata),
    .m_axis_tvalid  (bv_tvalid),
    .m_axis_tready  (bv_tready),
    .m_axis_tuser   (bv_tuser),
    .m_axis_tlast   (bv_tlast),
    .err_clear      (err_clear),
    .status_err     (warp_bev_err)
  );

  // the current grid: to the frame buffer, and IPM's a
  logic [9:0] ia_word;
  logic       ia_tvalid, ia_tready;

  tarmac_sart_fork #(.W(10)) u_fork_bev (
    .clk            (ipm_clk),
    .rst            (rst),
    .s_axis_tdata   ({bv_tuser, bv_tlast, bv_tdata}),
    .s_axis_tvalid  (bv_tvalid),
    .s_axis_tready  (bv_tready),
    .m0_axis_tdata  ({m_fb_axis_tuser, m_fb_axis_tlast, m_fb_axis_tdata}),
    .m0_axis_tvalid (m_fb_axis_tvalid),
    .m0_axis_tready (m_fb_axis_tready),
    .m1_axis_tdata  (ia_word),
    .m1_axis_tvalid (ia_tvalid),
    .m1_axis_tready (ia_tready)
  );

  // the previous grid, warped by the ego motion onto the current one; its start of frame
  // waits until its frame has entered (its settings are queued)
  logic       prev_hold, prev_in_ready;
  logic [7:0] eg_tdata;
  logic       eg_tvalid, eg_tready, eg_tuser, eg_tlast;
  logic [3:0] warp_ego_err;

  assign prev_hold          = s_prev_axis_tuser && qi_empty[2];
  assign s_prev_axis_tready = prev_in_ready && !prev_hold;
  assign pop_e              = s_prev_axis_tvalid && s_prev_axis_tready && s_prev_axis_tuser;

  tarmac_warp #(
    .DATA_W  (8),
    .MAX_W   (MAX_W),
    .MAX_H   (MAX_H),
    .N_LINES (EGO_LINES)
  ) u_warp_ego (
    .clk            (ipm_clk),
    .rst            (rst),
    .cfg_width      (qe_out[HW +: WW]),
    .cfg_height     (qe_out[HW-1:0]),
    .cfg_src_width  (qe_out[HW +: WW]),
    .cfg_src_height (qe_out[HW-1:0]),
    .cfg_fill       (qe_out[QO_F +: 8]),
    .cfg_m00        (qe_out[QO_M -: 48]),
    .cfg_m01        (qe_out[QO_M - 48 -: 48]),
    .cfg_m02        (qe_out[QO_M - 96 -: 48]),
    .cfg_m10        (qe_out[QO_M - 144 -: 48]),
    .cfg_m11        (qe_out[QO_M - 192 -: 48]),
    .cfg_m12        (qe_out[QO_M - 240 -: 48]),
    .cfg_m20        (qe_out[QO_M - 288 -: 40]),
    .cfg_m21        (qe_out[QO_M - 328 -: 40]),
    .cfg_m22        (qe_out[QO_M - 368 -: 40]),
    .s_axis_tdata   (s_prev_axis_tdata),
    .s_axis_tvalid  (s_prev_axis_tvalid && !prev_hold),
    .s_axis_tready  (prev_in_ready),
    .s_axis_tuser   (s_prev_axis_tuser),
    .s_axis_tlast   (s_prev_axis_tlast),
    .m_axis_tdata   (eg_tdata),
    .m_axis_tvalid  (eg_tvalid),
    .m_axis_tready  (eg_tready),
    .m_axis_tuser   (eg_tuser),
    .m_axis_tlast   (eg_tlast),
    .err_clear      (err_clear),
    .status_err     (warp_ego_err)
  );

  // |a - normalise(b)| >= thresh -> 0 / 255
  logic [7:0] id_tdata;
  logic       id_tvalid, id_tready, id_tuser, id_tlast;
  logic       ipm_err;

  assign pop_i = ia_tvalid && ia_tready && ia_word[9];

  tarmac_ipm_diff u_ipm (
    .clk             (ipm_clk),
    .rst             (rst),
    .s_a_axis_tdata  (ia_word[7:0]),
    .s_a_axis_tvalid (ia_tvalid),
    .s_a_axis_tready (ia_tready),
    .s_a_axis_tuser  (ia_word[9]),
    .s_a_axis_tlast  (ia_word[8]),
    .s_b_axis_tdata  (eg_tdata),
    .s_b_axis_tvalid (eg_tvalid),
    .s_b_axis_tready (eg_tready),
    .s_b_axis_tuser  (eg_tuser),
    .s_b_axis_tlast  (eg_tlast),
    .m_axis_tdata    (id_tdata),
    .m_axis_tvalid   (id_tvalid),
    .m_axis_tready   (id_tready),
    .m_axis_tuser    (id_tuser),
    .m_axis_tlast    (id_tlast),
    .cfg_thresh      (qi_out[26:19]),
    .cfg_gain        (qi_out[18:9]),
    .cfg_offset      (qi_out[8:0]),
    .cfg_lo          (8'd0),
    .cfg_hi          (8'd255),
    .err_clear       (err_clear),
    .err_sync        (ipm_err)
  );

  // clean-up: erosion, then dilation (streaming windows, no flush: the map is shifted)
  logic [7:0] er_tdata;
  logic       er_tvalid, er_tready, er_tuser, er_tlast;
  logic       erode_err, dilate_err;

  assign pop_m = id_tvalid && id_tready && id_tuser;
  assign pop_d = er_tvalid && er_tready && er_tuser;

  tarmac_morph #(
    .DATA_W (8),
    .MAX_W  (MAX_W),
    .MAX_H  (MAX_H),
    .SIZE   (MORPH_ERODE)
  ) u_erode (
    .clk           (ipm_clk),
    .rst           (rst),
    .cfg_width     (qm_out[HW +: WW]),
    .cfg_height    (qm_out[HW-1:0]),
    .cfg_dilate    (1'b0),
    .s_axis_tdata  (id_tdata),
    .s_axis_tvalid (id_tvalid),
    .s_axis_tready (id_tready),
    .s_axis_tuser  (id_tuser),
    .s_axis_tlast  (id_tlast),
    .m_axis_tdata  (er_tdata),
    .m_axis_tvalid (er_tvalid),
    .m_axis_tready (er_tready),
    .m_axis_tuser  (er_tuser),
    .m_axis_tlast  (er_tlast),
    .err_clear     (err_clear),
    .err_frame     (erode_err)
  );

  tarmac_morph #(
    .DATA_W (8),
    .MAX_W  (MAX_W),
    .MAX_H  (MAX_H),
    .SIZE   (MORPH_DILATE)
  ) u_dilate (
    .clk           (ipm_clk),
    .rst           (rst),
    .cfg_width     (qd_out[HW +: WW]),
    .cfg_height    (qd_out[HW-1:0]),
    .cfg_dilate    (1'b1),
    .s_axis_tdata  (er_tdata),
    .s_axis_tvalid (er_tvalid),
    .s_axis_tready (er_tready),
    .s_axis_tuser  (er_tuser),
    .s_axis_tlast  (er_tlast),
    .m_axis_tdata  (m_obs_axis_tdata),
    .m_axis_tvalid (m_obs_axis_tvalid),
    .m_axis_tready (m_obs_axis_tready),
    .m_axis_tuser  (m_obs_axis_tuser),
    .m_axis_tlast  (m_obs_axis_tlast),
    .err_clear     (err_clear),
    .err_frame     (dilate_err)
  );

  // ------------------------------------------------------------------ Harris -> points
  logic           h_rd_en;
  logic [TAW-1:0] h_rd_addr;
  logic [EW-1:0]  h_rd_data;
  logic [15:0]    h_res_frame, h_rd_frame;
  logic [WW-1:0]  h_tiles_x;
  logic [HW-1:0]  h_tiles_y;
  logic           harris_err, pts_err;
  logic [15:0]    pts_sent, pts_dropped;
  logic [31:0]    h_resp;
  logic           h_resp_valid, h_resp_user, h_resp_last;

  assign pop_h = hi_tvalid && hi_tready && hi_word[9];

  tarmac_harris #(
    .MAX_W     (MAX_W),
    .MAX_H     (MAX_H),
    .TILE_LOG2 (HARRIS_TILE),
    .BRIEF     (BRIEF)
  ) u_harris (
    .clk           (clk),
    .rst           (rst),
    .cfg_width     (qh_out[QH_W-1 -: WW]),
    .cfg_height    (qh_out[32 +: HW]),
    .cfg_threshold (qh_out[31:0]),
    .s_axis_tdata  (hi_word[7:0]),
    .s_axis_tvalid (hi_tvalid),
    .s_axis_tready (hi_tready),
    .s_axis_tuser  (hi_word[9]),
    .s_axis_tlast  (hi_word[8]),
    // the response image is not an output of the accelerator: only the points are
    .m_axis_tdata  (h_resp),
    .m_axis_tvalid (h_resp_valid),
    .m_axis_tready (1'b1),
    .m_axis_tuser  (h_resp_user),
    .m_axis_tlast  (h_resp_last),
    .rd_en         (h_rd_en),
    .rd_addr       (h_rd_addr),
    .rd_data       (h_rd_data),
    .rd_frame      (h_rd_frame),
    .res_frame     (h_res_frame),
    .res_tiles_x   (h_tiles_x),
    .res_tiles_y   (h_tiles_y),
    .err_clear     (err_clear),
    .err_frame     (harris_err)
  );

  tarmac_sart_points #(
    .XW      (WW),
    .YW      (HW),
    .TILES_X (TILES_X),
    .TAW     (TAW),
    .NT      (NT),
    .DW      (BRIEF / 64),
    .DEPTH   (PTS_DEPTH)
  ) u_points (
    .clk           (clk),
    .rst           (rst),
    .rd_en         (h_rd_en),
    .rd_addr       (h_rd_addr),
    .rd_data       (h_rd_data),
    .res_frame     (h_res_frame),
    .res_tiles_x   (h_tiles_x),
    .res_tiles_y   (h_tiles_y),
    .m_axis_tdata  (m_pts_axis_tdata),
    .m_axis_tvalid (m_pts_axis_tvalid),
    .m_axis_tready (m_pts_axis_tready),
    .m_axis_tuser  (m_pts_axis_tuser),
    .m_axis_tlast  (m_pts_axis_tlast),
    .sent          (pts_sent),
    .dropped       (pts_dropped),
    .err_clear     (err_clear),
    .err_drop      (pts_err)
  );

  // ------------------------------------------------------------------ status
  logic [15:0] frames_in_q, frames_out_q;

  always_ff @(posedge clk) begin
    if (rst) begin
      frames_in_q  <= '0;
      frames_out_q <= '0;
    end else begin
      if (ir_sof_hs) frames_in_q <= frames_in_q + 16'd1;
      if (m_axis_tvalid && m_axis_tready && m_axis_tuser) frames_out_q <= frames_out_q + 16'd1;
    end
  end

  assign status_err  = {erode_err || dilate_err, ipm_err, warp_ego_err, warp_bev_err, as_err, sobel_err, vis_cut, pts_err, harris_err, fusion_err, remap_vis_err, remap_ir_err, clahe_err};
  assign status_busy = clahe_busy;

  always_comb begin
    hwif_in.STATUS.err.next        = status_err[15:0];
    hwif_in.STATUS.vis_cut.next    = status_err[16];
    hwif_in.STATUS.sobel_err.next  = status_err[17];
    hwif_in.STATUS.search_err.next = status_err[18];
    hwif_in.STATUS.search_busy.next = as_busy;
    hwif_in.STATUS.bev_err.next    = status_err[22:19];
    hwif_in.STATUS.ego_err.next    = status_err[26:23];
    hwif_in.STATUS.ipm_err.next    = status_err[27];
    hwif_in.STATUS.morph_err.next  = status_err[28];
    hwif_in.STATUS.clahe_busy.next = clahe_busy;
    hwif_in.STATUS.lut_valid.next  = clahe_lut_valid;
    hwif_in.FRAMES.frames_in.next  = frames_in_q;
    hwif_in.FRAMES.frames_out.next = frames_out_q;
    hwif_in.POINTS.sent.next       = pts_sent;
    hwif_in.POINTS.dropped.next    = pts_dropped;
  end

  // The response stream and the bank's frame tag are not used by the top (see u_harris).
  wire unused_ok = &{1'b0, h_resp, h_resp_valid, h_resp_user, h_resp_last, h_rd_frame, q_empty[0], q_empty[4:2], so_out[23:0], av_ysum[7:0], gw_ysum[7:0], qi_empty[1:0], qi_empty[5:3]};
endmodule

// SPDX-License-Identifier: Apache-2.0
// Active search (thesis §2.12, §4.7.3): landmark signatures correlated against the video stream
// inside host-given rectangles; SAD or Q2.14 ZNCC; per request the best position, its score,
// the second-best score and the four neighbour scores. Golden model and packet layouts:
// tarmac.models.active_search; datasheet docs/cores/active_search.md.
//
// Structure: (1) a request loader takes packets on s_req into the load bank (signatures in a
// block RAM, rectangles in registers); a complete set becomes active at the next video SOF
// handshake (double buffering). (2) NREQ capture memories, one per request slot, take the
// pixels of their rectangle (plus the patch margin) as they pass: the video input never waits
// inside a frame. (3) One sequential engine scores the slots in order, one pixel operation per
// clock, starting on slot k as soon as the last row of its rectangle has passed; an iterative
// post unit (shift-add multiplies, digit-by-digit square root, restoring division) turns the
// five sums of a candidate into its ZNCC while the next candidate accumulates. (4) A pass over
// the stored scores finds the second best and the neighbours; an 8-word packet goes out on
// m_axis. The next frame's SOF is held (s_axis_tready low on a tuser beat) only while the
// engine is still busy with the previous frame.
module tarmac_active_search #(
  parameter int PW     = 11,  // patch width
  parameter int PH     = 11,  // patch height
  parameter int NREQ   = 16,  // requests per frame (slots)
  parameter int CAP_AW = 11,  // capture bytes per slot: 2^CAP_AW >= (nx+PW-1)*(ny+PH-1)
  parameter int POS_AW = 10,  // positions per request: nx*ny <= 2^POS_AW
  parameter int XW     = 12   // coordinate width: frames up to 2^XW - 1 pixels wide and tall
) (
  input  logic        clk,
  input  logic        rst,
  input  logic [7:0]  s_axis_tdata,   // video, 8-bit grey
  input  logic        s_axis_tvalid,
  output logic        s_axis_tready,
  input  logic        s_axis_tuser,
  input  logic        s_axis_tlast,
  input  logic [31:0] s_req_tdata,    // request packets
  input  logic        s_req_tvalid,
  output logic        s_req_tready,
  input  logic        s_req_tlast,
  output logic [31:0] m_axis_tdata,   // result packets
  output logic        m_axis_tvalid,
  input  logic        m_axis_tready,
  output logic        m_axis_tlast,
  input  logic        err_clear,
  output logic        status_err,     // sticky: a request packet of the wrong length, or too many
  output logic        status_busy     // the engine works on the current frame's requests
);

  localparam int PN     = PW * PH;
  localparam int SIGW   = (PN + 3) / 4;                 // signature words per request
  localparam int SIG_AW = (SIGW > 1) ? $clog2(SIGW) : 1;
  localparam int NW     = 3 + SIGW;                     // words per request packet
  localparam int WC_W   = $clog2(NW + 1);
  localparam int SLW    = (NREQ > 1) ? $clog2(NREQ) : 1;
  localparam int CNW    = $clog2(NREQ + 1);
  localparam int SRA_W  = 1 + SLW + SIG_AW;             // signature RAM address
  localparam int LPN    = $clog2(PN + 1);
  localparam int SW     = 8 + LPN;                      // sum of pixels
  localparam int QW     = 16 + LPN;                     // sum of products
  localparam int NQW    = QW + LPN;                     // n * sum of products
  localparam int PSW    = 2 * SW;                       // product of two sums
  localparam int VW     = $clog2(PN * PN * 16257 + 1);  // va, vb <= n^2 * 127.5^2
  localparam int NUMW   = VW + 1;                       // num, signed
  localparam int DVW    = ((NUMW + 14) > (VW + 14)) ? (NUMW + 14) : (VW + 14);
  localparam int KW0    = 8 + LPN + 1;
  localparam int KW     = (KW0 > 16) ? KW0 : 16;        // ranking key, signed
  localparam int MW     = (SW > VW) ? SW : VW;          // iteration counter range
  localparam int ITW    = $clog2(MW + 1);
  // BRIEF mode: NB descriptor bits (the request's signature words carry them), 2 NB points
  localparam int NB     = (32 * SIGW < 128) ? 32 * SIGW : 128;
  localparam int NPT    = 2 * NB;
  localparam int SMAX   = (PN > NPT) ? PN : NPT;            // pixel operations per position
  localparam int PIW    = $clog2(SMAX);
  localparam int AJW    = $clog2(NPT);
  localparam int RW     = (PH > 1) ? $clog2(PH) : 1;
  localparam int CLW    = (PW > 1) ? $clog2(PW) : 1;
  localparam int W16    = 16;
  localparam int W8     = 8;

  if (PN < 2 || PN > 256 || NREQ < 1 || NREQ > 256) begin : gen_bad
    $fatal(1, "tarmac_active_search: 2 <= PW*PH <= 256 and 1 <= NREQ <= 256");
  end


  // =========================================================================== request loader
  logic [1:0]          bank_act;      // unused bit 1 keeps the index two-valued in lint
  logic                abank;         // active bank
  logic [CNW-1:0]      acount;        // requests of the active set
  logic [CNW-1:0]      lcount;        // requests loaded into the other bank
  logic                sealed;        // the load bank holds a complete set
  logic [WC_W-1:0]     wc;            // word of the current request packet
  logic [1:0]          h_mode;        // 0 SAD, 1 ZNCC, 2 BRIEF
  logic                h_last;
  logic [XW-1:0]       h_x0, h_y0, h_xe, h_ye;   // h_xe, h_ye: x0 + nx + PW - 1, y0 + ny + PH - 1
  // the set being loaded (registers: packed, so Yosys keeps them out of memory mapping)
  logic [NREQ-1:0][XW-1:0] r_x0, r_y0, r_xe, r_ye;
  logic [NREQ-1:0][1:0]    r_md;
  // registered copy of the active set's rectangles, taken at the SOF handshake (the capture
  // compares and the engine read these, never the two-bank array through the bank select)
  // (packed: registers, not a memory with NREQ write ports)
  logic [NREQ-1:0][XW-1:0] c_x0, c_y0, c_xe, c_ye;
  logic [NREQ-1:0][1:0]    c_md;
  logic [NREQ-1:0]         c_en;
  logic                req_hs, req_end, req_ok, set_end;
  logic                sof_hs, sof_pend;
  logic                busy;

  assign bank_act     = {1'b0, abank};
  assign s_req_tready = !sealed;
  assign req_hs       = s_req_tvalid && s_req_tready;
  assign req_end      = req_hs && s_req_tlast;
  // wc == NW - 1, lcount < NREQ and lcount == k as flip-flops computed a beat ahead (below):
  // the compares wc -> req_ok -> load_we -> the slot registers' clock enables were the ECP5
  // critical path of the thesis build (149.1 MHz median at 7e726f7, 5 LUT levels).
  logic                wc_last_q;     // wc == NW - 1
  logic                lc_ok_q;       // lcount < NREQ
  logic [NREQ-1:0]     l_hot_q;       // bit k: lcount == k
  assign req_ok       = wc_last_q && lc_ok_q;
  assign set_end      = (wc == '0) ? s_req_tdata[31] : h_last;

  logic            sig_we;
  logic [SRA_W-1:0] sig_waddr;
  assign sig_we    = req_hs && (wc >= WC_W'(3)) && (wc < WC_W'(NW)) && lc_ok_q;
  assign sig_waddr = {!abank, SLW'(lcount), SIG_AW'(wc - WC_W'(3))};

  assign s_axis_tready = !(s_axis_tuser && busy);
  assign sof_hs        = s_axis_tvalid && s_axis_tready && s_axis_tuser;
  assign sof_pend      = s_axis_tvalid && s_axis_tuser;

  always_ff @(posedge clk) begin
    if (rst) begin
      wc <= '0; lcount <= '0; sealed <= 1'b0; abank <= 1'b0; acount <= '0;
      status_err <= 1'b0;
      h_mode <= '0; h_last <= 1'b0; h_x0 <= '0; h_y0 <= '0; h_xe <= '0; h_ye <= '0;
    end else begin
      if (err_clear) status_err <= 1'b0;
      if (req_hs) begin
        case (wc)
          WC_W'(0): begin h_mode <= s_req_tdata[1:0]; h_last <= s_req_tdata[31]; end
          WC_W'(1): begin h_x0 <= s_req_tdata[XW-1:0]; h_y0 <= s_req_tdata[16 +: XW]; end
          WC_W'(2): begin
            h_xe <= h_x0 + s_req_tdata[XW-1:0] + XW'(PW - 1);
            h_ye <= h_y0 + s_req_tdata[16 +: XW] + XW'(PH - 1);
          end
          default: ;
        endcase
        if (wc != WC_W'(NW)) wc <= wc + 1'b1;
        if (req_end) begin
          wc <= '0;
          if (req_ok) begin
            lcount <= lcount + 1'b1;  // the slot itself is written below, by a decoded compare
          end else begin
            status_err <= 1'b1;
          end
          if (set_end) sealed <= 1'b1;
        end
      end
      // the set becomes active at the SOF handshake (the loader is blocked while sealed)
      if (sof_hs) begin
        if (sealed) begin
          abank  <= !abank;
          acount <= lcount;
          lcount <= '0;
          sealed <= 1'b0;
        end else begin
          acount <= '0;
        end
      end
    end
  end

  // The flags' next values follow wc's and lcount's updates above: wc steps (saturating at NW)
  // on a request beat and returns to 0 on its last, so it is NW - 1 after a beat that is not
  // the last exactly when it was NW - 2; lcount steps on an accepted request and returns to 0
  // when a sealed set goes active (the two never meet: the loader is blocked while sealed).
  logic [CNW-1:0] lcount_d;
  always_comb begin
    lcount_d = lcount;
    if (req_end && req_ok) lcount_d = lcount + 1'b1;
    if (sof_hs && sealed) lcount_d = '0;
  end
  always_ff @(posedge clk) begin
    if (rst) begin
      wc_last_q <= 1'b0; lc_ok_q <= 1'b1; l_hot_q <= NREQ'(1);
    end else begin
      if (req_hs) wc_last_q <= !s_req_tlast && (wc == WC_W'(NW - 2));
      lc_ok_q <= lcount_d < CNW'(NREQ);
      for (int k = 0; k < NREQ; k++) l_hot_q[k] <= lcount_d == CNW'(k);
    end
  end

  // The load set's slot writes, one decoded compare per slot: written as r_x0[lcount] <= ...
  // into the packed array, Yosys built a shift by lcount * XW (a MULT18X18D on ECP5, the
  // 12 ns critical path).
  logic load_we;
  assign load_we = !rst && req_end && req_ok;
  always_ff @(posedge clk) begin
    for (int k = 0; k < NREQ; k++) begin
      if (load_we && l_hot_q[k]) begin
        r_x0[k] <= h_x0; r_y0[k] <= h_y0;
        r_xe[k] <= h_xe; r_ye[k] <= h_ye;
        r_md[k] <= h_mode;
      end
    end
  end

  always_ff @(posedge clk) begin
    for (int k = 0; k < NREQ; k++) begin
      if (rst) c_en[k] <= 1'b0;
      else if (sof_hs) c_en[k] <= sealed && (CNW'(k) < lcount);
      if (sof_hs && sealed) begin
        c_x0[k] <= r_x0[k]; c_y0[k] <= r_y0[k];
        c_xe[k] <= r_xe[k]; c_ye[k] <= r_ye[k];
        c_md[k] <= r_md[k];
      end
    end
  end

  // signature RAM: {bank, slot, word}, four pixels per word
  logic [SRA_W-1:0] sig_raddr;
  logic [31:0]      sig_q, sig_qr;   // sig_qr: registered right after the RAM (two-clock read)
  always_ff @(posedge clk) sig_qr <= sig_q;
  tarmac_sdp_ram #(.DATA_W(32), .DEPTH(1 << SRA_W)) u_sig (
    .clk(clk), .wr_en(sig_we), .wr_addr(sig_waddr), .wr_data(s_req_tdata),
    .rd_en(1'b1), .rd_addr(sig_raddr), .rd_data(sig_q));

  // =========================================================================== capture
  logic [XW-1:0]  vx, vy, px_in, py_in;
  logic           s1_v, s1_sof, s1_last;
  logic [7:0]     s1_d;
  logic [XW-1:0]  s1_x, s1_y, rows_done;
  logic [CAP_AW-1:0] wptr [NREQ];
  logic           s2_v, s2_sof;                  // stage 2: the window flags registered
  logic [7:0]     s2_d;

  assign px_in = s_axis_tuser ? '0 : vx;
  assign py_in = s_axis_tuser ? '0 : vy;

  always_ff @(posedge clk) begin
    if (rst) begin
      vx <= '0; vy <= '0; s1_v <= 1'b0; s1_sof <= 1'b0; s1_last <= 1'b0; rows_done <= '0;
      s1_d <= '0; s1_x <= '0; s1_y <= '0;
    end else begin
      s1_v <= s_axis_tvalid && s_axis_tready;
      if (s_axis_tvalid && s_axis_tready) begin
        s1_d <= s_axis_tdata; s1_x <= px_in; s1_y <= py_in;
        s1_sof <= s_axis_tuser; s1_last <= s_axis_tlast;
        if (s_axis_tlast) begin vx <= '0; vy <= py_in + 1'b1; end
        else begin vx <= px_in + 1'b1; vy <= py_in; end
      end
      if (s1_v && s1_last) rows_done <= s1_y + 1'b1;
      if (sof_hs) rows_done <= '0;
    end
  end
  // rows_done counts rows past stage 1; their last pixel is written one clock later (stage
  // 2), still two clocks before the engine's first read of them (E_WAIT, E_SETUP, E_ISSUE)
  always_ff @(posedge clk) begin
    if (rst) begin s2_v <= 1'b0; s2_sof <= 1'b0; end
    else begin s2_v <= s1_v; s2_sof <= s1_sof; end
    s2_d <= s1_d;
  end

  logic [7:0] cap_q [NREQ];
  logic [CAP_AW-1:0] cap_raddr;

  for (genvar k = 0; k < NREQ; k++) begin : gen_slot
    logic inwin, we;
    logic [CAP_AW-1:0] wa;
    always_ff @(posedge clk) begin          // stage 1 -> 2: the window compare, registered
      inwin <= c_en[k] && (s1_x >= c_x0[k]) && (s1_x < c_xe[k])
                       && (s1_y >= c_y0[k]) && (s1_y < c_ye[k]);
    end
    assign wa = s2_sof ? '0 : wptr[k];
    assign we = s2_v && inwin;
    always_ff @(posedge clk) begin
      if (rst) wptr[k] <= '0;
      else if (s2_v) wptr[k] <= wa + CAP_AW'(inwin);
    end
    tarmac_sdp_ram_oreg #(.DATA_W(8), .DEPTH(1 << CAP_AW)) u_cap (
      .clk(clk), .wr_en(we), .wr_addr(wa), .wr_data(s2_d),
      .rd_en(1'b1), .rd_addr(cap_raddr), .out_en(1'b1), .rd_data(cap_q[k]));
  end

  // =========================================================================== engine
  typedef enum logic [3:0] {E_IDLE, E_WAIT, E_SETUP, E_ROWS, E_BPRE, E_ISSUE, E_DRAIN, E_FINISH,
                            E_SCAN, E_OUT} e_state_t;
  e_state_t e_state;

  logic [SLW-1:0]    e_slot;
  logic [XW-1:0]     e_x0, e_y0, e_xe, e_ye, cw, nxm, nym;   // nxm, nym: nx - 1, ny - 1
  logic              px_end, py_end;   // px == nx - 1, py == ny - 1, registered (see below)
  logic [1:0]        e_md;
  logic              is_br, is_zn;
  logic [XW-1:0]     px, py;
  logic [POS_AW-1:0] pidx;
  logic [CAP_AW-1:0] pbase, prow, rbase, raddr;
  logic [XW-1:0]     ci, cj;
  logic [PIW-1:0]    sidx;
  logic              cand_last, complete;
  logic              p_start;

  // w_ye: the y end of the slot that e_slot holds in E_WAIT, registered ahead so that E_WAIT's
  // "its rectangle has passed" test compares two registers (the 16-to-1 choice c_ye[e_slot]
  // in front of that compare was the critical path). e_slot changes only at the SOF handshake
  // (to slot 0 of the set that becomes active: r_ye[0], copied into c_ye[0] at the same edge)
  // and on E_OUT's last word (to e_slot + 1: w_ye takes c_ye[e_slot + 1] on every clock of
  // E_OUT, where e_slot and c_ye hold); the SOF handshake never falls in E_OUT (busy holds the
  // SOF). So w_ye == c_ye[e_slot] on every clock of E_WAIT: no clock added.
  logic [XW-1:0] w_ye;
  logic [SLW-1:0] e_slot_n;
  assign e_slot_n = e_slot + 1'b1;
  always_ff @(posedge clk) begin
    if (sof_hs) w_ye <= r_ye[0];
    else if (e_state == E_OUT) w_ye <= c_ye[e_slot_n];
  end
  assign complete  = (rows_done >= w_ye) || sof_pend;
  assign cap_raddr = raddr;
  logic [PIW+5:0] sidx_w;
  assign sidx_w    = (PIW + 6)'(sidx);
  assign is_br     = (e_md == 2'd2);
  assign is_zn     = (e_md == 2'd1);
  assign sig_raddr = {abank, e_slot, SIG_AW'(is_br ? (sidx_w >> 6) : (sidx_w >> 2))};
  // px and py change only in E_SETUP and on the E_DRAIN handshake, and at least PW*PH >= 2
  // clocks of E_ISSUE (or 3 of E_BPRE) pass before the next E_DRAIN reads the flags: a
  // registered compare is current whenever it is read (no clock added)
  always_ff @(posedge clk) begin
    px_end <= (px == nxm);
    py_end <= (py == nym);
  end
  assign cand_last = px_end && py_end;

  // pixel pipeline tags: issue (t0) -> RAM (t1) -> RAM output register (t1b) -> operands (t2)
  // -> terms (t3) -> sums
  logic       t0_v, t1_v, t1b_v, t2_v, t3_v;
  logic       t0_f, t1_f, t1b_f, t2_f, t3_f;
  logic       t0_l, t1_l, t1b_l, t2_l, t3_l;
  logic [4:0] t1_b, t1b_b;       // byte of the signature word (BRIEF: bit of the descriptor word)
  logic       t1_o, t1b_o, t2_o, t3_o;   // BRIEF: second point of a pair
  assign t0_v = (e_state == E_ISSUE);
  assign t0_f = (sidx == '0);
  // t0_l == (sidx == last index) on every clock it is read (E_ISSUE), as a register computed a
  // beat ahead: sidx is set to 0 in E_SETUP and on the E_DRAIN handshake (never the last
  // index: PN >= 2, NPT >= 64) and steps by one in E_ISSUE (last next when sidx == last - 1);
  // e_md, hence is_br, holds from E_SETUP on. The compare of sidx with the mode's last index
  // in front of aj's and the state's next values was the critical path at 4f50773.
  logic t0_lq;
  assign t0_l = t0_lq;
  always_ff @(posedge clk) begin
    if (rst) t0_lq <= 1'b0;
    else if (e_state == E_SETUP) t0_lq <= 1'b0;
    else if (e_state == E_ISSUE) t0_lq <= (sidx == (is_br ? PIW'(NPT - 2) : PIW'(PN - 2)));
    else if (e_state == E_DRAIN && p_start) t0_lq <= 1'b0;
  end

  logic [7:0]  a2, b2;
  logic [7:0]  a3, b3, d3;
  logic        d2_br, d3_br, lt3;   // BRIEF: descriptor bit, b(first point) < b(second point)
  logic [15:0] aa3, bb3, ab3;
  logic [SW-1:0] acc_sa, acc_sb, acc_sad;
  logic [QW-1:0] acc_saa, acc_sbb, acc_sab;
  logic          acc_valid;

  always_ff @(posedge clk) begin
    if (rst) begin
      t1_v <= 1'b0; t1b_v <= 1'b0; t2_v <= 1'b0; t3_v <= 1'b0; acc_valid <= 1'b0;
    end else begin
      t1_v <= t0_v; t1b_v <= t1_v; t2_v <= t1b_v; t3_v <= t2_v;
      if (t3_v && t3_l) acc_valid <= 1'b1;
      if (p_start) acc_valid <= 1'b0;
    end
    t1_f <= t0_f; t1_l <= t0_l; t1_b <= is_br ? sidx_w[5:1] : {3'b000, sidx_w[1:0]};
    t1_o <= sidx_w[0];
    t1b_f <= t1_f; t1b_l <= t1_l; t1b_b <= t1_b; t1b_o <= t1_o;
    t2_f <= t1b_f; t2_l <= t1b_l; t2_o <= t1b_o;
    a2 <= sig_qr[8 * t1b_b[1:0] +: 8];
    d2_br <= sig_qr[t1b_b];
    b2 <= cap_q[e_slot];
    t3_f <= t2_f; t3_l <= t2_l; t3_o <= t2_o;
    a3 <= a2; b3 <= b2;
    d3_br <= d2_br;
    lt3 <= (b3 < b2);   // b3: the previous point's pixel (the pair's first when t2_o)
    d3 <= (a2 > b2) ? a2 - b2 : b2 - a2;
    aa3 <= a2 * a2; bb3 <= b2 * b2; ab3 <= a2 * b2;
    if (t3_v) begin
      acc_sa  <= (t3_f ? '0 : acc_sa)  + SW'(a3);
      acc_sb  <= (t3_f ? '0 : acc_sb)  + SW'(b3);
      acc_sad <= (t3_f ? '0 : acc_sad) + (is_br ? SW'(t3_o && (lt3 != d3_br)) : SW'(d3));
      acc_saa <= (t3_f ? '0 : acc_saa) + QW'(aa3);
      acc_sbb <= (t3_f ? '0 : acc_sbb) + QW'(bb3);
      acc_sab <= (t3_f ? '0 : acc_sab) + QW'(ab3);
    end
  end

  // ---- post unit: sums -> ranking key, score RAM write, best so far
  typedef enum logic [3:0] {P_IDLE, P_MUL1, P_SUB, P_ABS, P_MUL2, P_SQRT, P_DIV, P_NEG, P_WR}
    p_state_t;
  p_state_t p_state;
  assign p_start = (e_state == E_DRAIN) && acc_valid && (p_state == P_IDLE);

  logic [ITW-1:0]    it;
  logic              c_last, c_first;
  logic [XW-1:0]     c_px, c_py;
  logic [POS_AW-1:0] c_pidx;
  logic [NQW-1:0]    sh_saa, sh_sbb, sh_sab, n_saa, n_sbb, n_sab;
  logic [LPN-1:0]    bt_n;
  logic [PSW-1:0]    sh_sa, sh_sb, p_ab, p_aa, p_bb;
  logic [SW-1:0]     bt_sa, bt_sb;
  logic              neg;
  logic [NUMW-1:0]   num, absnum;
  logic [VW-1:0]     va, vb, vb_sh;
  logic [2*VW-1:0]   va_sh, prod;
  logic [VW+3:0]     rem;
  logic [VW-1:0]     root;
  logic [DVW-1:0]    dn, dd;
  logic [13:0]       q;
  logic [14:0]       qf;
  logic signed [KW-1:0] key;
  logic              p_done;          // the last candidate of the slot has been written
  logic signed [KW-1:0] best_key;
  logic [XW-1:0]     best_px, best_py;

  logic [VW+3:0]          rem_n, trial;
  logic [14:0]            q_fin;
  localparam logic [LPN-1:0] PNV = LPN'(PN);
  assign q_fin = (dn >= dd) ? {q[13:0], 1'b1} : {q[13:0], 1'b0};
  assign rem_n = {rem[VW+1:0], prod[2*VW-1 -: 2]};
  assign trial = {2'b00, root, 2'b01};

  logic            sc_we;
  logic [POS_AW-1:0] sc_raddr;
  logic [KW-1:0]   sc_q;
  assign sc_we = (p_state == P_WR);
  tarmac_sdp_ram_oreg #(.DATA_W(KW), .DEPTH(1 << POS_AW)) u_score (
    .clk(clk), .wr_en(sc_we), .wr_addr(c_pidx), .wr_data(key),
    .rd_en(1'b1), .rd_addr(sc_raddr), .out_en(1'b1), .rd_data(sc_q));

  always_ff @(posedge clk) begin
    if (rst) begin
      p_state <= P_IDLE; p_done <= 1'b0;
    end else begin
      case (p_state)
        P_IDLE: if (p_start) begin
          c_last <= cand_last; c_first <= (pidx == '0);
          c_px <= px; c_py <= py; c_pidx <= pidx;
          sh_sa <= PSW'(acc_sa); sh_sb <= PSW'(acc_sb); bt_sa <= acc_sa; bt_sb <= acc_sb;
          sh_saa <= NQW'(acc_saa); sh_sbb <= NQW'(acc_sbb); sh_sab <= NQW'(acc_sab);
          bt_n <= PNV;
          p_ab <= '0; p_aa <= '0; p_bb <= '0; n_saa <= '0; n_sbb <= '0; n_sab <= '0;
          it <= '0;
          if (is_zn) p_state <= P_MUL1;
          else begin
            key <= -$signed(KW'(acc_sad));
            p_state <= P_WR;
          end
        end
        P_MUL1: begin   // Sa*Sb, Sa*Sa, Sb*Sb and n*Sab, n*Saa, n*Sbb, one bit a clock
          if (bt_sb[0]) p_ab <= p_ab + sh_sa;
          if (bt_sa[0]) p_aa <= p_aa + sh_sa;
          if (bt_sb[0]) p_bb <= p_bb + sh_sb;
          if (bt_n[0]) begin
            n_sab <= n_sab + sh_sab; n_saa <= n_saa + sh_saa; n_sbb <= n_sbb + sh_sbb;
          end
          sh_sa <= sh_sa << 1; sh_sb <= sh_sb << 1;
          sh_saa <= sh_saa << 1; sh_sbb <= sh_sbb << 1; sh_sab <= sh_sab << 1;
          bt_sa <= bt_sa >> 1; bt_sb <= bt_sb >> 1; bt_n <= bt_n >> 1;
          it <= it + 1'b1;
          if (it == ITW'(SW - 1)) p_state <= P_SUB;
        end
        P_SUB: begin    // modulo 2^NUMW: the true values fit (|num| <= den < 2^VW)
          num <= NUMW'(n_sab) - NUMW'(p_ab);
          va  <= VW'(NUMW'(n_saa) - NUMW'(p_aa));
          vb  <= VW'(NUMW'(n_sbb) - NUMW'(p_bb));
          p_state <= P_ABS;
        end
        P_ABS: begin
          neg    <= num[NUMW-1];
          absnum <= num[NUMW-1] ? -num : num;
          va_sh  <= (2 * VW)'(va);
          vb_sh  <= vb;
          prod   <= '0;
          it     <= '0;
          if (va == '0 || vb == '0) begin
            key <= '0;
            p_state <= P_WR;
          end else p_state <= P_MUL2;
        end
        P_MUL2: begin                               // va*vb
          if (vb_sh[0]) prod <= prod + va_sh;
          va_sh <= va_sh << 1; vb_sh <= vb_sh >> 1;
          it <= it + 1'b1;
          if (it == ITW'(VW - 1)) begin
            it <= '0; rem <= '0; root <= '0;
            p_state <= P_SQRT;
          end
        end
        P_SQRT: begin                               // floor(sqrt(prod)), two bits a clock in
          if (rem_n >= trial) begin
            rem <= rem_n - trial; root <= {root[VW-2:0], 1'b1};
          end else begin
            rem <= rem_n; root <= {root[VW-2:0], 1'b0};
          end
          prod <= prod << 2;
          it <= it + 1'b1;
          if (it == ITW'(VW - 1)) begin
            it <= '0;
            p_state <= P_DIV;
          end
        end
        P_DIV: begin                                // (|num| << 14) / den, 15 quotient bits
          if (it == '0) begin
            dn <= DVW'(absnum) << 14;
            dd <= DVW'(root) << 14;
            q  <= '0;
            it <= it + 1'b1;
          end else begin
            if (dn >= dd) begin
              dn <= dn - dd; q <= {q[12:0], 1'b1};
            end else q <= {q[12:0], 1'b0};
            dd <= dd >> 1;
            it <= it + 1'b1;
            if (it == ITW'(15)) begin
              qf <= q_fin;
              p_state <= P_NEG;
            end
          end
        end
        P_NEG: begin
          key <= neg ? -$signed(KW'(qf)) : $signed(KW'(qf));
          p_state <= P_WR;
        end
        P_WR: begin
          p_state <= P_IDLE;
          p_done  <= c_last;
        end
        default: p_state <= P_IDLE;
      endcase
      if (e_state == E_SETUP) p_done <= 1'b0;
    end
  end

  always_ff @(posedge clk) begin
    if (p_state == P_WR && (c_first || key > best_key)) begin
      best_key <= key; best_px <= c_px; best_py <= c_py;
    end
  end

  // ---- scan of the stored scores: second best outside the 3x3, the four neighbours
  logic [XW-1:0]     sx, sy, q1x, q1y, q2x, q2y;
  logic [POS_AW-1:0] sp;
  logic              s_iss, s_v, s_v2, s_v3, s_lastv, s_last_iss;
  logic              sec_v, lf_v, rt_v, up_v, dn_v;
  logic signed [KW-1:0] sec_k, lf_k, rt_k, up_k, dn_k, sk;
  logic              far, lf_h, rt_h, up_h, dn_h;   // of the word in sk (registered from q2)
  assign sc_raddr   = sp;
  assign s_iss      = (e_state == E_SCAN) && !s_lastv;
  assign s_last_iss = (sx == nxm) && (sy == nym);
  // the score RAM's output is registered once more (sk) before the second-best compare: the
  // DP16KD output through the key compare was the critical path (one more clock per request)
  always_ff @(posedge clk) begin   // best_px, best_py hold during the scan
    sk   <= $signed(sc_q);
    q2x  <= q1x; q2y <= q1y;
    far  <= (q2x > best_px + 1'b1) || (q2x + 1'b1 < best_px)
         || (q2y > best_py + 1'b1) || (q2y + 1'b1 < best_py);
    lf_h <= (q2y == best_py) && (q2x + 1'b1 == best_px);
    rt_h <= (q2y == best_py) && (q2x == best_px + 1'b1);
    up_h <= (q2x == best_px) && (q2y + 1'b1 == best_py);
    dn_h <= (q2x == best_px) && (q2y == best_py + 1'b1);
  end

  logic [2:0] oi;                                   // output word

  // ---- BRIEF test points: pair i = points 2i, 2i+1, the Harris BRIEF pairs
  // (tarmac_brief_pattern_pkg, offsets -12..12 in a 25 x 25 patch) scaled onto the PH x PW
  // patch (tarmac.models.active_search.brief_points); constants, a ROM indexed by aj
  localparam int BP = tarmac_brief_pattern_pkg::PATCH;
  localparam int BR = tarmac_brief_pattern_pkg::RADIUS;
  logic [RW-1:0]     br_r [NPT];
  logic [CLW-1:0]    br_c [NPT];
  for (genvar j = 0; j < NPT; j++) begin : gen_bpt
    localparam logic [4:0] FX = (j % 2 == 0) ? tarmac_brief_pattern_pkg::DX1[5*(j/2) +: 5]
                                             : tarmac_brief_pattern_pkg::DX2[5*(j/2) +: 5];
    localparam logic [4:0] FY = (j % 2 == 0) ? tarmac_brief_pattern_pkg::DY1[5*(j/2) +: 5]
                                             : tarmac_brief_pattern_pkg::DY2[5*(j/2) +: 5];
    localparam int DX = FX[4] ? int'(FX) - 32 : int'(FX);
    localparam int DY = FY[4] ? int'(FY) - 32 : int'(FY);
    assign br_c[j] = CLW'(((DX + BR) * PW) / BP);
    assign br_r[j] = RW'(((DY + BR) * PH) / BP);
  end
  // The table is read in two registered steps with no clock added: gr[g] holds entry
  // 16 g + aj[3:0] of every group g (a 4-input function of aj per bit, one LUT level), then
  // ar, ac take gr[aj_d >> 4] (a 16-to-1 choice of registers); aj runs one point ahead of
  // the single-step read (it is 0 on the clock before E_BPRE, 1 on E_BPRE's first), so ar, ac
  // hold point k on the same clock as before. (The 256-to-1 constant choice br_c[aj] in one
  // clock was the critical path at 2c06bd2; the step from aj's next value in b20290e put the
  // post unit's handshake in front of it.)
  localparam int NG = NPT / 16;                     // NPT = 2 NB is a multiple of 64
  logic [RW+CLW-1:0] br_rc [NPT];
  for (genvar j = 0; j < NPT; j++) begin : gen_brc
    assign br_rc[j] = {br_r[j], br_c[j]};
  end
  logic [AJW-1:0]    aj;                            // point entering the table
  logic [AJW-5:0]    aj_d;                          // its group, one clock later
  logic [NG-1:0][RW+CLW-1:0] gr;
  always_ff @(posedge clk) begin
    aj_d <= aj[AJW-1:4];
    for (int g = 0; g < NG; g++) gr[g] <= br_rc[AJW'(16 * g) | AJW'(aj[3:0])];
  end
  logic [1:0]        bp;
  logic [RW-1:0]     ar, ri;
  logic [CLW-1:0]    ac;
  logic [CAP_AW-1:0] aoff, racc;
  logic [PH-1:0][CAP_AW-1:0] rowoff;
  logic s_done;

  always_ff @(posedge clk) begin
    if (rst) begin
      e_state <= E_IDLE; busy <= 1'b0; e_slot <= '0; s_v <= 1'b0; s_v2 <= 1'b0; s_v3 <= 1'b0; s_lastv <= 1'b0;
      s_done <= 1'b0; oi <= '0;
    end else begin
      s_v <= s_iss; s_v2 <= s_v; s_v3 <= s_v2;
      q1x <= sx; q1y <= sy;      // position of the word one clock before sc_q
      if (sof_hs && (sealed ? lcount : CNW'(0)) != '0) begin
        busy <= 1'b1; e_slot <= '0;
      end
      case (e_state)
        E_IDLE: if (busy) e_state <= E_WAIT;
        E_WAIT: begin
          e_x0 <= c_x0[e_slot]; e_y0 <= c_y0[e_slot];
          e_xe <= c_xe[e_slot]; e_ye <= c_ye[e_slot];
          e_md <= c_md[e_slot];
          if (complete) e_state <= E_SETUP;
        end
        E_SETUP: begin
          cw <= e_xe - e_x0;
          nxm <= e_xe - e_x0 - XW'(PW);
          nym <= e_ye - e_y0 - XW'(PH);
          px <= '0; py <= '0; pidx <= '0;
          pbase <= '0; prow <= '0; rbase <= '0; raddr <= '0;
          ci <= '0; cj <= '0; sidx <= '0;
          ri <= '0; racc <= '0; aj <= '0;
          e_state <= is_br ? E_ROWS : E_ISSUE;
        end
        E_ROWS: begin                          // BRIEF: row offsets r * cw of the capture
          for (int r = 0; r < PH; r++) if (ri == RW'(r)) rowoff[r] <= racc;  // decoded (see r_x0)
          racc <= racc + CAP_AW'(cw);
          ri <= ri + 1'b1;
          // aj was 0 since E_SETUP: point 0 enters the table on this clock
          if (ri == RW'(PH - 1)) begin aj <= AJW'(1); bp <= '0; e_state <= E_BPRE; end
        end
        E_BPRE: begin                          // BRIEF: fill the address pipeline (3 clocks)
          bp <= bp + 1'b1;
          if (bp == 2'd2) e_state <= E_ISSUE;
        end
        E_ISSUE: begin
          sidx <= sidx + 1'b1;
          if (ci == XW'(PW - 1)) begin
            ci <= '0; cj <= cj + 1'b1;
            rbase <= rbase + CAP_AW'(cw);
            raddr <= rbase + CAP_AW'(cw);
          end else begin
            ci <= ci + 1'b1;
            raddr <= raddr + 1'b1;
          end
          if (t0_l) e_state <= E_DRAIN;
        end
        E_DRAIN: if (p_start) begin
          pidx <= pidx + 1'b1;
          sidx <= '0; ci <= '0; cj <= '0;
          if (px_end) begin
            px <= '0; py <= py + 1'b1;
            prow <= prow + CAP_AW'(cw);
            pbase <= prow + CAP_AW'(cw); rbase <= prow + CAP_AW'(cw); raddr <= prow + CAP_AW'(cw);
          end else begin
            px <= px + 1'b1;
            pbase <= pbase + 1'b1; rbase <= pbase + 1'b1; raddr <= pbase + 1'b1;
          end
          aj <= AJW'(1); bp <= '0;   // aj is 0 in E_DRAIN (below): point 0 entered the table
          e_state <= cand_last ? E_FINISH : (is_br ? E_BPRE : E_ISSUE);
        end
        E_FINISH: if (p_state == P_IDLE && p_done) begin
          sp <= '0; sx <= '0; sy <= '0; s_lastv <= 1'b0; s_done <= 1'b0;
          sec_v <= 1'b0; lf_v <= 1'b0; rt_v <= 1'b0; up_v <= 1'b0; dn_v <= 1'b0;
          e_state <= E_SCAN;
        end
        E_SCAN: begin
          if (s_iss) begin
            sp <= sp + 1'b1;
            if (sx == nxm) begin sx <= '0; sy <= sy + 1'b1; end
            else sx <= sx + 1'b1;
            if (s_last_iss) s_lastv <= 1'b1;
          end
          if (s_v3) begin
            if (far && (!sec_v || sk > sec_k)) begin sec_v <= 1'b1; sec_k <= sk; end
            if (lf_h) begin lf_v <= 1'b1; lf_k <= sk; end
            if (rt_h) begin rt_v <= 1'b1; rt_k <= sk; end
            if (up_h) begin up_v <= 1'b1; up_k <= sk; end
            if (dn_h) begin dn_v <= 1'b1; dn_k <= sk; end
          end
          if (s_lastv && !s_v && !s_v2 && !s_v3) begin
            oi <= '0;
            e_state <= E_OUT;
          end
        end
        E_OUT: if (m_axis_tready) begin
          oi <= oi + 1'b1;
          if (oi == 3'd7) begin
            if (CNW'(e_slot) + 1'b1 == acount) begin
              busy <= 1'b0;
              e_state <= E_IDLE;
            end else begin
              e_slot <= e_slot + 1'b1;
              e_state <= E_WAIT;
            end
          end
        end
        default: e_state <= E_IDLE;
      endcase
      // BRIEF address generator: point aj -> gr -> (row, column) -> row offset + column -> address
      if (e_state == E_BPRE || e_state == E_ISSUE) begin
        if (aj != AJW'(NPT - 1)) aj <= aj + 1'b1;
        if (e_state == E_ISSUE && t0_l) aj <= '0;   // the last point left the table long ago
        {ar, ac} <= gr[aj_d];
        aoff <= rowoff[ar] + CAP_AW'(ac);
        if (is_br) raddr <= pbase + aoff;
      end
    end
  end

  // ---- result packet
  function automatic logic [31:0] score32(input logic signed [KW-1:0] k, input logic v,
                                          input logic md);
    logic signed [KW-1:0] sv;
    sv = md ? k : -k;
    score32 = v ? {{(32 - KW){sv[KW-1]}}, sv} : 32'd0;
  endfunction

  logic [XW-1:0] bx_abs, by_abs;
  assign bx_abs = e_x0 + best_px;
  assign by_abs = e_y0 + best_py;

  always_comb begin
    case (oi)
      3'd0: m_axis_tdata = {11'd0, dn_v, up_v, rt_v, lf_v, sec_v, 6'd0, e_md, W8'(e_slot)};
      3'd1: m_axis_tdata = {W16'(by_abs), W16'(bx_abs)};
      3'd2: m_axis_tdata = score32(best_key, 1'b1, is_zn);
      3'd3: m_axis_tdata = score32(sec_k, sec_v, is_zn);
      3'd4: m_axis_tdata = score32(lf_k, lf_v, is_zn);
      3'd5: m_axis_tdata = score32(rt_k, rt_v, is_zn);
      3'd6: m_axis_tdata = score32(up_k, up_v, is_zn);
      default: m_axis_tdata = score32(dn_k, dn_v, is_zn);
    endcase
  end
  assign m_axis_tvalid = (e_state == E_OUT);
  assign m_axis_tlast  = (oi == 3'd7);
  assign status_busy   = busy;

  // unused bits
  logic unused;
  assign unused = ^{bank_act, s_req_tdata[30:2], sidx_w[PIW+5:6], s_done, e_ye, cw[XW-1], rem[VW+3:VW+2]};

endmodule

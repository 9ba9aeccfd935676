// SPDX-License-Identifier: Apache-2.0
// CLAHE LUT build: sweeps the tile histograms of the frame just received during vertical
// blanking and writes the LUTs of the next frame (thesis §4.2.2.2, steps 1-5).
//
// Per tile of n pixels (tiles in raster order; widths and rounding as docs/cores/clahe.md):
//   set-up  beta = max(1, (n*clip) >> 18) (eq. 2.16, clip in Q8.8), thr = n >> 12,
//           divider: R = (255 << 24) / n (runs during pass A)
//   pass A  read the 1024 bins: E = sum max(h - beta, 0), nb = #{h < beta},
//           spread = #{h > thr} (flat-frame detection)
//   divide  incr = E / nb (0 when nb = 0): the single redistribution step of §2.6.1
//   pass B  read bin and old LUT entry, h' = min(h + incr, beta) (beta where h >= beta: the
//           second excess is dropped), cdf += h', lut = (cdf*R + 2^23) >> 24 (cdf_min = 0),
//           optional blend with the old entry, write the LUT to the inactive page and
//           zero the bin (step 5)
// At the end: commit (swap pages) unless the frame is flat. A clear-only mode zeroes every
// histogram word (after reset, a malformed frame or a frame whose histograms were dirty).
// An cancel (a start of frame arriving while busy) stops at once: nothing is committed.
module tarmac_clahe_build #(
  parameter int TILE_W  = 256,  // tile width (power of two)
  parameter int TILE_H  = 256,  // tile height (power of two)
  parameter int MAX_NTX = 4,    // tiles per row at MAX_W
  parameter int MAX_NTY = 3,    // tiles per column at MAX_H
  parameter int HX      = 2,    // LUT bank layout: tiles of one parity per row, ceil(MAX_NTX/2)
  parameter int HY      = 2,    // ceil(MAX_NTY/2)
  parameter int CNT_W   = 17,   // histogram counter width
  parameter int HADDR_W = 14,   // histogram RAM address width
  parameter int LADDR_W = 13    // LUT bank address width
) (
  input  logic               clk,
  input  logic               rst,
  input  logic               start,        // build the LUTs of the frame that just ended
  input  logic               start_clear,  // zero every histogram word instead
  input  logic               cancel,       // a start of frame while busy: stop, commit nothing
  input  logic [15:0]        f_w,          // the frame's settings (stable until its next SOF)
  input  logic [15:0]        f_h,
  input  logic [15:0]        f_clip,
  input  logic [2:0]         f_smooth,
  input  logic [10:0]        f_flat,
  input  logic [15:0]        f_ntx,
  input  logic [15:0]        f_nty,
  input  logic               smooth_ok,    // the old LUTs have this frame's grid and shift
  input  logic               pipe_empty,   // the pixel path does not use the LUT read ports
  input  logic               active_page,  // page the pixels read (the build writes the other)
  output logic               h_rd_en,
  output logic [HADDR_W-1:0] h_rd_addr,
  input  logic [CNT_W-1:0]   h_rd_data,    // the word three clocks after the read
  output logic               h_wr_en,
  output logic [HADDR_W-1:0] h_wr_addr,
  output logic               l_own,        // the build drives the LUT read ports
  output logic [1:0]         l_bank,       // bank of the current tile (read and write)
  output logic               l_rd_en,
  output logic [LADDR_W-1:0] l_rd_addr,
  input  logic [31:0]        l_rd_data,    // the four banks' words two clocks after the read, bank b in [8b+7:8b]
  output logic               l_wr_en,
  output logic [LADDR_W-1:0] l_wr_addr,
  output logic [7:0]         l_wr_data,
  output logic               busy_next,    // the build is busy (not idle) at the next clock
  output logic               done,         // pulse: a build or clear finished (not canceled)
  output logic               commit,       // pulse with done: swap LUT pages
  output logic               flat          // pulse with done: flat frame, LUTs kept
);

  localparam int Bins    = 1024;
  localparam int NTiles  = MAX_NTX * MAX_NTY;
  localparam int RFrac   = 24;
  localparam int PreWait = 3;   // lets the last pixels' histogram writes land first
  localparam int ATail   = 4;   // read latency of the histogram words (RAM, its output register,
                                // mux register) and the registered excess and counts
  localparam int BTail   = 12;  // pass B pipeline depth after the last read (write at b10)

  typedef enum logic [3:0] {
    S_IDLE, S_PRE, S_CLEAR, S_INIT, S_NT, S_BETA, S_BETA2, S_PASSA, S_ATAIL, S_DIVR, S_DIV,
    S_DRAIN, S_PASSB, S_BTAIL, S_NEXT, S_FINISH
  } state_e;

  state_e           state_q;
  logic             clear_mode_q;
  logic [3:0]       wait_q;
  logic [15:0]      tx_q, ty_q;
  // The grid's last tile index and the last tile's size, registered from the frame's
  // settings (stable from its SOF; the build reads them PreWait clocks after its start at
  // the earliest): the subtract-compare into the state register was the ECP5 critical path.
  logic [15:0]      ntx_m1_q, nty_m1_q;
  logic [16:0]      wlast_q, hlast_q;
  always_ff @(posedge clk) begin
    ntx_m1_q <= f_ntx - 16'd1;
    nty_m1_q <= f_nty - 16'd1;
    wlast_q  <= 17'(f_w - 16'((f_ntx - 16'd1) * 16'(TILE_W)));
    hlast_q  <= 17'(f_h - 16'((f_nty - 16'd1) * 16'(TILE_H)));
  end
  logic [10:0]      i_q;
  logic [HADDR_W-1:0] ca_q;
  logic [16:0]      wt_q, ht_q;
  logic [16:0]      n_q;
  logic [CNT_W-1:0] beta_q;
  logic [16:0]      thr_q;
  logic [CNT_W-1:0] e_q;
  logic [10:0]      nb_q, s_q, fs_q;
  logic [31:0]      r_q;
  logic [CNT_W-1:0] incr_q;
  logic             a_v1_q, a_v2_q, a_v_q, a_v4_q;
  // pass A: one bin's share, registered before the sums (the compare, the subtraction and
  // the accumulator in one clock were two carry chains deep, like the clip)
  logic [CNT_W-1:0] ex4_q;      // max(h - beta, 0)
  logic             lt4_q;      // h < beta
  logic             sg4_q;      // h > thr
  logic [14:0]      nclip_q;    // (n*clip) >> 18
  // pass B pipeline
  logic             b0_v_q, b1_v_q, b2_v_q, b3_v_q, b4_v_q, b5_v_q, b6_v_q, b7_v_q, b8_v_q, b9_v_q,
                    b10_v_q;
  logic [9:0]       b0_i_q, b1_i_q, b2_i_q, b3_i_q, b4_i_q, b5_i_q, b6_i_q, b7_i_q, b8_i_q,
                    b9_i_q;
  logic [CNT_W-1:0] clip3_q, cdf_q;
  logic [7:0]       old2_q, old3_q, old4_q, old5_q, old6_q;
  logic [47:0]      plo_q, phi_q;

  // divider
  logic             div_start, div_busy, div_done;
  logic [31:0]      div_num, div_quo;
  logic [16:0]      div_den;

  tarmac_clahe_div #(.NUM_W(32), .DEN_W(17)) u_div (
    .clk   (clk),
    .rst   (rst || cancel),
    .start (div_start),
    .num   (div_num),
    .den   (div_den),
    .busy  (div_busy),
    .done  (div_done),
    .quo   (div_quo)
  );

  // Tile geometry and addresses (tile index t = ty*MAX_NTX + tx; LUT bank by parity).
  // The bases are registered at S_INIT (the tile and the active page hold until the tile is
  // done): the products and sums stay off the block RAM address paths.
  localparam int PageWords = HX * HY * Bins;
  logic [HADDR_W-1:0] tile_base;
  logic [LADDR_W-1:0] lut_rd_base, lut_wr_base;
  always_ff @(posedge clk) begin
    if (state_q == S_INIT) begin
      tile_base   <= HADDR_W'((32'(ty_q) * 32'(MAX_NTX) + 32'(tx_q)) * 32'(Bins));
      lut_rd_base <= LADDR_W'(32'(active_page) * 32'(PageWords)
                              + (32'(ty_q >> 1) * 32'(HX) + 32'(tx_q >> 1)) * 32'(Bins));
      lut_wr_base <= LADDR_W'(32'(!active_page) * 32'(PageWords)
                              + (32'(ty_q >> 1) * 32'(HX) + 32'(tx_q >> 1)) * 32'(Bins));
    end
  end
  assign l_bank = {ty_q[0], tx_q[0]};

  // Pass A data path
  logic [CNT_W-1:0] h_a;
  assign h_a = h_rd_data;

  // Pass B data path. h' = min(h + incr, beta), beta where h >= beta. The sum and the
  // compare run side by side from the bin word: h + incr > beta is h > beta - incr, a
  // threshold fixed per tile (bmi_q, registered after the divide; always true when
  // incr > beta: big_q), and it covers h >= beta too (h = beta with incr = 0 gives
  // h + incr = beta either way). Summing first and comparing the sum was the ECP5 critical
  // path (two carry chains, 7.1 ns, 140 MHz).
  logic [CNT_W-1:0] clipped;
  logic [CNT_W-1:0] raised;
  logic [CNT_W-1:0] bmi_q;       // beta - incr (when incr <= beta)
  logic             big_q;       // incr > beta: every bin clips
  logic [7:0]       old1;
  assign raised  = h_rd_data + incr_q;  // used only where it is <= beta
  assign clipped = (big_q || h_rd_data > bmi_q) ? beta_q : raised;
  assign old1    = l_rd_data[8*l_bank +: 8];

  /* verilator lint_off UNUSEDSIGNAL */  // the fraction below 2^24 and the zero top bits
  logic [48:0] psum;
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]  raw3;
  assign psum = {1'b0, phi_q} + {1'b0, plo_q} + 49'(1 << (RFrac - 1));
  assign raw3 = psum[RFrac +: 8];  // registered in raw6_q

  // Temporal smoothing: move the old entry towards the new one by max(1, (|d| + 2^(k-1)) >> k)
  // (a plain (old*(2^k - 1) + new) >> k would stall up to 2^(k-1) levels short).
  // Four stages (b6: |d|, b7: |d| + 2^(k-1), b8: >> k and max(1, .), b9: old +- step) and a
  // registered write (b10). In one clock this chain was the ECP5 critical path (87.7 MHz);
  // with the rounding add and the variable shift in one stage (b7), from the frame's
  // f_smooth, it was again (7.4 ns, 134.8 MHz), so the shift and its constant come from
  // registers (k and 2^(k-1): f_smooth is stable during a build) and the add has its stage.
  logic signed [8:0] sm_d;
  logic [7:0]        sm_mag;
  /* verilator lint_off UNUSEDSIGNAL */  // after >> k the step fits 8 bits
  logic [8:0]        sm_round;
  /* verilator lint_on UNUSEDSIGNAL */
  logic [7:0]        sm_step;
  logic [7:0]        blended;
  logic [7:0]        raw6_q, raw7_q, old7_q, mag7_q, raw8_q, old8_q, raw9_q, old9_q, step9_q;
  logic [8:0]        sum8_q;     // |d| + 2^(k-1)
  logic              nz8_q;      // d != 0
  logic              neg7_q, neg8_q, neg9_q;
  logic [2:0]        k_q;        // f_smooth, registered
  logic [7:0]        half_q;     // 2^(k-1) (0 for k = 0)
  logic              bypass_q;   // no smoothing for this build (f_smooth = 0 or no old LUTs)
  logic [LADDR_W-1:0] l_wr_addr_q;
  logic [7:0]        l_wr_data_q;
  assign sm_d     = $signed({1'b0, raw6_q}) - $signed({1'b0, old6_q});
  assign sm_mag   = sm_d[8] ? 8'(-sm_d) : sm_d[7:0];
  assign sm_round = sum8_q >> k_q;
  assign sm_step  = (sm_round[7:0] == 8'd0 && nz8_q) ? 8'd1 : sm_round[7:0];
  assign blended  = bypass_q ? raw9_q : (neg9_q ? old9_q - step9_q : old9_q + step9_q);

  always_ff @(posedge clk) begin
    bypass_q <= (f_smooth == 3'd0 || !smooth_ok);  // both stable during a build
    k_q      <= f_smooth;
    half_q   <= 8'((9'd1 << f_smooth) >> 1);
    raw6_q   <= raw3;
    raw7_q   <= raw6_q;
    old7_q   <= old6_q;
    mag7_q   <= sm_mag;
    neg7_q   <= sm_d[8];
    raw8_q   <= raw7_q;
    old8_q   <= old7_q;
    sum8_q   <= 9'(mag7_q) + 9'(half_q);
    nz8_q    <= (mag7_q != 8'd0);
    neg8_q   <= neg7_q;
    raw9_q   <= raw8_q;
    old9_q   <= old8_q;
    step9_q  <= sm_step;
    neg9_q   <= neg8_q;
    l_wr_data_q <= blended;
    l_wr_addr_q <= lut_wr_base + LADDR_W'(b9_i_q);
  end

  always_comb begin
    h_rd_en   = 1'b0;
    h_rd_addr = tile_base + HADDR_W'(i_q[9:0]);
    h_wr_en   = 1'b0;
    h_wr_addr = tile_base + HADDR_W'(b2_i_q);
    l_own     = (state_q == S_PASSB) || (state_q == S_BTAIL);
    l_rd_en   = 1'b0;
    l_rd_addr = lut_rd_base + LADDR_W'(i_q[9:0]);
    l_wr_en   = 1'b0;
    l_wr_addr = l_wr_addr_q;
    l_wr_data = l_wr_data_q;
    div_start = 1'b0;
    div_num   = 32'(255) << RFrac;
    div_den   = n_q;
    unique case (state_q)
      S_CLEAR: begin
        h_wr_en   = 1'b1;
        h_wr_addr = ca_q;
      end
      S_BETA:  div_start = 1'b1;
      S_PASSA: h_rd_en = 1'b1;
      S_DIVR: begin
        div_start = !div_busy;
        div_num   = 32'(e_q);
        div_den   = 17'(nb_q);
      end
      S_PASSB: begin
        h_rd_en = 1'b1;
        l_rd_en = 1'b1;
      end
      default: ;
    endcase
    if (b2_v_q) h_wr_en = 1'b1;  // zero the bin whose word is here (step 5)
    if (b10_v_q) l_wr_en = 1'b1;
    if (cancel) begin
      h_wr_en = 1'b0;
      l_wr_en = 1'b0;
    end
  end

  always_ff @(posedge clk) begin
    if (rst || cancel) begin
      state_q <= S_IDLE;
      a_v1_q  <= 1'b0;
      a_v2_q  <= 1'b0;
      a_v_q   <= 1'b0;
      a_v4_q  <= 1'b0;
      b0_v_q  <= 1'b0;
      b1_v_q  <= 1'b0;
      b2_v_q  <= 1'b0;
      b3_v_q  <= 1'b0;
      b4_v_q  <= 1'b0;
      b5_v_q  <= 1'b0;
      b6_v_q  <= 1'b0;
      b7_v_q  <= 1'b0;
      b8_v_q  <= 1'b0;
      b9_v_q  <= 1'b0;
      b10_v_q <= 1'b0;
    end else begin
      a_v1_q <= (state_q == S_PASSA);
      a_v2_q <= a_v1_q;
      a_v_q  <= a_v2_q;
      a_v4_q <= a_v_q;
      b0_v_q <= (state_q == S_PASSB);
      b1_v_q <= b0_v_q;
      b2_v_q <= b1_v_q;
      b3_v_q <= b2_v_q;
      b4_v_q <= b3_v_q;
      b5_v_q <= b4_v_q;
      b6_v_q <= b5_v_q;
      b7_v_q <= b6_v_q;
      b8_v_q <= b7_v_q;
      b9_v_q <= b8_v_q;
      b10_v_q <= b9_v_q;
      unique case (state_q)
        S_IDLE: begin
          if (start || start_clear) begin
            state_q      <= S_PRE;
            clear_mode_q <= start_clear;
            wait_q       <= 4'(PreWait - 1);
            tx_q         <= '0;
            ty_q         <= '0;
            ca_q         <= '0;
            fs_q         <= '0;
          end
        end
        S_PRE: begin
          wait_q <= wait_q - 1'b1;
          if (wait_q == 4'd0) state_q <= clear_mode_q ? S_CLEAR : S_INIT;
        end
        S_CLEAR: begin
          ca_q <= ca_q + 1'b1;
          if (ca_q == HADDR_W'(NTiles * Bins - 1)) state_q <= S_FINISH;
        end
        S_INIT: begin
          wt_q    <= (tx_q == ntx_m1_q) ? wlast_q : 17'(TILE_W);
          ht_q    <= (ty_q == nty_m1_q) ? hlast_q : 17'(TILE_H);
          state_q <= S_NT;
        end
        S_NT: begin
          n_q     <= 17'(wt_q * ht_q);
          state_q <= S_BETA;
        end
        S_BETA: begin
          nclip_q <= 15'((33'(n_q) * 33'(f_clip)) >> 18);
          thr_q   <= n_q >> 12;
          state_q <= S_BETA2;
        end
        S_BETA2: begin
          beta_q  <= (nclip_q == 15'd0) ? CNT_W'(1) : CNT_W'(nclip_q);
          e_q     <= '0;
          nb_q    <= '0;
          s_q     <= '0;
          i_q     <= '0;
          state_q <= S_PASSA;
        end
        S_PASSA: begin
          i_q <= i_q + 1'b1;
          if (i_q == 11'(Bins - 1)) begin
            state_q <= S_ATAIL;
            wait_q  <= 4'(ATail - 1);
          end
        end
        S_ATAIL: begin
          wait_q <= wait_q - 1'b1;
          if (wait_q == 4'd0) state_q <= S_DIVR;
        end
        S_DIVR: begin
          if (!div_busy) begin
            r_q     <= div_quo;
            state_q <= S_DIV;
            if (s_q > fs_q) fs_q <= s_q;
          end
        end
        S_DIV: begin
          if (div_done) begin
            incr_q  <= (nb_q == 11'd0) ? '0 : CNT_W'(div_quo);
            state_q <= S_DRAIN;
          end
        end
        S_DRAIN: begin
          i_q   <= '0;  // cdf_q clears in the pass B data pipeline below (one driver)
          bmi_q <= beta_q - incr_q;
          big_q <= (incr_q > beta_q);
          if (pipe_empty) state_q <= S_PASSB;
        end
        S_PASSB: begin
          i_q <= i_q + 1'b1;
          if (i_q == 11'(Bins - 1)) begin
            state_q <= S_BTAIL;
            wait_q  <= 4'(BTail - 1);
          end
        end
        S_BTAIL: begin
          wait_q <= wait_q - 1'b1;
          if (wait_q == 4'd0) state_q <= S_NEXT;
        end
        S_NEXT: begin
          if (tx_q == ntx_m1_q) begin
            tx_q <= '0;
            ty_q <= ty_q + 16'd1;
            state_q <= (ty_q == nty_m1_q) ? S_FINISH : S_INIT;
          end else begin
            tx_q    <= tx_q + 16'd1;
            state_q <= S_INIT;
          end
        end
        S_FINISH: state_q <= S_IDLE;
        default:  state_q <= S_IDLE;
      endcase
      // pass A accumulation (the shares of the word registered one clock earlier)
      if (a_v4_q) begin
        e_q <= e_q + ex4_q;
        if (lt4_q) nb_q <= nb_q + 11'd1;
        if (sg4_q) s_q <= s_q + 11'd1;
      end
    end
  end

  // Pass A shares (no reset: qualified by a_v4_q).
  always_ff @(posedge clk) begin
    ex4_q <= (h_a > beta_q) ? h_a - beta_q : '0;
    lt4_q <= (h_a < beta_q);
    sg4_q <= (17'(h_a) > thr_q);
  end

  // Pass B data pipeline (no reset: qualified by the b*_v_q bits).
  always_ff @(posedge clk) begin
    b0_i_q <= i_q[9:0];
    b1_i_q <= b0_i_q;
    b2_i_q <= b1_i_q;
    b3_i_q <= b2_i_q;
    b4_i_q <= b3_i_q;
    b5_i_q <= b4_i_q;
    b6_i_q <= b5_i_q;
    b7_i_q <= b6_i_q;
    b8_i_q <= b7_i_q;
    b9_i_q <= b8_i_q;
    // b1: the old LUT entry (old1); b2: the bin; b3: the clipped bin (registered apart from
    // the cdf adder: two carry chains and a compare in one clock were too slow for 150 MHz
    // on ECP5); b4: cdf; b5: cdf*R; b6: LUT entry
    clip3_q <= clipped;
    if (state_q == S_DRAIN) cdf_q <= '0;  // before pass B's first bin (b3_v_q is low here)
    else if (b3_v_q) cdf_q <= cdf_q + clip3_q;
    old2_q <= old1;
    old3_q <= old2_q;
    old4_q <= old3_q;
    old5_q <= old4_q;
    old6_q <= old5_q;
    // cdf*R split in two 16-bit halves of R (two narrower multipliers, registered)
    plo_q  <= 48'(cdf_q) * 48'(r_q[15:0]);
    phi_q  <= (48'(cdf_q) * 48'(r_q[31:16])) << 16;
  end

  // Busy means state_q != S_IDLE; the caller keeps it as a register, so it gets the next
  // value, from the state register's update: reset or cancel -> idle; idle leaves on a start;
  // finish returns to idle; every other state (all 16 codes are states) goes to a busy one.
  assign busy_next = !(rst || cancel)
                     && ((state_q == S_IDLE) ? (start || start_clear) : (state_q != S_FINISH));
  assign done   = (state_q == S_FINISH) && !cancel;
  assign commit = done && !clear_mode_q && !(f_flat != 11'd0 && fs_q < f_flat);
  assign flat   = done && !clear_mode_q && (f_flat != 11'd0 && fs_q < f_flat);

endmodule

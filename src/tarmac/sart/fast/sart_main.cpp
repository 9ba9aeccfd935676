// SPDX-License-Identifier: Apache-2.0
// Fast path of the SART top: a compiled Verilator harness (no cocotb) that streams frames from
// files through tarmac_sart_top and writes its outputs to files. The top sits in the wrapper
// sart_fast_tb.sv, whose registers drive its inputs: tb_step below, called by the wrapper once
// a clock at the rising edge, takes the edge's handshakes and outputs and sets the next
// clock's inputs.
//
//   sart_fast DIR W H N [STALL_PERMILLE SEED TAPS]
// DIR holds ir.bin (N*H*W uint16), vis.bin (N*H*W*3 uint8 RGB), ir_table.bin and
// vis_table.bin (H*W uint32, one table sent once per frame), regs.bin (per frame: uint32 count
// then count (address, data) pairs, written through AXI4-Lite while the IR camera waits before
// that frame). Writes display.bin (N*H*W*3 uint8) and points.bin (uint64 words; bit 0 of
// flags.bin per word: tuser, bit 1: tlast), and prints one line: cycles, seconds, cycles/s;
// on stderr "frame K" as the K-th display frame is out (errors go there too).
// With STALL_PERMILLE > 0 every input idles and every output refuses with that probability.
// status.bin: status_err (uint32) after each display frame's last beat. With TAPS = 1 also
// ir8.bin (CLAHE out), ir_reg.bin (IR remap out), vis_reg.bin (visible remap out, RGB): the
// handshakes of the top's internal streams (the wrapper reads them by hierarchical name). contour.bin:
// the Sobel contour stream m_cnt_axis (N*H*W uint8, as the top emits it). With req.bin in DIR
// (the active search request sets, one per frame: uint32 count then count (word, tlast)
// pairs; every frame needs a set, as the sets go out back to back and each becomes active at
// the next visible SOF after its last request is taken) the request words are streamed on
// s_req_axis; results.bin: the m_res_axis words (uint32), res_last.bin: their tlast bytes.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "Vtarmac_sart_fast_tb.h"
#include "Vtarmac_sart_fast_tb__Dpi.h"
#include "Vtarmac_sart_fast_tb___024root.h"
#include "verilated.h"

// The main loop calls the generated scheduler (Vtarmac_sart_fast_tb___024root___eval, the body
// of eval()) directly: eval() adds a clean-up of dynamic objects and a flush of the threads'
// message queue (a mutex) on every call, about 400 instructions a clock, and this design has
// neither (no class objects, one thread; reset and the first call still go through eval(),
// which also runs the initial blocks). A Verilator that renames the function fails at link
// time, not silently.
void Vtarmac_sart_fast_tb___024root___eval(Vtarmac_sart_fast_tb___024root *vlSelf);

template <typename T>
static std::vector<T> load(const std::string &path, size_t n) {
  std::vector<T> v(n);
  FILE *f = std::fopen(path.c_str(), "rb");
  if (!f || std::fread(v.data(), sizeof(T), n, f) != n) {
    std::fprintf(stderr, "sart_fast: cannot read %zu words from %s\n", n, path.c_str());
    std::exit(2);
  }
  std::fclose(f);
  return v;
}

// bits of tb_step's `seen` (what the wrapper packs, sart_fast_tb.sv) and of its `drive`
enum : uint32_t {
  SEEN_IR_RDY = 1u << 0, SEEN_VIS_RDY = 1u << 1, SEEN_IRC_RDY = 1u << 2, SEEN_VISC_RDY = 1u << 3,
  SEEN_REQ_RDY = 1u << 4, SEEN_M_VALID = 1u << 7, SEEN_P_VALID = 1u << 8, SEEN_P_USER = 1u << 9,
  SEEN_P_LAST = 1u << 10, SEEN_C_VALID = 1u << 11, SEEN_R_VALID = 1u << 12, SEEN_R_LAST = 1u << 13,
  SEEN_AWREADY = 1u << 14, SEEN_WREADY = 1u << 15, SEEN_BVALID = 1u << 16, SEEN_TAP_CE = 1u << 17,
  SEEN_TAP_RI = 1u << 18, SEEN_TAP_RV = 1u << 19,
};
enum : uint32_t {
  DRIVE_IR_VALID = 1u << 0, DRIVE_IR_USER = 1u << 1, DRIVE_IR_LAST = 1u << 2,
  DRIVE_VIS_VALID = 1u << 3, DRIVE_VIS_USER = 1u << 4, DRIVE_VIS_LAST = 1u << 5,
  DRIVE_IRC_VALID = 1u << 6, DRIVE_IRC_USER = 1u << 7, DRIVE_VISC_VALID = 1u << 8,
  DRIVE_VISC_USER = 1u << 9, DRIVE_REQ_VALID = 1u << 10, DRIVE_REQ_LAST = 1u << 11,
  DRIVE_M_READY = 1u << 12, DRIVE_P_READY = 1u << 13, DRIVE_C_READY = 1u << 14,
  DRIVE_R_READY = 1u << 15, DRIVE_AWVALID = 1u << 16, DRIVE_WVALID = 1u << 17, DRIVE_BREADY = 1u << 18,
};

// Everything the harness knows between two edges: the inputs, the outputs so far, the words
// sent on each input, the AXI4-Lite write under way, what it drives this clock.
static struct Harness {
  size_t W = 0, H = 0, N = 0, P = 0;
  unsigned stall = 0;
  std::mt19937 rng{1};
  bool taps = false;
  std::vector<uint16_t> ir;
  std::vector<uint8_t> vis;
  std::vector<uint32_t> irt, vist;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> regs;  // per frame (address, data)
  std::vector<std::pair<uint32_t, uint32_t>> req;                 // request words (data, tlast)
  size_t n_req = 0;                                               // requests (their tlast words)
  // outputs
  std::vector<uint8_t> disp, cnt, flags, res_last, t_ir8, t_ir_reg, t_vis_reg;
  std::vector<uint64_t> pts;
  std::vector<uint32_t> status, res;
  size_t n_out = 0, p_out = 0, n_res = 0;
  uint32_t err = 0;
  // inputs: words sent on each, a beat on offer (it stays until taken: a new stall decision
  // only when idle), the register writes of the next IR frame (index into regs[frame], phase)
  size_t k_ir = 0, k_vis = 0, k_irc = 0, k_visc = 0, k_req = 0;
  // the same, as positions: pixel in the frame (p_*) and column (x_*), no division a clock
  size_t p_ir = 0, x_ir = 0, p_vis = 0, x_vis = 0, p_irc = 0, p_visc = 0;
  bool v_ir = false, v_vis = false, v_irc = false, v_visc = false, v_req = false;
  size_t reg_frame = 0, reg_i = 0;
  bool aw_done = false, w_done = false, b_wait = false;
  uint32_t drive = 0;  // this clock's drive word (all 0 after reset: nothing offered, nothing taken)
  uint64_t cycle = 0, last_progress = 0, drain = 0;
  int fail = 0;  // exit code when the run cannot go on (a message is printed)
  bool done = false;

  bool stalled() { return stall && (rng() % 1000) < stall; }
} tb;

// One rising edge: `seen` and the data are the values just before it.
void tb_step(uint32_t seen, uint32_t m_data, unsigned long long p_data, uint32_t c_data, uint32_t r_data,
             uint32_t err, uint32_t tap_ir8, uint32_t tap_ir, uint32_t tap_vis, uint32_t *drive,
             uint32_t *ir_data, uint32_t *vis_data, uint32_t *irc_data, uint32_t *visc_data,
             uint32_t *req_data, uint32_t *axil_addr, uint32_t *axil_wdata) {
  Harness &t = tb;
  const uint32_t d = t.drive;
  const size_t NP = t.N * t.P;
  t.err = err;
  // ---- this edge's handshakes and output beats
  if ((seen & SEEN_M_VALID) && (d & DRIVE_M_READY)) {
    t.disp.push_back(m_data & 0xFF); t.disp.push_back((m_data >> 8) & 0xFF);
    t.disp.push_back((m_data >> 16) & 0xFF);
    t.n_out++;
    t.last_progress = t.cycle;
    if (++t.p_out == t.P) {
      t.p_out = 0;
      t.status.push_back(err);
      std::fprintf(stderr, "frame %zu\n", t.n_out / t.P);  // progress (SartHost reads it)
    }
  }
  if (t.taps) {
    if (seen & SEEN_TAP_CE) t.t_ir8.push_back(tap_ir8);
    if (seen & SEEN_TAP_RI) t.t_ir_reg.push_back(tap_ir);
    if (seen & SEEN_TAP_RV) {
      t.t_vis_reg.push_back(tap_vis & 0xFF); t.t_vis_reg.push_back((tap_vis >> 8) & 0xFF);
      t.t_vis_reg.push_back((tap_vis >> 16) & 0xFF);
    }
  }
  if ((seen & SEEN_P_VALID) && (d & DRIVE_P_READY)) {
    t.pts.push_back(p_data);
    t.flags.push_back(((seen & SEEN_P_USER) ? 1 : 0) | ((seen & SEEN_P_LAST) ? 2 : 0));
  }
  if ((seen & SEEN_C_VALID) && (d & DRIVE_C_READY)) t.cnt.push_back(c_data);
  if ((seen & SEEN_R_VALID) && (d & DRIVE_R_READY)) {
    t.res.push_back(r_data);
    t.res_last.push_back((seen & SEEN_R_LAST) ? 1 : 0);
    t.n_res += (seen & SEEN_R_LAST) ? 1 : 0;
  }
  auto next = [&](size_t &k, size_t &p, size_t *x) {
    k++;
    if (++p == t.P) p = 0;
    if (x && ++*x == t.W) *x = 0;
  };
  if ((d & DRIVE_IR_VALID) && (seen & SEEN_IR_RDY)) { next(t.k_ir, t.p_ir, &t.x_ir); t.v_ir = false; }
  if ((d & DRIVE_VIS_VALID) && (seen & SEEN_VIS_RDY)) { next(t.k_vis, t.p_vis, &t.x_vis); t.v_vis = false; }
  if ((d & DRIVE_IRC_VALID) && (seen & SEEN_IRC_RDY)) { next(t.k_irc, t.p_irc, nullptr); t.v_irc = false; }
  if ((d & DRIVE_VISC_VALID) && (seen & SEEN_VISC_RDY)) { next(t.k_visc, t.p_visc, nullptr); t.v_visc = false; }
  if ((d & DRIVE_REQ_VALID) && (seen & SEEN_REQ_RDY)) { t.k_req++; t.v_req = false; }
  if ((d & DRIVE_AWVALID) && (seen & SEEN_AWREADY)) t.aw_done = true;
  if ((d & DRIVE_WVALID) && (seen & SEEN_WREADY)) t.w_done = true;
  if (t.aw_done && t.w_done && !t.b_wait) t.b_wait = true;
  if ((d & DRIVE_BREADY) && (seen & SEEN_BVALID)) {
    t.b_wait = false; t.aw_done = t.w_done = false; t.reg_i++;
  }
  t.cycle++;

  uint32_t nd = 0;
  if (t.n_out == NP) {
    // ---- the drain: every output ready, no input, until the last points packet, the last
    // contour line and the last results are out (the search engine may still be scoring the
    // last frame's requests: one result packet per request)
    nd = DRIVE_M_READY | DRIVE_P_READY | DRIVE_C_READY | DRIVE_R_READY;
    *ir_data = *vis_data = *irc_data = *visc_data = *req_data = *axil_addr = *axil_wdata = 0;
    if (++t.drain > 4096 && t.n_res >= t.n_req) t.done = true;
    if (t.drain > 50'000'000ULL) {
      std::fprintf(stderr, "sart_fast: %zu of %zu search results after 50M cycles\n", t.n_res, t.n_req);
      t.fail = 3;
    }
  } else {
    if (t.cycle - t.last_progress > 50'000'000ULL) {
      std::fprintf(stderr, "sart_fast: no display beat for 50M cycles at cycle %llu (%zu of %zu)\n",
                   (unsigned long long)t.cycle, t.n_out, NP);
      t.fail = 3;
    }
    // ---- the next clock: a frame's register writes once every beat of the previous IR frame
    // is taken, then its start of frame
    const bool at_sof = t.p_ir == 0 && t.k_ir < NP;
    const size_t fi = at_sof ? t.k_ir / t.P : 0;  // the frame about to start
    const bool writing = at_sof && t.reg_frame == fi && t.reg_i < t.regs[fi].size();
    if (at_sof && t.reg_frame == fi && !writing) { t.reg_frame++; t.reg_i = 0; }
    if (writing && !t.b_wait) {
      if (!t.aw_done) nd |= DRIVE_AWVALID;
      if (!t.w_done) nd |= DRIVE_WVALID;
      *axil_addr = t.regs[fi][t.reg_i].first;
      *axil_wdata = t.regs[fi][t.reg_i].second;
    } else {
      *axil_addr = 0;
      *axil_wdata = 0;
    }
    if (t.b_wait) nd |= DRIVE_BREADY;
    if (!t.v_ir) t.v_ir = t.k_ir < NP && !(at_sof && t.reg_frame <= fi) && !t.stalled();
    if (!t.v_vis) t.v_vis = t.k_vis < NP && !t.stalled();
    if (!t.v_irc) t.v_irc = t.k_irc < NP && !t.stalled();
    if (!t.v_visc) t.v_visc = t.k_visc < NP && !t.stalled();
    if (!t.v_req) t.v_req = t.k_req < t.req.size() && !t.stalled();
    const size_t kv = t.k_vis < NP ? t.k_vis : 0;
    if (t.v_ir) nd |= DRIVE_IR_VALID;
    if (t.p_ir == 0) nd |= DRIVE_IR_USER;
    if (t.x_ir == t.W - 1) nd |= DRIVE_IR_LAST;
    if (t.v_vis) nd |= DRIVE_VIS_VALID;
    if (t.p_vis == 0) nd |= DRIVE_VIS_USER;
    if (t.x_vis == t.W - 1) nd |= DRIVE_VIS_LAST;
    if (t.v_irc) nd |= DRIVE_IRC_VALID;
    if (t.p_irc == 0) nd |= DRIVE_IRC_USER;
    if (t.v_visc) nd |= DRIVE_VISC_VALID;
    if (t.p_visc == 0) nd |= DRIVE_VISC_USER;
    if (t.v_req) nd |= DRIVE_REQ_VALID;
    if (t.k_req < t.req.size() && t.req[t.k_req].second) nd |= DRIVE_REQ_LAST;
    if (!t.stalled()) nd |= DRIVE_M_READY;
    if (!t.stalled()) nd |= DRIVE_P_READY;
    if (!t.stalled()) nd |= DRIVE_C_READY;
    if (!t.stalled()) nd |= DRIVE_R_READY;
    *ir_data = t.k_ir < NP ? t.ir[t.k_ir] : 0;
    *vis_data = t.vis[3 * kv] | (t.vis[3 * kv + 1] << 8) | (t.vis[3 * kv + 2] << 16);
    *irc_data = t.irt[t.p_irc];
    *visc_data = t.vist[t.p_visc];
    *req_data = t.k_req < t.req.size() ? t.req[t.k_req].first : 0;
  }
  t.drive = nd;
  *drive = nd;
}

int main(int argc, char **argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s DIR W H N [STALL_PERMILLE SEED TAPS]\n", argv[0]);
    return 2;
  }
  Harness &t = tb;
  const std::string dir = argv[1];
  t.W = std::strtoul(argv[2], nullptr, 10);
  t.H = std::strtoul(argv[3], nullptr, 10);
  t.N = std::strtoul(argv[4], nullptr, 10);
  t.stall = argc > 5 ? std::strtoul(argv[5], nullptr, 10) : 0;
  t.rng.seed(argc > 6 ? std::strtoul(argv[6], nullptr, 10) : 1);
  t.taps = argc > 7 && std::strtoul(argv[7], nullptr, 10) != 0;
  const size_t N = t.N, P = t.W * t.H;
  t.P = P;
  if (P == 0 || N == 0) {
    std::fprintf(stderr, "sart_fast: empty frames (W %zu, H %zu, N %zu)\n", t.W, t.H, N);
    return 2;
  }

  t.ir = load<uint16_t>(dir + "/ir.bin", N * P);
  t.vis = load<uint8_t>(dir + "/vis.bin", N * P * 3);
  t.irt = load<uint32_t>(dir + "/ir_table.bin", P);
  t.vist = load<uint32_t>(dir + "/vis_table.bin", P);
  t.regs.resize(N);
  {
    FILE *f = std::fopen((dir + "/regs.bin").c_str(), "rb");
    for (size_t i = 0; f && i < N; i++) {
      uint32_t c = 0;
      if (std::fread(&c, 4, 1, f) != 1) break;
      t.regs[i].resize(c);
      for (auto &p : t.regs[i])
        if (std::fread(&p.first, 4, 1, f) != 1 || std::fread(&p.second, 4, 1, f) != 1) return 2;
    }
    if (f) std::fclose(f);
  }
  // active search request words, all sets back to back (data, tlast)
  {
    FILE *f = std::fopen((dir + "/req.bin").c_str(), "rb");
    for (size_t i = 0; f && i < N; i++) {
      uint32_t c = 0;
      if (std::fread(&c, 4, 1, f) != 1) break;
      for (uint32_t k = 0; k < c; k++) {
        std::pair<uint32_t, uint32_t> w;
        if (std::fread(&w.first, 4, 1, f) != 1 || std::fread(&w.second, 4, 1, f) != 1) return 2;
        t.req.push_back(w);
      }
    }
    if (f) std::fclose(f);
  }
  for (const auto &w : t.req) t.n_req += w.second != 0;
  t.disp.reserve(N * P * 3);
  t.cnt.reserve(N * P);
  if (t.taps) {
    t.t_ir8.reserve(N * P);
    t.t_ir_reg.reserve(N * P);
    t.t_vis_reg.reserve(N * P * 3);
  }

  auto ctx = std::make_unique<VerilatedContext>();
  auto top = std::make_unique<Vtarmac_sart_fast_tb>(ctx.get());
  // reset (the wrapper's drive register clears: nothing offered, no output ready)
  top->rst = 1;
  for (int i = 0; i < 5; i++) {
    top->clk = 0; top->eval(); top->clk = 1; top->eval();
  }
  top->rst = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto *root = top->rootp;
  while (!t.done && !t.fail) {
    top->clk = 0; Vtarmac_sart_fast_tb___024root___eval(root);
    top->clk = 1; Vtarmac_sart_fast_tb___024root___eval(root);  // tb_step runs here
  }
  if (t.fail) return t.fail;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // an output that cannot be written whole fails the run (exit 4), never a short file read back
  int write_fail = 0;
  auto save = [&](const char *name, const void *data, size_t size, size_t n) {
    FILE *o = std::fopen((dir + "/" + name).c_str(), "wb");
    bool ok = o && std::fwrite(data, size, n, o) == n;
    if (o && std::fclose(o) != 0) ok = false;
    if (!ok) {
      std::fprintf(stderr, "sart_fast: cannot write %s/%s\n", dir.c_str(), name);
      write_fail = 4;
    }
  };
  save("status.bin", t.status.data(), 4, t.status.size());
  save("contour.bin", t.cnt.data(), 1, t.cnt.size());
  save("results.bin", t.res.data(), 4, t.res.size());
  save("res_last.bin", t.res_last.data(), 1, t.res_last.size());
  if (t.taps) {
    save("ir8.bin", t.t_ir8.data(), 1, t.t_ir8.size());
    save("ir_reg.bin", t.t_ir_reg.data(), 1, t.t_ir_reg.size());
    save("vis_reg.bin", t.t_vis_reg.data(), 1, t.t_vis_reg.size());
  }
  save("display.bin", t.disp.data(), 1, t.disp.size());
  save("points.bin", t.pts.data(), 8, t.pts.size());
  save("flags.bin", t.flags.data(), 1, t.flags.size());
  if (write_fail) return write_fail;
  std::printf("cycles %llu seconds %.6f cycles_per_s %.1f status_err %u\n", (unsigned long long)t.cycle, s,
              t.cycle / s, (unsigned)t.err);
  top->final();
  return 0;
}

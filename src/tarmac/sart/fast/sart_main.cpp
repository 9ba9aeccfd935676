// SPDX-License-Identifier: Apache-2.0
// Fast path of the SART top: a compiled Verilator harness (no cocotb) that streams frames from
// files through tarmac_sart_top and writes its outputs to files.
//
//   sart_fast DIR W H N [STALL_PERMILLE SEED TAPS]
// DIR holds ir.bin (N*H*W uint16), vis.bin (N*H*W*3 uint8 RGB), ir_table.bin and
// vis_table.bin (H*W uint32, one table sent once per frame), regs.bin (per frame: uint32 count
// then count (address, data) pairs, written through AXI4-Lite while the IR camera waits before
// that frame). Writes display.bin (N*H*W*3 uint8) and points.bin (uint64 words; bit 0 of
// flags.bin per word: tuser, bit 1: tlast), and prints one line: cycles, seconds, cycles/s.
// With STALL_PERMILLE > 0 every input idles and every output refuses with that probability.
// status.bin: status_err (uint32) after each display frame's last beat. With TAPS = 1 also
// ir8.bin (CLAHE out), ir_reg.bin (IR remap out), vis_reg.bin (visible remap out, RGB): the
// handshakes of the top's internal streams (taps.vlt makes them readable). contour.bin:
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

#include "Vtarmac_sart_top.h"
#include "Vtarmac_sart_top___024root.h"
#include "verilated.h"

// The clock's rising edge without a second pass of the input-combinational region.
// Verilator 5's eval() (Vtarmac_sart_top___024root___eval, generated, 5.48.0) runs the
// "ico" region (the logic that reads a top input, copied out of the NBA region: 1452 nodes
// in the xga build's --stats) once on every call, then the active / NBA regions until no
// trigger is left (once per clock here: an instrumented build counted 1.000 NBA passes per
// clock, docs/cores/sart.md "Fast path"). The main loop
// below evaluates each clock's new inputs with clk = 0 (the ico pass the readies need),
// then raises clk with the inputs and the state unchanged: a second ico pass would compute
// the same values (the only statement of it that reads clk is ipm_clk = clk && rst, and rst
// is 0 in that loop), so the edge runs the act / NBA loop of eval() alone. These are the
// generated scheduler's own functions (external linkage; a Verilator that renames them
// fails at link time, not silently). Reset and the drain at the end keep eval().
bool Vtarmac_sart_top___024root___eval_phase__act(Vtarmac_sart_top___024root *vlSelf);
bool Vtarmac_sart_top___024root___eval_phase__nba(Vtarmac_sart_top___024root *vlSelf);
// Bounded like eval()'s own loops (Verilator's default --converge-limit, 100): a design
// whose regions kept triggering each other stops the run with a message instead of hanging.
static inline void posedge_without_ico(Vtarmac_sart_top___024root *r) {
  int nba = 0;
  do {
    int act = 0;
    while (Vtarmac_sart_top___024root___eval_phase__act(r)) {
      if (++act > 100) {
        std::fprintf(stderr, "sart_fast: active region did not converge\n");
        std::exit(3);
      }
    }
    if (++nba > 100) {
      std::fprintf(stderr, "sart_fast: NBA region did not converge\n");
      std::exit(3);
    }
  } while (Vtarmac_sart_top___024root___eval_phase__nba(r));
}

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

int main(int argc, char **argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s DIR W H N [STALL_PERMILLE SEED TAPS]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const size_t W = std::strtoul(argv[2], nullptr, 10), H = std::strtoul(argv[3], nullptr, 10);
  const size_t N = std::strtoul(argv[4], nullptr, 10);
  const unsigned stall = argc > 5 ? std::strtoul(argv[5], nullptr, 10) : 0;
  std::mt19937 rng(argc > 6 ? std::strtoul(argv[6], nullptr, 10) : 1);
  const bool taps = argc > 7 && std::strtoul(argv[7], nullptr, 10) != 0;
  auto stalled = [&]() { return stall && (rng() % 1000) < stall; };
  const size_t P = W * H;

  auto ir = load<uint16_t>(dir + "/ir.bin", N * P);
  auto vis = load<uint8_t>(dir + "/vis.bin", N * P * 3);
  auto irt = load<uint32_t>(dir + "/ir_table.bin", P);
  auto vist = load<uint32_t>(dir + "/vis_table.bin", P);
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> regs(N);
  {
    FILE *f = std::fopen((dir + "/regs.bin").c_str(), "rb");
    for (size_t i = 0; f && i < N; i++) {
      uint32_t c = 0;
      if (std::fread(&c, 4, 1, f) != 1) break;
      regs[i].resize(c);
      for (auto &p : regs[i])
        if (std::fread(&p.first, 4, 1, f) != 1 || std::fread(&p.second, 4, 1, f) != 1) return 2;
    }
    if (f) std::fclose(f);
  }
  // active search request words, all sets back to back (data, tlast)
  std::vector<std::pair<uint32_t, uint32_t>> req;
  {
    FILE *f = std::fopen((dir + "/req.bin").c_str(), "rb");
    for (size_t i = 0; f && i < N; i++) {
      uint32_t c = 0;
      if (std::fread(&c, 4, 1, f) != 1) break;
      for (uint32_t k = 0; k < c; k++) {
        std::pair<uint32_t, uint32_t> w;
        if (std::fread(&w.first, 4, 1, f) != 1 || std::fread(&w.second, 4, 1, f) != 1) return 2;
        req.push_back(w);
      }
    }
    if (f) std::fclose(f);
  }
  std::vector<uint32_t> res;
  std::vector<uint8_t> res_last;

  auto ctx = std::make_unique<VerilatedContext>();
  auto top = std::make_unique<Vtarmac_sart_top>(ctx.get());
  std::vector<uint8_t> disp;
  disp.reserve(N * P * 3);
  std::vector<uint64_t> pts;
  std::vector<uint8_t> cnt;
  cnt.reserve(N * P);
  std::vector<uint8_t> flags;
  std::vector<uint32_t> status;
  std::vector<uint8_t> t_ir8, t_ir_reg, t_vis_reg;
  if (taps) {
    t_ir8.reserve(N * P);
    t_ir_reg.reserve(N * P);
    t_vis_reg.reserve(N * P * 3);
  }
  auto *rp = top->rootp;

  // reset
  top->rst = 1;
  for (int i = 0; i < 5; i++) {
    top->clk = 0; top->eval(); top->clk = 1; top->eval();
  }
  top->rst = 0;
  top->s_req_axis_tvalid = 0;
  top->m_res_axis_tready = 1;

  size_t k_ir = 0, k_vis = 0, k_irc = 0, k_visc = 0, k_req = 0;  // words sent on each input
  size_t n_out = 0;
  // register writes of the next IR frame: index into regs[frame], AXI4-Lite phase
  size_t reg_frame = 0, reg_i = 0;
  bool aw_done = false, w_done = false, b_wait = false;
  bool v_ir = false, v_vis = false, v_irc = false, v_visc = false, v_req = false;
  uint64_t cycle = 0, last_progress = 0;
  const auto t0 = std::chrono::steady_clock::now();

  while (n_out < N * P) {
    // ---- drive: a frame's register writes once every beat of the previous IR frame is
    // taken, then its start of frame
    const size_t fi = k_ir / P;
    const bool at_sof = (k_ir % P == 0) && k_ir < N * P;
    const bool writing = at_sof && reg_frame == fi && reg_i < regs[fi].size();
    if (at_sof && reg_frame == fi && !writing) { reg_frame++; reg_i = 0; }
    if (writing && !b_wait) {
      top->s_axil_awvalid = !aw_done;
      top->s_axil_wvalid = !w_done;
      top->s_axil_awaddr = regs[fi][reg_i].first;
      top->s_axil_wdata = regs[fi][reg_i].second;
      top->s_axil_wstrb = 0xF;
    } else {
      top->s_axil_awvalid = 0;
      top->s_axil_wvalid = 0;
    }
    top->s_axil_bready = b_wait;
    top->s_axil_arvalid = 0;
    top->s_axil_rready = 1;

    // a valid beat stays until taken: a new stall decision only when idle
    if (!v_ir) v_ir = k_ir < N * P && !(at_sof && reg_frame <= fi) && !stalled();
    if (!v_vis) v_vis = k_vis < N * P && !stalled();
    if (!v_irc) v_irc = k_irc < N * P && !stalled();
    if (!v_visc) v_visc = k_visc < N * P && !stalled();
    if (!v_req) v_req = k_req < req.size() && !stalled();
    top->s_ir_axis_tvalid = v_ir;
    top->s_ir_axis_tdata = k_ir < N * P ? ir[k_ir] : 0;
    top->s_ir_axis_tuser = (k_ir % P) == 0;
    top->s_ir_axis_tlast = (k_ir % W) == W - 1;
    const size_t kv = k_vis < N * P ? k_vis : 0;
    top->s_vis_axis_tvalid = v_vis;
    top->s_vis_axis_tdata = vis[3 * kv] | (vis[3 * kv + 1] << 8) | (vis[3 * kv + 2] << 16);
    top->s_vis_axis_tuser = (k_vis % P) == 0;
    top->s_vis_axis_tlast = (k_vis % W) == W - 1;
    top->s_ir_coef_tvalid = v_irc;
    top->s_ir_coef_tdata = irt[k_irc % P];
    top->s_ir_coef_tuser = (k_irc % P) == 0;
    top->s_vis_coef_tvalid = v_visc;
    top->s_vis_coef_tdata = vist[k_visc % P];
    top->s_vis_coef_tuser = (k_visc % P) == 0;
    top->s_req_axis_tvalid = v_req;
    top->s_req_axis_tdata = k_req < req.size() ? req[k_req].first : 0;
    top->s_req_axis_tlast = k_req < req.size() ? req[k_req].second : 0;
    const bool rdy_out = !stalled(), rdy_pts = !stalled(), rdy_cnt = !stalled(), rdy_res = !stalled();
    top->m_axis_tready = rdy_out;
    top->m_pts_axis_tready = rdy_pts;
    top->m_cnt_axis_tready = rdy_cnt;
    top->m_res_axis_tready = rdy_res;

    top->clk = 0;
    top->eval();
    // ---- handshakes of this edge (inputs and combinational readies as they stand)
    const bool f_ir = v_ir && top->s_ir_axis_tready;
    const bool f_vis = v_vis && top->s_vis_axis_tready;
    const bool f_irc = v_irc && top->s_ir_coef_tready;
    const bool f_visc = v_visc && top->s_vis_coef_tready;
    const bool f_req = v_req && top->s_req_axis_tready;
    const bool f_aw = top->s_axil_awvalid && top->s_axil_awready;
    const bool f_w = top->s_axil_wvalid && top->s_axil_wready;
    const bool f_b = top->s_axil_bready && top->s_axil_bvalid;
    if (top->m_axis_tvalid && rdy_out) {
      const uint32_t d = top->m_axis_tdata;
      disp.push_back(d & 0xFF); disp.push_back((d >> 8) & 0xFF); disp.push_back((d >> 16) & 0xFF);
      n_out++;
      last_progress = cycle;
      if (n_out % P == 0) status.push_back(top->status_err);
    }
    if (taps) {
      if (rp->tarmac_sart_top__DOT__ce_tvalid && rp->tarmac_sart_top__DOT__ce_tready)
        t_ir8.push_back(rp->tarmac_sart_top__DOT__ce_tdata);
      if (rp->tarmac_sart_top__DOT__ri_tvalid && rp->tarmac_sart_top__DOT__ri_tready)
        t_ir_reg.push_back(rp->tarmac_sart_top__DOT__ri_tdata);
      if (rp->tarmac_sart_top__DOT__rv_tvalid && rp->tarmac_sart_top__DOT__rv_tready) {
        const uint32_t d = rp->tarmac_sart_top__DOT__rv_tdata;
        t_vis_reg.push_back(d & 0xFF); t_vis_reg.push_back((d >> 8) & 0xFF); t_vis_reg.push_back((d >> 16) & 0xFF);
      }
    }
    if (top->m_pts_axis_tvalid && rdy_pts) {
      pts.push_back(top->m_pts_axis_tdata);
      flags.push_back((top->m_pts_axis_tuser ? 1 : 0) | (top->m_pts_axis_tlast ? 2 : 0));
    }
    if (top->m_cnt_axis_tvalid && rdy_cnt) cnt.push_back(top->m_cnt_axis_tdata);
    if (top->m_res_axis_tvalid && rdy_res) {
      res.push_back(top->m_res_axis_tdata);
      res_last.push_back(top->m_res_axis_tlast);
    }
    top->clk = 1;
    posedge_without_ico(rp);  // rst is 0 here: the ico pass of eval() would change nothing
    cycle++;

    if (f_ir) { k_ir++; v_ir = false; }
    if (f_vis) { k_vis++; v_vis = false; }
    if (f_irc) { k_irc++; v_irc = false; }
    if (f_visc) { k_visc++; v_visc = false; }
    if (f_req) { k_req++; v_req = false; }
    if (f_aw) aw_done = true;
    if (f_w) w_done = true;
    if (aw_done && w_done && !b_wait) b_wait = true;
    if (f_b) { b_wait = false; aw_done = w_done = false; reg_i++; }
    if (cycle - last_progress > 50'000'000ULL) {
      std::fprintf(stderr, "sart_fast: no display beat for 50M cycles at cycle %llu (%zu of %zu)\n",
                   (unsigned long long)cycle, n_out, N * P);
      return 3;
    }
  }
  // let the last points packet, the last contour line and the last results out (the search
  // engine may still be scoring the last frame's requests: one result packet per request)
  top->s_req_axis_tvalid = 0;
  size_t n_req = 0, n_res = 0;
  for (const auto &w : req) n_req += w.second != 0;
  for (uint8_t l : res_last) n_res += l;
  for (uint64_t i = 0; i < 4096 || n_res < n_req; i++) {
    if (i > 50'000'000ULL) {
      std::fprintf(stderr, "sart_fast: %zu of %zu search results after 50M cycles\n", n_res, n_req);
      return 3;
    }
    top->m_axis_tready = 1;
    top->m_pts_axis_tready = 1;
    top->m_cnt_axis_tready = 1;
    top->m_res_axis_tready = 1;
    top->clk = 0; top->eval();
    if (top->m_pts_axis_tvalid) {
      pts.push_back(top->m_pts_axis_tdata);
      flags.push_back((top->m_pts_axis_tuser ? 1 : 0) | (top->m_pts_axis_tlast ? 2 : 0));
    }
    if (top->m_cnt_axis_tvalid) cnt.push_back(top->m_cnt_axis_tdata);
    if (top->m_res_axis_tvalid) {
      res.push_back(top->m_res_axis_tdata);
      res_last.push_back(top->m_res_axis_tlast);
      n_res += top->m_res_axis_tlast;
    }
    top->clk = 1; top->eval();
    cycle++;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto save = [&](const char *name, const void *data, size_t size, size_t n) {
    FILE *o = std::fopen((dir + "/" + name).c_str(), "wb");
    if (o) { std::fwrite(data, size, n, o); std::fclose(o); }
  };
  save("status.bin", status.data(), 4, status.size());
  save("contour.bin", cnt.data(), 1, cnt.size());
  save("results.bin", res.data(), 4, res.size());
  save("res_last.bin", res_last.data(), 1, res_last.size());
  if (taps) {
    save("ir8.bin", t_ir8.data(), 1, t_ir8.size());
    save("ir_reg.bin", t_ir_reg.data(), 1, t_ir_reg.size());
    save("vis_reg.bin", t_vis_reg.data(), 1, t_vis_reg.size());
  }
  FILE *f = std::fopen((dir + "/display.bin").c_str(), "wb");
  std::fwrite(disp.data(), 1, disp.size(), f);
  std::fclose(f);
  f = std::fopen((dir + "/points.bin").c_str(), "wb");
  std::fwrite(pts.data(), 8, pts.size(), f);
  std::fclose(f);
  f = std::fopen((dir + "/flags.bin").c_str(), "wb");
  std::fwrite(flags.data(), 1, flags.size(), f);
  std::fclose(f);
  std::printf("cycles %llu seconds %.6f cycles_per_s %.1f status_err %u\n", (unsigned long long)cycle, s,
              cycle / s, (unsigned)top->status_err);
  top->final();
  return 0;
}

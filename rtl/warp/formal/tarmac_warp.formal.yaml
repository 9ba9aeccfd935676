# Formal binding of tarmac_warp: top-level ports only (docs/formal.md). The inner tarmac_remap
# keeps its own binding in simulation (its coefficient port is then checked too).
name: warp
core: warp
checker: tarmac_warp_checker
forward: [DATA_W, MAX_W, MAX_H, N_LINES]
properties: [stable, reset, geom, resp, cover]
proofs:
  - name: w8h4n8
    mode: bmc              # not yet measured: the remap inside makes it at least as costly
    depth: 24
    solver: yices
    slow: true
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
    caveats: {resp: "bound 104 clocks > depth; checked in simulation"}
  # The smallest core the RTL allows (MAX_W even >= 4, N_LINES >= 8), MAX_H 2.
  - {name: cover2_w4h2n8, mode: cover, depth: 60, solver: boolector, slow: true, nomem: true,
     parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}}
  # The same with the coordinate generator's word a cut point (docs/formal.md "Cut points"): its
  # multipliers and 48-bit sums leave the model; every word it could send is still allowed.
  # Uncut, memories as registers (docs/formal.md "Memories as registers"): depth 39 holds two
  # whole frames (step 38, cover2_w4h2n8).
  - name: w4h2n8
    mode: bmc
    depth: 39
    solver: boolector
    nomem: true
    slow: true
    parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}
    caveats: {resp: "bound 84 clocks > depth; checked in simulation"}
  # The coordinate word cut (docs/formal.md "Cut points") and the memories as registers
  # ("Memories as registers"): depth 39 holds two whole frames (step 38, cover2_w4h2n8).
  # With the memories as SMT arrays yices reached step 20 in 10 minutes.
  - name: w4h2n8_cut
    mode: bmc
    depth: 39
    solver: boolector
    nomem: true
    slow: true
    parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}
    cutpoints: ["w:u_coord.word14_q"]
    caveats: {resp: "bound 84 clocks > depth; checked in simulation"}
  - {name: cover2_w4h2n8_cut, mode: cover, depth: 60, solver: boolector, slow: true, nomem: true,
     parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}, cutpoints: ["w:u_coord.word14_q"]}

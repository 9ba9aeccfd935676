# Formal binding of tarmac_warp: top-level ports only (docs/formal.md). The inner tarmac_remap
# keeps its own binding in simulation (its coefficient port is then checked too).
name: warp
core: warp
checker: tarmac_warp_checker
forward: [DATA_W, MAX_W, MAX_H, N_LINES]
properties: [stable, reset, geom, resp]
proofs:
  - name: w8h4n8
    mode: bmc              # not yet measured: the remap inside makes it at least as costly
    depth: 24
    solver: yices
    slow: true
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
    caveats: {resp: "bound 104 clocks > depth; checked in simulation"}
  # The smallest core the RTL allows (MAX_W even >= 4, N_LINES >= 8), MAX_H 2.
  - {name: cover2_w4h2n8, mode: cover, depth: 60, solver: yices, slow: true,
     parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}}
  # The same with the coordinate generator's word a cut point (docs/formal.md "Cut points"): its
  # multipliers and 48-bit sums leave the model; every word it could send is still allowed.
  - name: w4h2n8_cut      # yices: steps 0..14 in 60 s, boolector 0..12 (load 9)
    mode: bmc
    depth: 40
    solver: yices
    slow: true
    parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}
    cutpoints: ["w:u_coord.word14_q"]
    caveats: {resp: "bound 84 clocks > depth; checked in simulation"}
  - {name: cover2_w4h2n8_cut, mode: cover, depth: 60, solver: boolector, slow: true,
     parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}, cutpoints: ["w:u_coord.word14_q"]}

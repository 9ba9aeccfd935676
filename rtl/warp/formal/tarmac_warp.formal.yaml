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

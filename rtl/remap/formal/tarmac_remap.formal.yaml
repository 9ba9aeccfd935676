# Formal binding of tarmac_remap: top-level ports only (docs/formal.md).
name: remap
core: remap
checker: tarmac_remap_checker
forward: [DATA_W, MAX_W, MAX_H, N_LINES]
properties: [stable, reset, geom, resp, cover]
proofs:
  - name: w4h2n8
    mode: bmc              # default run: smallest frames, the first outputs
    depth: 20
    solver: boolector      # memories as registers: 11 s; yices with arrays 19 s (load about 8)
    nomem: true
    parameters: {DATA_W: 8, MAX_W: 4, MAX_H: 2, N_LINES: 8}
    caveats: {resp: "bound 52 clocks > depth; checked in simulation"}
  - name: w8h4n8
    mode: bmc
    depth: 24              # yices: step 23 alone takes 85 s (4 min 40 s to reach it)
    solver: yices          # z3 needs minutes per step already at step 7
    slow: true
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
    # resp_out: Resp = (N_LINES/2 + 1) * MAX_W + 32 = 72 clocks, beyond the depth
    caveats: {resp: "bound 72 clocks > depth; checked in simulation"}
  - name: cover2
    mode: cover            # how deep until two whole frames have been output
    depth: 30
    slow: true
    solver: yices
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}

# Formal binding of tarmac_remap: top-level ports only (docs/formal.md).
name: remap
core: remap
checker: tarmac_remap_checker
forward: [DATA_W, MAX_W, MAX_H, N_LINES]
properties: [stable, reset, geom, resp, cover]
proofs:
  - name: w8h4n8
    mode: bmc
    depth: 40
    solver: yices          # z3 needs minutes per step here
    slow: true
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
    # resp_out: Resp = (N_LINES/2 + 1) * MAX_W + 32 = 72 clocks, beyond the depth
    caveats: {resp: "bound 72 clocks > depth; checked in simulation"}
  - name: cover2
    mode: cover            # how deep until two whole frames have been output
    depth: 40
    solver: yices
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
  - name: w8h4n8_cfgstable
    mode: bmc              # the same with cfg_* never changing (isolates the settings capture)
    depth: 40
    solver: yices
    slow: true
    defines: [TARMAC_FORMAL_CFG_STABLE]
    parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}
    caveats: {resp: "bound 72 clocks > depth; checked in simulation"}

# Formal binding of tarmac_join2 (docs/formal.md "Two-input joins"): the same join checker as
# ipm_diff and belt_accum, with STAGES = 0 (no register on the join's data path: the output
# beat is the pair of the same clock, asserted directly instead of the flow properties).
name: join2
core: common/join2
checker: tarmac_join2_checker
forward: {STAGES: 0, A_W: A_W, B_W: B_W, M_W: A_W + B_W}
connect: {f_v: "1'b0", f_out_valid: "1'b0", f_skid_valid: "1'b0"}
properties: [stable, reset, count, order, resp]
proofs:
  - {name: a3b2c2, mode: prove, depth: 4, parameters: {A_W: 3, B_W: 2, CFG_W: 2}}

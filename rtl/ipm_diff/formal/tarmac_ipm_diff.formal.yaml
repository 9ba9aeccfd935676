# Formal binding of tarmac_ipm_diff (docs/formal.md "Adding properties to a new core"):
# the shared two-input join checker (rtl/common/formal/tarmac_join2_checker.sv).
name: ipm_diff
core: ipm_diff
checker: tarmac_join2_checker
forward: {STAGES: 4}
# acc / keep are the join's (rtl/common/tarmac_join2.sv), adv the core's own (the join's ready).
connect: {acc: u_join.acc, keep: u_join.keep, f_v: "{v4_q, v3_q, v2_q, v1_q}",
          f_out_valid: u_out.out_valid_q, f_skid_valid: u_out.skid_valid_q}
properties: [stable, reset, count, order, resp]
proofs:
  # The pipeline holds at most 6 beats: depth 10 already fills, drains and refills it.
  - {name: d10, mode: bmc, depth: 10, solver: yices}
  - {name: d24, mode: bmc, depth: 24, solver: yices, slow: true}

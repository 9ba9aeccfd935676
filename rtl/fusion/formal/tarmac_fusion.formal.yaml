# Formal binding of tarmac_fusion (docs/formal.md "Adding properties to a new core").
name: fusion
core: fusion
checker: tarmac_fusion_checker
forward: [MAX_W, MAX_H, Stages]      # Stages: the core's localparam
connect: {f_out_valid: u_out.out_valid_q, f_skid_valid: u_out.skid_valid_q}
properties: [stable, reset, count, order, resp]
proofs:
  - name: w4h4
    mode: bmc
    depth: 20
    solver: yices
    parameters: {MAX_W: 4, MAX_H: 4}

# Formal binding of tarmac_belt_rigid (docs/formal.md): its checker built from the shared
# property modules (stream rules, flow counting/order with the pre-SOF drop rule, response)
# plus the address range of each beat. The core has no size parameter: the proofs run it at
# its real widths (48-bit accumulators, 12-bit grid sizes); COVER_W x COVER_H is the checker's
# frame size for the two-frame cover only.
name: belt_rigid
core: belt_rigid
checker: tarmac_belt_rigid_checker
connect: {f_v: "{v2_q, v1_q}", f_out_valid: u_out.out_valid_q, f_skid_valid: u_out.skid_valid_q}
properties: [stable, reset, geom, count, order, resp, cover]
proofs:
  # Two whole 2 x 2 output frames leave at step 14 (cover2): depth 15 includes them.
  # Memories as registers with boolector: 15 s, yices with arrays 21 s (load about 8).
  - {name: d15, mode: bmc, depth: 15, solver: boolector, nomem: true}
  - {name: cover2, mode: cover, depth: 20, solver: yices}

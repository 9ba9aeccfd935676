# Formal binding of tarmac_belt_fetch (docs/formal.md): its checker built from the shared
# property modules (stream rules on the three ports, flow counting/order from the kept table
# beats to the output, response) plus its own model of the LOAD / FETCH phases, against which
# the two ports' tready are checked. PIX_N = 4 in the proofs: a 4-pixel store of 4 bits, two
# copies (the store's contents do not reach any property; the cocotb tests check the values).
name: belt_fetch
core: belt_fetch
checker: tarmac_belt_fetch_checker
forward: [PIX_N]
connect: {f_v: "{v4_q, v3_q, v2_q, v1_q}", f_out_valid: u_out.out_valid_q, f_skid_valid: u_out.skid_valid_q}
properties: [stable, reset, geom, ram, count, order, resp, cover]
proofs:
  - {name: d14, mode: bmc, depth: 14, solver: yices, parameters: {PIX_N: 4}}
  - {name: cover2, mode: cover, depth: 20, solver: yices, parameters: {PIX_N: 4}}

# Formal binding of tarmac_sdp_ram (docs/formal.md "Adding properties to a core").
name: sdp_ram
core: common/sdp_ram
checker: tarmac_sdp_ram_checker
forward: [DATA_W, DEPTH, ADDR_W, RW_CHECK]
connect: {f_mem: gen_mem.mem_q}
properties: [ram, inv]
proofs:
  - {name: d4_rw, mode: prove, depth: 4, parameters: {DATA_W: 3, DEPTH: 4, RW_CHECK: 1}}
  - {name: d5_norw, mode: prove, depth: 4, parameters: {DATA_W: 3, DEPTH: 5, RW_CHECK: 0}}

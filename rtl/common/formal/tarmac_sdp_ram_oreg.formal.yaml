# Formal binding of tarmac_sdp_ram_oreg; the inner tarmac_sdp_ram has its own binding.
name: sdp_ram_oreg
core: common/sdp_ram_oreg
checker: tarmac_sdp_ram_oreg_checker
forward: [DATA_W, DEPTH, ADDR_W]
connect: {f_lat: gen_infer.lat, f_mem: gen_infer.u_array.gen_mem.mem_q}
properties: [ram, inv]
proofs:
  - {name: d4, mode: prove, depth: 4, parameters: {DATA_W: 3, DEPTH: 4}}

# Formal binding of tarmac_remap: top-level ports only (docs/formal.md).
name: remap
module: tarmac_remap
checker: tarmac_remap_checker
forward: [DATA_W, MAX_W, MAX_H, N_LINES]
sources:
  - ../../common/tarmac_sdp_ram.sv
  - ../../common/tarmac_sdp_ram_oreg.sv
  - ../../common/tarmac_skid_buffer.sv
  - ../tarmac_remap.sv
properties: [stable, reset, geom, resp]
proofs:
  - {name: w8h4n8, mode: bmc, depth: 40, solver: yices, parameters: {DATA_W: 8, MAX_W: 8, MAX_H: 4, N_LINES: 8}}

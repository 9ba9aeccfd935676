# Formal binding of tarmac_sync_fifo (docs/formal.md "Adding properties to a core").
name: sync_fifo
core: common/sync_fifo
checker: tarmac_sync_fifo_checker
forward: [DATA_W, DEPTH]
connect: {f_mem: u_ram.gen_mem.mem_q}   # the RAM array, for the induction invariant
proofs:
  - name: d4
    mode: prove
    depth: 8
    parameters: {DATA_W: 3, DEPTH: 4}
  - name: d5
    mode: prove
    depth: 8
    parameters: {DATA_W: 3, DEPTH: 5}

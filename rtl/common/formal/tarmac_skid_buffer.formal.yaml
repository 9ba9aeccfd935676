# Formal binding of tarmac_skid_buffer (docs/formal.md "Adding properties to a core").
name: skid_buffer
core: common/skid_buffer               # sources and top from its .core; every instance gets the checker
checker: tarmac_skid_buffer_checker    # in this folder; ports named after the module's signals
forward: [DATA_W]                      # parameters passed from the bound instance
proofs:
  - name: w4
    mode: prove                        # k-induction
    depth: 6
    parameters: {DATA_W: 4}

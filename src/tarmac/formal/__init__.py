"""Formal proofs of the stream contract (docs/formal.md).

* :mod:`tarmac.formal.bindings` finds the ``*.formal.yaml`` manifests next to the RTL: which
  checker binds to which module, with which parameters, and which proofs to run;
* :mod:`tarmac.formal.sby` writes a SymbiYosys job for one proof, runs it (yowasp-sby, z3) and
  reads its verdict.
"""

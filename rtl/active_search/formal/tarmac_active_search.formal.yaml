# Formal binding of tarmac_active_search (docs/formal.md): its own checker on the video,
# request and result ports (stable and reset on all three, the input's video geometry
# assumed, the result packets' length and request index asserted).
name: active_search
core: active_search
checker: tarmac_active_search_checker
forward: [XW]
properties: [stable, reset, geom, cover]
proofs:
  - {name: tiny, mode: bmc, depth: 20, solver: yices,
     parameters: {PW: 2, PH: 1, NREQ: 1, CAP_AW: 3, POS_AW: 2, XW: 3}}
  # Memories as registers (docs/formal.md "Memories as registers"): deep enough for two
  # whole result packets (cover2: the step of each).
  - {name: tiny_d58, mode: bmc, depth: 58, solver: boolector, slow: true, nomem: true,
     parameters: {PW: 2, PH: 1, NREQ: 1, CAP_AW: 3, POS_AW: 2, XW: 3}}
  - {name: cover2, mode: cover, depth: 60, solver: boolector, slow: true, nomem: true,
     parameters: {PW: 2, PH: 1, NREQ: 1, CAP_AW: 3, POS_AW: 2, XW: 3}}

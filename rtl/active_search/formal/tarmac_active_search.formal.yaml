# Formal binding of tarmac_active_search (docs/formal.md): its own checker on the video,
# request and result ports (stable and reset on all three, the input's video geometry
# assumed, the result packets' length and request index asserted).
name: active_search
core: active_search
checker: tarmac_active_search_checker
forward: [XW]
properties: [stable, reset, geom]
proofs:
  - {name: tiny, mode: bmc, depth: 20, solver: yices,
     parameters: {PW: 2, PH: 1, NREQ: 1, CAP_AW: 3, POS_AW: 2, XW: 3}}
  - {name: tiny_d40, mode: bmc, depth: 40, solver: yices, slow: true,
     parameters: {PW: 2, PH: 1, NREQ: 1, CAP_AW: 3, POS_AW: 2, XW: 3}}

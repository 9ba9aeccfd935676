# Formal binding of tarmac_clahe: the shared video checker on its stream ports (docs/formal.md).
name: clahe
core: clahe
checker: tarmac_video_checker
forward: {IN_W: 16, OUT_W: 8, MAX_W: MAX_W, MAX_H: MAX_H, CW: 16, CH: 16, RESP: 14, RESP_IN: 8,
          CLAMP: "1'b1"}
connect: {m_side: "1'b0"}
properties: [stable, reset, geom, resp, cover]
proofs:
  # Bounded to depth 20 in about a minute (cdf_q has had one driver since ddfabdb); slow for
  # the default run's budget. The binding checks every CLAHE simulation as well.
  - {name: w4h4t2, mode: bmc, depth: 20, solver: yices, slow: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_W: 2, TILE_H: 2}}
  - {name: cover2, mode: cover, depth: 40, solver: yices, slow: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_W: 2, TILE_H: 2}}

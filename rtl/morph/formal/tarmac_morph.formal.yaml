# Formal binding of tarmac_morph: the shared video checker on its ports (docs/formal.md).
# Its inner tarmac_window keeps its own binding in simulation.
name: morph
core: morph
checker: tarmac_video_checker
# RESP: the datasheet's 9-clock latency plus the slices' slack (as Sobel's 12 for 11 beats).
forward: {IN_W: DATA_W, OUT_W: DATA_W, MAX_W: MAX_W, MAX_H: MAX_H, CW: XW, CH: YW, RESP: 12, RESP_IN: 8}
connect: {m_side: "1'b0"}
properties: [stable, reset, geom, resp, cover]
proofs:
  # The smallest window is 3x3, so the smallest useful frame is 4x3 (as Sobel's slow proof).
  # Two whole output frames are reached at step 14 (cover2): depth 16 checks steps 0..15.
  # Memories as registers with boolector (docs/formal.md "Memories as registers"): 7 s where
  # yices with the memories as arrays took 54 s (24 Dec, load about 8).
  - {name: w4h3s3, mode: bmc, depth: 16, solver: boolector, nomem: true,
     parameters: {DATA_W: 1, MAX_W: 4, MAX_H: 3, SIZE: 3}}
  - {name: cover2, mode: cover, depth: 30, solver: yices,
     parameters: {DATA_W: 1, MAX_W: 4, MAX_H: 3, SIZE: 3}}

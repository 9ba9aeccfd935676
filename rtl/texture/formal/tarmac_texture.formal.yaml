# Formal binding of tarmac_texture: the shared video checker on its ports (docs/formal.md).
# Its inner tarmac_window keeps its own binding in simulation. Response bounds: the core's
# 23-clock latency plus the slices' slack.
name: texture
core: texture
checker: tarmac_video_checker
forward: {IN_W: 24, OUT_W: 8, MAX_W: MAX_W, MAX_H: MAX_H, CW: XW, CH: YW, RESP: 32, RESP_IN: 8, QAW: 6}
connect: {m_side: "1'b0"}
properties: [stable, reset, geom, resp, cover]
proofs:
  # Memories as registers (docs/formal.md "Memories as registers"): the whole core, uncut,
  # to depth 32 in about 5 minutes; with the memories as SMT arrays yices had reached step 12
  # in 20 minutes.
  - {name: w4h3, mode: bmc, depth: 32, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 3}}
  - {name: cover2, mode: cover, depth: 40, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 3}}
  # The same cover with the class value and the colour conversion's outputs cut (docs/formal.md
  # "Cut points"): the colour conversion (ROMs, matrix products), the window's data and the
  # stumps leave the model; the window's framing, the pipeline and the output slice stay.
  # Two whole frames at step 29 as uncut, in a tenth of the time.
  - {name: cover2_cut, mode: cover, depth: 40, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 3}, cutpoints: ["w:cls", "w:l8_q", "w:a8_q", "w:b8_q"]}

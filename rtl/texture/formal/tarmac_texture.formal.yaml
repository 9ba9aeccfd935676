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
  - {name: w4h3, mode: bmc, depth: 16, solver: yices, slow: true, parameters: {MAX_W: 4, MAX_H: 3}}
  # The cover with the class value a cut point (docs/formal.md "Cut points"): the colour
  # conversion, the window's data and the stumps leave the model; the window's framing, the
  # pipeline and the output slice stay.
  - {name: cover2_cut, mode: cover, depth: 40, solver: boolector, slow: true,
     parameters: {MAX_W: 4, MAX_H: 3}, cutpoints: ["w:cls"]}

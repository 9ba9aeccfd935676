# Formal binding of tarmac_harris: the shared video checker on its stream ports (docs/formal.md).
name: harris
core: harris
checker: tarmac_video_checker
forward: {IN_W: 8, OUT_W: 32, MAX_W: MAX_W, MAX_H: MAX_H, CW: XW, CH: YW, RESP: 20, RESP_IN: 10}
connect: {m_side: "1'b0"}
properties: [stable, reset, geom, resp, cover]
proofs:
  # Two whole output frames are reached at step 20 (cover2): depth 25 holds them.
  # The whole datapath, memories as registers (docs/formal.md "Memories as registers"); the
  # result-bank outputs, which no property reads, are cut, so the tile logic and its banks
  # leave the model (exact for these properties). With the memories as SMT arrays yices had
  # reached step 16 in 7 minutes.
  - {name: w4h4, mode: bmc, depth: 25, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_LOG2: 2},
     cutpoints: ["w:rd_data", "w:rd_frame", "w:res_frame", "w:res_tiles_x", "w:res_tiles_y"]}
  - {name: cover2, mode: cover, depth: 30, solver: yices, slow: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_LOG2: 2}}
  # The same with the response value a cut point (docs/formal.md "Cut points"): the products
  # of gradients, and the window data that feeds only them, leave the model; the stream's
  # control (window framing, pipeline, output slice) is the core's own. The result-bank
  # outputs no property reads are cut too (the tile logic and its banks leave the model), and
  # the memories are registers (`nomem`): boolector then passes depth 25 (two whole frames
  # need 21) in under a minute, where it stopped at step 19 before (docs/formal.md "Memories as registers").
  - {name: w4h4_cut, mode: bmc, depth: 25, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_LOG2: 2},
     cutpoints: ["w:r", "w:rd_data", "w:rd_frame", "w:res_frame", "w:res_tiles_x",
                 "w:res_tiles_y"]}
  - {name: cover2_cut, mode: cover, depth: 30, solver: boolector, slow: true, nomem: true,
     parameters: {MAX_W: 4, MAX_H: 4, TILE_LOG2: 2},
     cutpoints: ["w:r", "w:rd_data", "w:rd_frame", "w:res_frame", "w:res_tiles_x",
                 "w:res_tiles_y"]}

# Formal binding of tarmac_sart_top (docs/formal.md): its external AXI4-Stream ports on the
# shared video checker (each camera -> display) and the handshake rules (coefficient inputs,
# points output). Simulation only for now: every cocotb test of the top checks it.
name: sart
core: sart
checker: tarmac_sart_top_checker
forward: {MAX_W: MAX_W, MAX_H: MAX_H, CW: WW, CH: HW}
connect: {f_ir_w: reg_w, f_ir_h: reg_h, f_vis_w: "qv_out[QV_W-1 -: WW]", f_vis_h: "qv_out[24 +: HW]"}
properties: [stable, reset, geom]

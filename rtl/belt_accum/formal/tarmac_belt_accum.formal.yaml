# Formal binding of tarmac_belt_accum: the shared two-input join checker
# (rtl/common/formal/tarmac_join2_checker.sv), its g / m streams as the checker's a / b.
name: belt_accum
core: belt_accum
checker: tarmac_join2_checker
forward: {STAGES: 2}
connect:
  s_a_axis_tdata: s_g_axis_tdata
  s_a_axis_tvalid: s_g_axis_tvalid
  s_a_axis_tready: s_g_axis_tready
  s_a_axis_tuser: s_g_axis_tuser
  s_a_axis_tlast: s_g_axis_tlast
  s_b_axis_tdata: s_m_axis_tdata
  s_b_axis_tvalid: s_m_axis_tvalid
  s_b_axis_tready: s_m_axis_tready
  s_b_axis_tuser: s_m_axis_tuser
  s_b_axis_tlast: s_m_axis_tlast
  acc: u_join.acc                 # the join's (rtl/common/tarmac_join2.sv)
  keep: u_join.keep
  f_v: "{v2_q, v1_q}"
  f_out_valid: u_out.out_valid_q
  f_skid_valid: u_out.skid_valid_q
properties: [stable, reset, count, order, resp]
proofs:
  - {name: d10, mode: bmc, depth: 10, solver: yices}
  - {name: d24, mode: bmc, depth: 24, solver: yices, slow: true}

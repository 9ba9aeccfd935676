# Formal binding of tarmac_line_buffer (docs/formal.md "Adding properties to a core").
name: line_buffer
core: common/line_buffer
checker: tarmac_line_buffer_checker
forward: [DATA_W, MAX_W, LINES]
connect:
  f_out_valid: u_out.out_valid_q
  f_skid_valid: u_out.skid_valid_q
  f_skid_data: "u_out.skid_data_q[LINES*DATA_W+1:0]"
proofs:
  - {name: w4l3, mode: prove, depth: 8, parameters: {DATA_W: 2, MAX_W: 4, LINES: 3}}

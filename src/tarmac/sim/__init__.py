"""RTL simulation harness: cached Verilator builds, cocotb testbenches, AXI-Stream agents.

Import :mod:`tarmac.sim.runner` (caller side, no cocotb import needed) or
:mod:`tarmac.sim.axis` (inside a cocotb simulation). This package imports nothing heavy.
"""

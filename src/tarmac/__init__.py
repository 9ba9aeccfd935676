"""Tarmac: all-weather multispectral vision for driving assistance.

Streaming FPGA cores (``rtl/``), their bit-exact golden models (``tarmac.models``),
and the host software around them (calibration, tables, scenes, command line).
"""

__version__ = "0.1.0"

"""The SART system end to end (thesis §5.10, Fig. 5.31–5.41): ``tarmac run``.

Two cameras in, the Fusion Logic (LDF) applied frame by frame through ``tarmac.stages``,
the pilot's display (HMI) out, and a run report.

* :mod:`tarmac.sart.pipeline` — the frame loop and its pluggable stage list;
* :mod:`tarmac.sart.hmi` — the 1152×864 display frame and its 30 result lines (``docs/hmi.md``);
* :mod:`tarmac.sart.aircraft` — aircraft types and the wing / gear envelope (§6);
* :mod:`tarmac.sart.outputs` — MP4, PNGs, ``run.json`` and the HTML report.
"""

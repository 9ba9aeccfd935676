"""The host's fast path of :mod:`tarmac.slam.zncc`, kept as a name for callers of the old API.

The fast Numba kernel that lived here (11x11 only) is now the active-search model's one engine,
:func:`tarmac.models.active_search.zncc_map` (any PH x PW), which :func:`tarmac.slam.zncc.zncc_map`
runs; ``zncc_map`` and ``search`` here are those functions.
"""

from __future__ import annotations

from tarmac.slam.zncc import search, zncc_map  # noqa: F401  (re-exported)

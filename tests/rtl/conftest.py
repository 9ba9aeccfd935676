"""Fixtures of every RTL test: the stall combinations (see :mod:`tarmac.sim.check`).

``stalls2`` (input, output: all nine combinations), ``stalls3`` (two inputs and an output:
all 27), ``stalls_smoke2`` / ``stalls_smoke3`` (none everywhere, random everywhere: for the
heavier cases). The stream assertion and the framing rule live in :mod:`tarmac.sim.check`
(``assert_stream``, ``mismatch``, ``frames_to_beats``) so that tests, the RTL backends and
benches import one copy; the same lists (``STALLS2``, ...) serve ``pytest.mark.parametrize``
when a test combines stalls with other parameters.
"""

from __future__ import annotations

import pytest

from tarmac.sim.check import SMOKE2, SMOKE3, STALLS2, STALLS3, assert_stream, stall_id


@pytest.fixture(params=STALLS2, ids=stall_id)
def stalls2(request):
    """(input, output) stall kinds, every combination."""
    return request.param


@pytest.fixture(params=STALLS3, ids=stall_id)
def stalls3(request):
    """(input, second input, output) stall kinds, every combination."""
    return request.param


@pytest.fixture(params=SMOKE2, ids=stall_id)
def stalls_smoke2(request):
    return request.param


@pytest.fixture(params=SMOKE3, ids=stall_id)
def stalls_smoke3(request):
    return request.param



@pytest.fixture
def check_stream():
    """:func:`tarmac.sim.check.assert_stream`, for tests that prefer a fixture to an import."""
    return assert_stream

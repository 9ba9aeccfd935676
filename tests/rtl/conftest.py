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


def _stalls_fixture(params: list, doc: str):
    @pytest.fixture(params=params, ids=stall_id)
    def fixture(request):
        return request.param

    fixture.__doc__ = doc
    return fixture


stalls2 = _stalls_fixture(STALLS2, "(input, output) stall kinds, every combination.")
stalls3 = _stalls_fixture(STALLS3, "(input, second input, output) stall kinds, every combination.")
stalls_smoke2 = _stalls_fixture(SMOKE2, "(input, output): none everywhere, random everywhere.")
stalls_smoke3 = _stalls_fixture(SMOKE3, "Three ports: none everywhere, random everywhere.")


@pytest.fixture
def check_stream():
    """:func:`tarmac.sim.check.assert_stream`, for tests that prefer a fixture to an import."""
    return assert_stream

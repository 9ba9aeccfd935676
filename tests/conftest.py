"""Shared fixtures. Real data is reached only through :func:`shared_data`."""

from __future__ import annotations

import pytest

from tarmac.paths import DataNotFound, shared_data as _shared_data


@pytest.fixture
def shared_data():
    """Return a function ``relpath -> Path`` into ``../shared/data``.

    Skips the test with the reason when the folder or the file is absent.
    """

    def get(relpath: str):
        try:
            return _shared_data(relpath)
        except DataNotFound as exc:
            pytest.skip(str(exc))

    return get

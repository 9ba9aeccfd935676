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


@pytest.fixture(scope="session")
def belt_seq(tmp_path_factory):
    """A small camera-belt sequence (``tarmac scene --rig belt``: four quarter-size fisheye
    cameras, 4 frames, clear, 4 s along the route, occupancy truth), rendered once a session."""
    from tarmac.scene.generate import RIGS, generate_sequence

    root = tmp_path_factory.mktemp("beltseq") / "seq"
    generate_sequence(root, preset="clear", frames=4, seed=0, progress=False, scale=0.25, start=4.0,
                      cameras=RIGS["belt"])
    return root

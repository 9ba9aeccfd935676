"""Where things live: the repository, its RTL, and the shared real-data folder."""

from __future__ import annotations

import os
from pathlib import Path

#: Root of the source checkout (``src/tarmac/paths.py`` -> two levels up from ``src``).
REPO_ROOT = Path(__file__).resolve().parents[2]
RTL_DIR = REPO_ROOT / "rtl"
SYN_DIR = REPO_ROOT / "syn"
#: Per-parameter-set Verilator builds are cached here (ignored by git).
BUILD_DIR = Path(os.environ.get("TARMAC_BUILD_DIR", REPO_ROOT / "build"))


class DataNotFound(RuntimeError):
    """The shared real-data folder (``../shared/data``) is not available."""


def shared_data_dir() -> Path:
    """Return the shared real-data folder.

    Looked up in ``$TARMAC_DATA`` first, then ``../shared/data`` relative to the
    project root (the layout of the development machines and CI).

    Raises
    ------
    DataNotFound
        With the places searched, when no folder exists.
    """
    candidates = []
    env = os.environ.get("TARMAC_DATA")
    if env:
        candidates.append(Path(env))
    candidates.append(REPO_ROOT.parent / "shared" / "data")
    for c in candidates:
        if c.is_dir():
            return c
    raise DataNotFound(
        "shared real-data folder not found (looked in: "
        + ", ".join(str(c) for c in candidates)
        + "); set TARMAC_DATA to its location"
    )


def shared_data(relpath: str) -> Path:
    """Return a file or folder inside the shared data folder, checking it exists."""
    p = shared_data_dir() / relpath
    if not p.exists():
        raise DataNotFound(f"{relpath} is missing from the shared data folder {p.parent}")
    return p

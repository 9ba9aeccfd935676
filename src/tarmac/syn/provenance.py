"""Provenance of the synthesized sources (git): which commit, which files differ from it.

``snapshot_rtl`` extracts ``rtl/`` of a commit so that a committed report is made from
committed sources while others edit the work tree.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

from tarmac.errors import TarmacError
from tarmac.paths import BUILD_DIR, REPO_ROOT
from tarmac.syn.tools import rel

def source_provenance(sources: list[Path]) -> dict | None:
    """The commit the sources come from and which of them differ from it.

    Returns ``None`` outside a git checkout. A file outside the checkout (a snapshot taken
    with ``git archive``, a test fixture in a temporary folder) is listed as untracked.
    """
    def git(*args: str) -> str | None:
        try:
            p = subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True,
                               text=True, timeout=60, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return p.stdout.strip() if p.returncode == 0 else None

    head = git("rev-parse", "HEAD")
    if head is None:
        return None
    inside = [rel(s) for s in sources if not Path(rel(s)).is_absolute()]
    outside = [str(s) for s in sources if Path(rel(s)).is_absolute()]
    tracked = set((git("ls-files", "--", *inside) or "").splitlines()) if inside else set()
    modified: list[str] = []
    last = None
    if tracked:
        status = git("status", "--porcelain", "--", *sorted(tracked)) or ""
        modified = [ln[3:] for ln in status.splitlines() if ln.strip()]
        last = git("log", "-1", "--format=%H", "--", *sorted(tracked)) or None
    return {"head": head, "last_commit_touching_sources": last,
            "modified": modified, "not_tracked": [f for f in inside if f not in tracked],
            "outside_checkout": outside}


def snapshot_provenance(commit: str, paths: list[str]) -> dict:
    """Provenance of sources taken from a snapshot of ``commit`` (paths as in the commit)."""
    try:
        p = subprocess.run(["git", "-C", str(REPO_ROOT), "log", "-1", "--format=%H %s", commit,
                            "--", *paths], capture_output=True, text=True, timeout=60,
                           check=False)
        last = p.stdout.strip() or None
    except (OSError, subprocess.TimeoutExpired):
        last = None
    return {"snapshot_of_commit": commit, "last_commit_touching_sources": last}


def snapshot_rtl(rev: str) -> tuple[Path, str]:
    """Extract ``rtl/`` as of git revision ``rev`` into the build folder.

    Returns the snapshot's ``rtl`` folder and the full commit id, so that a report can be
    made from committed sources while others edit the work tree.
    """
    def git(*args: str, **kw) -> subprocess.CompletedProcess:
        try:
            return subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True,
                                  timeout=120, check=False, **kw)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise TarmacError(f"git {args[0]} failed: {exc}") from None

    p = git("rev-parse", "--verify", f"{rev}^{{commit}}", text=True)
    if p.returncode != 0:
        raise TarmacError(f"--rtl-rev {rev!r} is not a commit of {REPO_ROOT}")
    commit = p.stdout.strip()
    dest = BUILD_DIR / "synth" / "rtl_snapshots" / commit[:12]
    if not (dest / "rtl").is_dir():
        # A private temporary folder per call: two synth runs of one revision (two targets
        # side by side) may extract at the same time; the first to rename wins, the other
        # finds the same files there and drops its copy.
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=dest.name + ".", dir=dest.parent))
        try:
            arch = git("archive", "--format=tar", commit, "rtl")
            if arch.returncode != 0:
                raise TarmacError(f"git archive {commit[:12]} rtl failed: "
                                  f"{arch.stderr.decode(errors='replace').strip()}")
            with tarfile.open(fileobj=io.BytesIO(arch.stdout)) as tar:
                try:
                    tar.extractall(tmp, filter="data")
                except TypeError:  # Python < 3.10.12 has no extraction filters; git's own tar
                    tar.extractall(tmp)
            try:
                tmp.rename(dest)
            except OSError:
                if not (dest / "rtl").is_dir():
                    raise TarmacError(f"cannot create the RTL snapshot {dest}") from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return dest / "rtl", commit

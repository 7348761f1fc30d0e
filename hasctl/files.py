"""Writing output files: atomically (never half-written) and with the permissions the user's umask gives.

``tempfile.mkstemp`` creates its file with mode 0600 whatever the umask; a file moved into place from
it would keep that mode, so every writer here sets the mode a plainly created file would have.

Examples
--------
>>> import tempfile, pathlib, os, stat
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
>>> write_atomic(p, "hello")
>>> p.read_text(), stat.S_IMODE(os.stat(p).st_mode) == 0o666 & ~umask()
('hello', True)
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["write_atomic", "write_atomic_with", "umask", "check_writable"]


def umask() -> int:
    """The process's umask (read without changing it for longer than a call)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic_with(path, writer: Callable[[str], None], *, mode: int = 0o666) -> None:
    """``writer(tmp)`` writes a temporary file beside ``path``, which then replaces ``path`` in one step,
    with ``mode`` under the umask."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, mode & ~umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path, data: str | bytes, *, mode: int = 0o666) -> None:
    """Write text or bytes to ``path`` atomically (:func:`write_atomic_with`)."""
    def writer(tmp):
        with open(tmp, "wb" if isinstance(data, bytes) else "w") as fh:
            fh.write(data)
    write_atomic_with(path, writer, mode=mode)


def check_writable(path) -> Path:
    """Make sure the folder ``path`` exists (creating it) and a file can be written in it; OSError
    with the reason otherwise.  Called before any work, so that a run is not lost to its output."""
    p = Path(path)
    p.mkdir(parents=True, exist_ok=True)
    fd, probe = tempfile.mkstemp(dir=p, prefix=".probe-")
    os.close(fd)
    os.unlink(probe)
    return p

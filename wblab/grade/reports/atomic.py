"""Atomic file writes: every report (and every per-student result file) appears whole or not at
all, so an interrupted grading run never leaves a half-written grade file behind.

The bytes go to a temporary file in the *same directory* (a rename is only atomic within one
file system), are flushed and fsync'ed, and the temporary file is then renamed over the target
with :func:`os.replace`. On any failure the temporary file is removed and the old target, if there
was one, is left exactly as it was.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from wblab.errors import WblabError


def _umask() -> int:
    """The process umask, read without changing it (``os.umask`` sets it, which races with
    threads); Linux shows it in /proc, elsewhere assume the common 022."""
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    return 0o022


def _fsync_dir(directory: Path) -> None:
    """Make the rename itself durable; some file systems cannot fsync a directory (harmless)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, creating missing parent directories.

    Parameters
    ----------
    path : Path or str
        The file to (re)place. An existing file keeps its permission bits; a new one gets
        0666 & ~umask, as :func:`open` would give it (``mkstemp`` alone would give 0600).
    data : bytes
        The complete new contents.

    Raises
    ------
    WblabError
        One line naming ``path`` when the directory cannot be created or the file written;
        the old file is then untouched and no temporary file is left.
    """
    target = Path(path)
    directory = target.parent
    tmp: str | None = None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~_umask()
        # A dot-prefixed name keeps the temporary file out of globs like ``*.json``.
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:100]}.", suffix=".tmp", dir=directory)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fchmod(fh.fileno(), mode)
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise WblabError(f"{target}: cannot write ({exc.strerror or exc})") from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    _fsync_dir(directory)


def atomic_write_text(path: Path | str, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`).

    The text is written as given: no newline translation, so the bytes are the same on every
    platform (CSV writers put their own ``\\r\\n``).
    """
    try:
        data = text.encode(encoding)
    except UnicodeEncodeError as exc:
        raise WblabError(f"{path}: cannot write: the text is not encodable as {encoding} ({exc.reason})") from None
    atomic_write_bytes(path, data)

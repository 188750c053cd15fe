"""The private copy of a submission that the sandbox loads, so the student's code never sees (or
changes) the original, the folder around it, or anything a link in it points to.

The copy is taken by the grader, often as root, from files the student chose, so it follows
nothing: symlinks, devices, FIFOs and hard-linked files are skipped (a link to a rubric would
otherwise be copied with root's eyes), each file is opened without following links and checked to
be the same inode that was listed, and size, count and depth are bounded.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict

MAX_FILES = 200
MAX_BYTES = 20 << 20
MAX_DEPTH = 8
_SKIP_DIRS = {"__pycache__", ".git", ".ipynb_checkpoints"}


def _refuse(message: str) -> SubmissionFailed:
    return SubmissionFailed(Verdict("import_error", message))


def entry_name(submission: Path, kind: str, entry: str | None = None) -> str:
    """The file the runner loads, relative to the copy's root; SubmissionFailed if there is none.
    ``entry`` is the controller's file name in the folder ``submission`` as discovery found it
    (wblab.grade.discovery: the file that defines ``class Controller``, or the one .m)."""
    if entry is not None and submission.is_dir():
        if "/" in entry or entry in ("", ".", "..") or "\0" in entry:
            raise ValueError(f"entry must be a file name, not {entry!r}")
        want = ".py" if kind == "python" else ".m"
        if not entry.lower().endswith(want):
            raise _refuse(f"{entry}: expected a {'Python' if kind == 'python' else 'MathScript'} "
                          f"{want} file")
        if not os.path.lexists(submission / entry):
            raise _refuse(f"the submission has no {entry}")
        return entry
    if kind == "python":
        if submission.is_dir():
            if not (submission / "controller.py").is_file():
                raise _refuse("the submission has no controller.py (expected a folder holding "
                              "controller.py, or the file itself)")
            return "controller.py"
        if submission.suffix != ".py":
            raise _refuse(f"{submission.name}: expected a Python file controller.py")
        return submission.name
    if kind == "mathscript":
        if submission.is_dir():
            scripts = sorted(p.name for p in submission.iterdir() if p.suffix == ".m" and p.is_file())
            if "controller.m" in scripts:
                return "controller.m"
            if len(scripts) != 1:
                raise _refuse("the submission must hold exactly one MathScript .m file "
                              f"(found {len(scripts)})")
            return scripts[0]
        if submission.suffix != ".m":
            raise _refuse(f"{submission.name}: expected a MathScript .m file")
        return submission.name
    raise ValueError(f"unknown submission kind {kind!r}")


class _Budget:
    def __init__(self) -> None:
        self.files = 0
        self.bytes = 0


def _copy_file(src: Path, dest: Path, listed: os.stat_result, budget: _Budget) -> None:
    if listed.st_nlink != 1:
        return  # a hard link may be another file's content under the student's name
    budget.files += 1
    if budget.files > MAX_FILES:
        raise _refuse(f"the submission has more than {MAX_FILES} files")
    fd = os.open(src, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        st = os.fstat(fd)
        if (st.st_dev, st.st_ino) != (listed.st_dev, listed.st_ino) or not stat.S_ISREG(st.st_mode):
            return  # swapped between listing and opening
        budget.bytes += st.st_size
        if budget.bytes > MAX_BYTES:
            raise _refuse(f"the submission is larger than {MAX_BYTES >> 20} MiB")
        data = b""
        while len(data) <= st.st_size:
            chunk = os.read(fd, st.st_size + 1 - len(data))
            if not chunk:
                break
            data += chunk
    finally:
        os.close(fd)
    with open(dest, "xb") as out:
        out.write(data[: st.st_size])
    os.chmod(dest, 0o400)


def _copy_dir(src: Path, dest: Path, depth: int, budget: _Budget) -> None:
    if depth > MAX_DEPTH:
        return
    os.mkdir(dest, 0o700)
    with os.scandir(src) as entries:
        for entry in sorted(entries, key=lambda e: e.name):
            st = entry.stat(follow_symlinks=False)
            if stat.S_ISDIR(st.st_mode):
                if entry.name not in _SKIP_DIRS:
                    _copy_dir(Path(entry.path), dest / entry.name, depth + 1, budget)
            elif stat.S_ISREG(st.st_mode):
                _copy_file(Path(entry.path), dest / entry.name, st, budget)
            # symlinks, sockets, FIFOs, devices: not part of a submission
    os.chmod(dest, 0o500)


def copy_submission(submission: Path, dest: Path, kind: str, entry: str | None = None) -> str:
    """Copy ``submission`` (a folder or one file) to the new folder ``dest``; return the entry
    file's name. Files end up 0400, folders 0500 (the caller chowns them to the sandbox's uid)."""
    try:
        st = os.lstat(submission)
    except OSError:
        raise _refuse(f"{submission.name}: no such submission") from None
    if stat.S_ISLNK(st.st_mode):
        raise _refuse(f"{submission.name}: the submission is a symbolic link (not followed)")
    entry = entry_name(submission, kind, entry)
    budget = _Budget()
    if stat.S_ISDIR(st.st_mode):
        _copy_dir(submission, dest, 0, budget)
    else:
        os.mkdir(dest, 0o700)
        _copy_file(submission, dest / entry, st, budget)
        os.chmod(dest, 0o500)
    if not (dest / entry).is_file():
        raise _refuse(f"{entry}: not a regular file (links are not followed)")
    return entry


def chown_tree(root: Path, uid: int, gid: int) -> None:
    """Give the copy to the sandbox's uid (its other bits stay 0, so other sandboxes cannot read it)."""
    for dirpath, dirnames, filenames in os.walk(root):
        os.chown(dirpath, uid, gid, follow_symlinks=False)
        for name in filenames:
            os.chown(os.path.join(dirpath, name), uid, gid, follow_symlinks=False)

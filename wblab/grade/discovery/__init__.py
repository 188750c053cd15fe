"""Finding what to grade: a class folder, one submission, or an LMS download.

:func:`discover_class` accounts for **every** entry of a class folder: each is a
:class:`~.finder.Submission` (graded, possibly as ``no_submission``) or a :class:`NotGraded`
with the reason (an empty folder, notes.txt, a link, a hidden file), which the class table and
the summary list. Ids are unique and stable: a folder's name or a file's name without its
``.py``/``.m``; when several entries would share an id, the files among them keep their whole
name (``x/``, ``x.py``, ``x~1.py`` → ``x``, ``x.py``, ``x~1``), and any clash left gets
``~2``, ``~3``… in the order of the entries' names.

Whether a folder given on the command line is one submission or a class: it is one submission
if it holds ``controller.py`` at its top level, or has no subfolder and exactly one controller
(a ``.py`` defining ``class Controller``, or a ``.m``) at its top level; otherwise it is a class,
one entry per student (so a class of one student folder is still a class). In the Gradescope and PrairieLearn modes the
upload is always one submission, wrapping folders and all.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field, replace
from pathlib import Path

from wblab.errors import WblabError
from wblab.grade.discovery.finder import Submission, content_hash, find_submission
from wblab.grade.discovery.safe_io import walk

__all__ = ["Discovery", "NotGraded", "Submission", "content_hash", "discover", "discover_class",
           "find_submission", "is_one_submission"]


@dataclass(frozen=True)
class NotGraded:
    """An entry of a class folder that is not a student's submission, and why."""

    entry: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        return {"entry": self.entry, "reason": self.reason}


@dataclass
class Discovery:
    submissions: list[Submission] = field(default_factory=list)
    not_graded: list[NotGraded] = field(default_factory=list)


def _hidden(name: str) -> bool:
    return name.startswith(".") or name.startswith("__")


def is_one_submission(folder: Path, kind: str = "any") -> bool:
    """A folder is one submission if it holds ``controller.py`` (or ``kinematics.py``,
    ``dynamics.py``, ``answers.toml``: a student's folder keeps several labs) at its top level, or if it has
    no subfolder and exactly one controller at its top level (a .py defining class Controller,
    or a .m). Otherwise it is a class (whose entries may be single files such as ``zoe.py``).
    For a labs 1–4 rubric read ``kinematics.py`` / ``dynamics.py`` / ``answers.toml`` and the
    names they define for the controller's."""
    from wblab.grade.discovery.finder import ANSWERS_FILE, MAX_PARSE, defines_target, target_of
    from wblab.grade.discovery.safe_io import Unreadable, read_regular
    from wblab.grade.lms import canvas, gradescope_export

    if os.path.lexists(Path(folder) / gradescope_export.METADATA) or canvas.looks_like_canvas(Path(folder)):
        return False  # an LMS download: a class
    try:
        with os.scandir(folder) as it:
            entries = [e for e in it if not _hidden(e.name)]
    except OSError:
        return False
    target = target_of(kind)
    named = ANSWERS_FILE if kind == "answers" else target.file_name
    candidates, folders = 0, 0
    for e in entries:
        try:
            st = e.stat(follow_symlinks=False)
        except OSError:
            continue
        suffix = Path(e.name).suffix.lower()
        if stat.S_ISDIR(st.st_mode):
            folders += 1
        elif not stat.S_ISREG(st.st_mode):
            continue
        elif e.name.lower() in (named, *_NAMED_FILES):  # a student's folder, whatever the lab
            return True
        elif kind == "answers":
            continue
        elif suffix == ".m" and named == "controller.py":
            candidates += 1
        elif suffix == ".py":
            try:
                candidates += bool(defines_target(read_regular(e.path, MAX_PARSE, st), target))
            except Unreadable:
                pass
    return candidates == 1 and folders == 0


_NAMED_FILES = ("controller.py", "kinematics.py", "dynamics.py", "answers.toml")


def _single_id(p: Path) -> str:
    p = Path(os.path.abspath(p))
    if p.is_file() and p.name.lower() in _NAMED_FILES:  # the student is the folder it is in
        return p.parent.name
    return p.stem if p.is_file() else p.name


_FILES = {"answers": ".toml", "kinematics": ".py", "dynamics": ".py"}


def _class_entries(folder: Path, kind: str, found: list, skipped: list[NotGraded]) -> None:
    from wblab.grade.lms import class_entries_hook

    if class_entries_hook(folder, kind, found, skipped):
        return
    try:
        with os.scandir(folder) as it:
            children = sorted(it, key=lambda e: e.name)
    except OSError as exc:
        raise WblabError(f"{folder}: the folder cannot be listed ({exc.strerror})") from None
    for e in children:
        label = e.name
        try:
            st = e.stat(follow_symlinks=False)
        except OSError as exc:
            skipped.append(NotGraded(label, f"cannot be read ({exc.strerror})"))
            continue
        if _hidden(e.name):
            skipped.append(NotGraded(label, "hidden (its name starts with '.' or '__')"))
        elif stat.S_ISLNK(st.st_mode):
            skipped.append(NotGraded(label, "a symbolic link (links are not followed)"))
        elif stat.S_ISDIR(st.st_mode):
            listing = walk(Path(e.path))
            if not listing.files and not listing.others and not listing.folders and not listing.refused:
                skipped.append(NotGraded(label + "/", "an empty folder"))
            else:
                found.append((e.name, e.name, Path(e.path)))
        elif stat.S_ISREG(st.st_mode):
            suffix = Path(e.name).suffix.lower()
            if suffix == ".toml" and kind == "answers" and e.name.lower() == "gains.toml":
                skipped.append(NotGraded(label, "a .m controller's gains (Lab 7), not answers"))
            elif suffix in (".py", ".m") or (suffix == ".toml" and kind == "answers"):
                found.append((Path(e.name).stem, e.name, Path(e.path)))
            elif suffix == ".zip":
                from wblab.grade.lms import zip_entry

                zip_entry(Path(e.path), found, skipped, kind=kind)
            else:
                skipped.append(NotGraded(label, "not a submission (a student's submission is a "
                                                f"folder, a {_FILES.get(kind.partition(':')[0], '.py or .m')} file, or a .zip)"))
        else:
            skipped.append(NotGraded(label, "not a regular file or folder"))


def unique_ids(found: list[tuple[str, str, object]]) -> list[tuple[str, object]]:
    """(base id, entry name, payload) → (unique id, payload), stable (see the module doc)."""
    by_base: dict[str, list] = {}
    for base, name, payload in found:
        by_base.setdefault(base, []).append((name, payload))
    first: list[tuple[str, str, object]] = []
    for base, items in by_base.items():
        if len(items) == 1:
            first.append((base, items[0][0], items[0][1]))
        else:
            for name, payload in items:
                first.append((base if name == base else name, name, payload))
    taken: dict[str, int] = {}
    out: list[tuple[str, object]] = []
    for sid, name, payload in sorted(first, key=lambda x: (x[0], x[1])):
        n = taken.get(sid, 0)
        taken[sid] = n + 1
        if n:
            k = n + 1
            while f"{sid}~{k}" in taken:
                k += 1
            taken[f"{sid}~{k}"] = 1
            sid = f"{sid}~{k}"
        out.append((sid, payload))
    return out


def discover_class(paths: list[Path], kind: str = "any") -> Discovery:
    """The submissions under ``paths`` (sorted by id) and the entries that are not submissions.

    Raises WblabError for a path that does not exist, or when nothing at all was found."""
    found: list[tuple[str, str, object]] = []
    skipped: list[NotGraded] = []
    for raw in paths:
        p = Path(raw)
        if not os.path.lexists(p):
            raise WblabError(f"{p}: no such file or folder")
        if p.is_symlink():
            raise WblabError(f"{p}: a symbolic link (give the folder or file itself)")
        if p.is_file():
            if p.suffix.lower() == ".zip":
                from wblab.grade.lms import zip_entry

                zip_entry(p, found, skipped, top=True, kind=kind)
            else:
                found.append((_single_id(p), p.name, p))
        elif is_one_submission(p, kind):
            found.append((_single_id(p), p.name, p))
        else:
            _class_entries(p, kind, found, skipped)
    out = []
    for sid, payload in unique_ids(found):
        if isinstance(payload, Submission):
            out.append(replace(payload, id=sid))
            continue
        try:
            out.append(find_submission(sid, payload, kind))
        except Exception as exc:  # one odd folder must not stop the class: it is this student's
            out.append(Submission(sid, Path(payload), "", "", "the grader could not read this "
                                  f"submission ({type(exc).__name__}: {exc})", infrastructure=True,
                                  source=Path(payload).name))
    out.sort(key=lambda s: s.id)
    if not out and not skipped:
        raise WblabError(f"{', '.join(map(str, paths))}: no submissions found (expected a folder per "
                         "student holding a controller (.py or .m), or such files)")
    return Discovery(out, skipped)


def discover(paths: list[Path], kind: str = "any") -> list[Submission]:
    """The submissions under ``paths``, sorted by id (the entries that are not submissions are
    dropped here: use :func:`discover_class` to list them)."""
    d = discover_class(paths, kind)
    if not d.submissions:
        why = "; ".join(f"{n.entry}: {n.reason}" for n in d.not_graded[:5])
        raise WblabError(f"{', '.join(map(str, paths))}: no submissions found ({why})")
    return d.submissions

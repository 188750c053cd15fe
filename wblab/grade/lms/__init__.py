"""LMS downloads read as they come, and zips in a class folder unpacked safely.

* **Canvas** "Download Submissions" (a zip, or its unpacked folder): flat files named, by Canvas's
  own code (instructure/canvas-lms ``lib/content_zipper.rb``), ``<name>[_LATE]_<user id>_<file
  id>_<file name>`` — ``<name>`` is the student's sortable name lower-cased with everything but
  letters, digits and ``_`` removed, ``<user id>`` the Canvas user id (``anon_<id>`` when the
  assignment is anonymous), ``<file id>`` the attachment's id. Files are grouped per student by
  the user id; a re-uploaded file Canvas renamed ``controller-1.py`` is a resubmission of
  ``controller.py``, and only the latest (highest file id) is kept. See :mod:`.canvas`.
* **Gradescope** "Export Submissions": a folder per submission ``submission_<id>/`` and a
  ``submission_metadata.yml`` naming its submitters. See :mod:`.gradescope_export`.
* A ``.zip`` in a class folder is one student's submission (id: its name without ``.zip``),
  unpacked by :func:`.unzip.safe_extract`.

Unpacked and regrouped files go to a private temporary folder removed when wblab exits.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

_STAGING: list[str] = []


def staging_dir(prefix: str) -> Path:
    """A new private folder (0700) that lives until this process exits."""
    d = tempfile.mkdtemp(prefix=f"wblab-{prefix}-")
    if not _STAGING:
        atexit.register(lambda: [shutil.rmtree(p, ignore_errors=True) for p in _STAGING])
    _STAGING.append(d)
    return Path(d)


def _has_code(folder: Path, kind: str) -> bool:
    from wblab.grade.discovery.safe_io import walk

    listing = walk(folder)
    wanted = (".toml",) if kind == "answers" else (".py", ".m")
    return bool(listing.refused) or any(f.rel.lower().endswith(wanted) for f in listing.files)


def class_entries_hook(folder: Path, kind: str, found: list, skipped: list) -> bool:
    """Fill ``found``/``skipped`` if ``folder`` is an LMS download; False if it is a plain class."""
    from wblab.grade.lms import canvas, gradescope_export

    if os.path.lexists(folder / gradescope_export.METADATA):
        gradescope_export.entries(folder, kind, found, skipped)
        return True
    if canvas.looks_like_canvas(folder):
        canvas.entries(folder, kind, found, skipped)
        return True
    return False


def zip_entry(path: Path, found: list, skipped: list, top: bool = False, kind: str = "any") -> None:
    """A .zip in a class folder (one student's), or given on the command line (a class)."""
    from wblab.grade.discovery import NotGraded, is_one_submission
    from wblab.grade.discovery.finder import Submission
    from wblab.grade.lms.unzip import CLASS_LIMITS, STUDENT_LIMITS, UnsafeZip, safe_extract

    dest = staging_dir("zip") / "unpacked"
    os.mkdir(dest, 0o700)
    try:
        notes = safe_extract(path, dest, **(CLASS_LIMITS if top else STUDENT_LIMITS))
    except UnsafeZip as exc:
        if top:
            from wblab.errors import WblabError

            raise WblabError(f"{path}: the zip {exc}") from None
        found.append((path.stem, path.name, Submission(path.stem, path, "", "", f"{path.name}: the zip "
                                                       f"{exc}", verdict="import_error",
                                                       source=path.name)))
        return
    if top:
        from wblab.grade.discovery import _class_entries

        root = dest
        inner = [p for p in root.iterdir() if not p.name.startswith((".", "__"))]
        if len(inner) == 1 and inner[0].is_dir() and not is_one_submission(root, kind):
            root = inner[0]  # the one folder a zip of a folder holds
        if is_one_submission(root, kind):
            found.append((path.stem, path.name, root))
        else:
            _class_entries(root, kind, found, skipped)
        for n in notes:
            skipped.append(NotGraded(f"{path.name}: {n.split(':')[0]}", n.split(": ", 1)[-1]))
        return
    if not _has_code(dest, kind):
        what = "answers.toml" if kind == "answers" else ".py or .m file"
        skipped.append(NotGraded(path.name, f"a .zip with no {what} in it"))
        return
    found.append((path.stem, path.name, dest))

"""``--format json``: the whole grading run, every field of every record, as strict JSON.

Shape (keys sorted in the file; lists keep their order)::

    {"schema": "wblab-grade/1", "wblab_version": "0.1.0", "complete": true,
     "rubric": {"name", "path", "hash", "lab"},
     "students": [{"id", "score", "max_score", "verdict", "message", "kind", "isolation",
                   "execution_time", "stdout", "stderr", "submission_hash", "infrastructure_error",
                   "checks": [{"name", "scenario", "score", "max_score", "passed", "measured",
                               "bound", "message", "visibility", "metric", "signal", "edge_time"}]}],
     "statistics": {...}}   # the class statistics (class_stats.py), when the command computed them

That is :meth:`GradeRun.to_dict` plus a schema tag, with three guarantees: students are sorted by
id (a run's completion order depends on ``--jobs``; the file must not); NaN and ±Inf never appear
(JSON has no such values; a non-finite measured value or bound becomes ``null`` and the check's
message says so, any other non-finite number becomes ``null``); and text is cleaned of characters
that could corrupt or disguise it, with each string capped at :data:`MAX_TEXT` characters.
"""

from __future__ import annotations

import json
import numbers
from pathlib import Path
from typing import Any

from wblab.grade.reports.atomic import atomic_write_text
from wblab.grade.reports.sanitize import clean_text, finite_or_none
from wblab.grade.results import CheckResult, GradeRun, StudentResult

from wblab.grade.results import GRADE_SCHEMA as SCHEMA  # noqa: E402
MAX_TEXT = 65_536  # per string: a student's printed output is capped by the sandbox anyway


def _plain(value: Any) -> Any:
    """``value`` with only JSON types inside: non-finite numbers → None, text cleaned."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return finite_or_none(value)
    return clean_text(value, MAX_TEXT, multiline=True)


def check_dict(check: CheckResult) -> dict[str, Any]:
    """One check as JSON-ready data; a non-finite measured value or bound is null, and said."""
    d = check.to_dict()
    notes = []
    for key in ("measured", "bound"):
        v = d.get(key)
        if v is not None and finite_or_none(v) is None:
            notes.append(f"{key} value {v!r} is not a finite number (reported as null)")
            d[key] = None
    if notes:
        d["message"] = f"{d.get('message', '')} [{'; '.join(notes)}]".strip()
    return _plain(d)


def student_dict(student: StudentResult) -> dict[str, Any]:
    """One student's record as JSON-ready data (also what a per-student result file holds)."""
    d = student.to_dict()
    d["checks"] = [check_dict(c) for c in student.checks]
    return _plain(d)


def run_dict(run: GradeRun) -> dict[str, Any]:
    """The whole run as JSON-ready data, students sorted by id."""
    d = run.to_dict()
    d["schema"] = SCHEMA
    students = sorted(run.students, key=lambda s: (str(s.id), s.submission_hash))
    d["students"] = [student_dict(s) for s in students]
    return _plain(d)


def dumps(data: Any) -> str:
    """Strict, deterministic JSON text: sorted keys, 2-space indent, UTF-8 kept readable, a final
    newline; ``allow_nan=False`` so a non-finite number that slipped through is an error, never
    an invalid file."""
    return json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_json(run: GradeRun, path: Path | str) -> None:
    """Write the whole run as JSON to ``path`` (atomically)."""
    atomic_write_text(path, dumps(run_dict(run)))


def write_student_json(student: StudentResult, path: Path | str) -> None:
    """Write one student's record as JSON to ``path`` (atomically), e.g. a per-student result
    file that a resumed run reads back with :meth:`StudentResult.from_dict`."""
    atomic_write_text(path, dumps(student_dict(student)))

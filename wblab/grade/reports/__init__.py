"""Report writers for ``wblab grade --format … --out …``: pure functions from a
:class:`~wblab.grade.results.GradeRun` (or one :class:`~wblab.grade.results.StudentResult`) to a
file, each deterministic (same records → same bytes) and atomic (:mod:`.atomic`).

=============  ==========================================  ========================================
format         writer                                      file
=============  ==========================================  ========================================
``json``       :func:`.json_report.write_json`             the whole run, strict JSON
``gradescope`` :func:`.gradescope.write_gradescope`        one student's Gradescope results.json
``csv``        :func:`.csv_report.write_csv`               one row per student, a column per check
``canvas``     :func:`.csv_report.write_canvas_csv`        Canvas gradebook import CSV
``junit``      :func:`.junit.write_junit`                  JUnit XML for CI
=============  ==========================================  ========================================

:func:`.student_report.write_student_report` writes a folder per student (PNGs and summary.md),
the pictures drawn by :mod:`.report_plots`; it needs matplotlib and is imported only when used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wblab.errors import WblabError
from wblab.grade.reports.atomic import atomic_write_bytes, atomic_write_text
from wblab.grade.reports.csv_report import write_canvas_csv, write_csv
from wblab.grade.reports.gradescope import (GRADESCOPE_LAYOUT, RUN_AUTOGRADER, gradescope_paths,
                                            write_gradescope)
from wblab.grade.reports.json_report import write_json, write_student_json
from wblab.grade.reports.junit import write_junit
from wblab.grade.reports.sanitize import safe_filename
from wblab.grade.results import GradeRun

FORMATS = ("json", "gradescope", "csv", "canvas", "junit")

# The keyword options each format takes (anything else is a one-line error, not a TypeError).
OPTIONS: dict[str, tuple[str, ...]] = {
    "json": (),
    "gradescope": ("student", "stdout_visibility", "visibility"),
    "csv": (),
    "canvas": ("assignment", "points_possible", "sis_login_ids", "roster"),
    "junit": (),
}

__all__ = ["FORMATS", "OPTIONS", "GRADESCOPE_LAYOUT", "RUN_AUTOGRADER", "atomic_write_bytes",
           "atomic_write_text", "gradescope_paths", "safe_filename", "write_canvas_csv",
           "write_csv", "write_gradescope", "write_json", "write_junit", "write_report",
           "write_student_json", "write_student_report"]


def _gradescope(run: GradeRun, path: Path | str, student: str | None = None, **options: Any) -> None:
    """Gradescope's file is per submission: pick the run's only student, or ``student=<id>``."""
    if student is not None:
        chosen = [s for s in run.students if s.id == student]
        if not chosen:
            raise WblabError(f"--format gradescope: no student {student!r} in this run")
    else:
        chosen = run.students
    if len(chosen) != 1:
        raise WblabError("--format gradescope writes one submission's results.json; this run has "
                         f"{len(chosen)} students (grade one submission, or use --gradescope)")
    write_gradescope(chosen[0], path, **options)


_WRITERS = {"json": write_json, "gradescope": _gradescope, "csv": write_csv,
            "canvas": write_canvas_csv, "junit": write_junit}


def write_report(fmt: str, run: GradeRun, path: Path | str, **options: Any) -> None:
    """Write ``run`` to ``path`` in format ``fmt`` (one of :data:`FORMATS`).

    Parameters
    ----------
    fmt : str
        The format name.
    run : GradeRun
        The graded class (for ``gradescope``: a run holding one student, or pass ``student``).
    path : Path or str
        The file to write (atomically; missing parent folders are created).
    **options
        Per-format options, see :data:`OPTIONS` (e.g. ``assignment="Lab 6"`` for ``canvas``).

    Raises
    ------
    WblabError
        An unknown format or option, or a file that cannot be written.
    """
    if fmt not in _WRITERS:
        raise WblabError(f"unknown report format {fmt!r}; expected one of: {', '.join(FORMATS)}")
    unknown = sorted(set(options) - set(OPTIONS[fmt]))
    if unknown:
        allowed = ", ".join(OPTIONS[fmt]) or "none"
        raise WblabError(f"report format {fmt!r} has no option {unknown[0]!r} (options: {allowed})")
    _WRITERS[fmt](run, path, **options)


def __getattr__(name: str):
    # matplotlib (and numpy) only when a student report is actually written.
    if name == "write_student_report":
        from wblab.grade.reports.student_report import write_student_report

        return write_student_report
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

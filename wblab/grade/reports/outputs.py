"""Where ``--out`` and ``--report-dir`` go: checked before anyone is graded (a run of an hour
must not end in "cannot write"), and ``-`` for standard output."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from wblab.errors import WblabError

STDOUT = "-"


def _check_writable_under(option: str, folder: Path) -> None:
    """One line naming ``option`` when ``folder``, or its nearest ancestor that exists, is a file
    or not writable. Missing folders are created when the report is written, so the nearest one
    that exists decides."""
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise WblabError(f"{option}: {folder} is a file, not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise WblabError(f"{option}: the folder {folder} is not writable")


def check_outs(formats: list[str], outs: list[Path]) -> None:
    """One line naming the first ``--out`` that cannot be written: a folder, a parent that is a
    file or not writable, the same file twice, or ``-`` more than once."""
    seen: dict[str, str] = {}
    for fmt, out in zip(formats, outs):
        text = str(out)
        if text == STDOUT:
            if STDOUT in seen:
                raise WblabError("--out -: standard output can take only one report")
            seen[STDOUT] = fmt
            continue
        p = Path(text)
        key = os.path.abspath(text)
        if key in seen:
            raise WblabError(f"--out {text}: given twice (for {seen[key]} and {fmt})")
        seen[key] = fmt
        if p.is_dir():
            raise WblabError(f"--out {text}: a folder; expected a file name for the {fmt} report")
        _check_writable_under(f"--out {text}", Path(os.path.abspath(text)).parent)


def check_report_dir(folder: Path) -> None:
    """One line when ``--report-dir`` cannot be the folder it must be: a file, under a file, or
    in a folder that is not writable. Checked before anyone is graded, as ``--out`` is: found
    afterwards, every student's record would already say their report could not be written."""
    text = str(folder)
    if folder.exists() and not folder.is_dir():
        raise WblabError(f"--report-dir {text}: not a folder")
    _check_writable_under(f"--report-dir {text}", Path(os.path.abspath(text)))


def write_out(fmt: str, run, out: Path | str, **options: Any) -> None:
    """Write one report to ``out``, or to standard output for ``-``."""
    from wblab.grade.reports import write_report

    if str(out) != STDOUT:
        write_report(fmt, run, out, **options)
        return
    with tempfile.TemporaryDirectory(prefix="wblab-out-") as tmp:
        path = Path(tmp) / "report"
        write_report(fmt, run, path, **options)
        data = path.read_bytes()
    sys.stdout.flush()
    try:
        sys.stdout.buffer.write(data)
    except AttributeError:  # a text-only stream (tests)
        sys.stdout.write(data.decode("utf-8"))
    sys.stdout.flush()

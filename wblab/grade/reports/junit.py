"""``--format junit``: JUnit XML for CI (GitLab, Jenkins, GitHub test reporters).

Valid against the strict Apache Ant JUnit schema (windyroad/JUnit-Schema ``JUnit.xsd``, kept in
``tests/schemas/JUnit.xsd`` and checked in a test), which is what Jenkins, GitLab and most CI
reporters accept. That schema allows no attributes on ``<testsuites>``, and requires on each suite
``package``, ``id``, ``timestamp`` (ISO 8601, no time zone), ``hostname``, ``tests``,
``failures``, ``errors`` and ``time``, a ``<properties>`` element first and ``<system-out>`` and
``<system-err>`` last, and ``time`` on every testcase. Layout::

    <testsuites>
      <testsuite name="<student id>" package="wblab.<rubric>" id="<n>" timestamp= hostname=
                 tests= failures= errors= skipped= time=>
        <properties> score, max_score, verdict, isolation, rubric, rubric_hash, wblab_version </properties>
        <testcase classname="<student id>" name="submission" time="<execution time>">  ← always first
          <error type="<verdict kind>" message="<verdict message>"/>      ← only if verdict ≠ ok
        </testcase>
        <testcase classname="<student id>.<scenario>" name="<check name>" time="0.000">
          <failure type="<metric>" message="<check message>">details</failure>  ← if it failed
          <skipped message="not scored: …"/>                  ← if it could not run (not scored)
        </testcase>
        …
        <system-out>what the student's code printed</system-out><system-err>…</system-err>
      </testsuite>

``timestamp`` and ``hostname`` are the run's (when and where it was graded), recorded in the run so
the same records still give the same bytes. The flight's time is the ``submission`` testcase's;
a check is computed from the flight afterwards, so its own ``time`` is 0.

Decision for broken submissions: one testcase ``submission`` per student carries the verdict as
an ``<error>`` (so a broken submission counts once in ``errors``), and every rubric check is still
its own testcase, ``<skipped>`` with the engine's message ("not scored: …") when it could not run.
Every student's suite therefore has the same testcases, whatever happened, which keeps CI
dashboards comparable from run to run. Students are sorted by id.

Hostile text (ids from folder names, messages from a student's exception) cannot break the file:
characters XML 1.0 forbids are removed, ElementTree escapes the rest (``]]>`` is harmless since
no CDATA is written), attributes are capped at :data:`MAX_ATTR` characters and element text at
:data:`MAX_TEXT`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from wblab.grade.reports.atomic import atomic_write_bytes
from wblab.grade.reports.sanitize import clean_text, finite_or_none, fmt_number
from wblab.grade.results import CheckResult, GradeRun, StudentResult, is_not_scored

MAX_ATTR = 1_000
MAX_TEXT = 8_000


def _a(text: object) -> str:
    """An attribute value: one line, cleaned, capped."""
    return clean_text(text, MAX_ATTR)


def _seconds(value: object) -> str:
    v = finite_or_none(value)
    return f"{max(v, 0.0) if v is not None else 0.0:.3f}"


def _value(v: object) -> str:
    """A measured value or bound for the log: the number, ``none``, or e.g. ``nan (not finite)``."""
    if v is None:
        return "none"
    return fmt_number(v) or f"{v!r} (not finite)"


def _check_details(c: CheckResult) -> str:
    """The failure's body: what was measured against what, for the CI log."""
    lines = [f"scenario: {c.scenario}", f"check: {c.name}", f"metric: {c.metric}",
             f"signal: {c.signal}", f"measured: {_value(c.measured)}", f"bound: {_value(c.bound)}",
             f"points: {fmt_number(c.score)} / {fmt_number(c.max_score)}", c.message]
    return clean_text("\n".join(str(x) for x in lines), MAX_TEXT, multiline=True)


def _not_scored(c: CheckResult) -> bool:
    return c.measured is None and is_not_scored(c)


def _timestamp(run: GradeRun) -> str:
    import datetime

    ts = str(getattr(run, "timestamp", "") or "")
    if len(ts) >= 19 and ts[4] == "-" and ts[10] == "T":
        return ts[:19]
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")


def _hostname(run: GradeRun) -> str:
    import socket

    name = _a(getattr(run, "hostname", "") or "").strip()
    if not name:
        try:
            name = _a(socket.gethostname()).strip()
        except OSError:
            name = ""
    return name or "localhost"


def _suite(student: StudentResult, index: int, run: GradeRun, stamp: str, host: str) -> ET.Element:
    sid = _a(student.id).strip() or "(no id)"
    suite = ET.Element("testsuite")
    props = ET.SubElement(suite, "properties")
    for name, value in (("score", fmt_number(student.score)),
                        ("max_score", fmt_number(student.max_score)),
                        ("verdict", _a(student.verdict)),
                        ("isolation", _a(student.isolation)),
                        ("rubric", _a(run.rubric_name)),
                        ("rubric_hash", _a(run.rubric_hash)),
                        ("wblab_version", _a(run.wblab_version))):
        ET.SubElement(props, "property", {"name": name, "value": value})
    failures = errors = skipped = 0
    case = ET.SubElement(suite, "testcase", {"name": "submission", "classname": sid,
                                             "time": _seconds(student.execution_time)})
    if student.verdict != "ok":
        errors += 1
        err = ET.SubElement(case, "error", {"type": _a(student.verdict), "message": _a(student.message)})
        err.text = clean_text(student.message, MAX_TEXT, multiline=True)
    for c in student.checks:
        case = ET.SubElement(suite, "testcase", {"name": _a(c.name) or "(unnamed)",
                                                 "classname": _a(f"{student.id}.{c.scenario}"),
                                                 "time": "0.000"})
        if c.passed:
            continue
        if _not_scored(c):
            skipped += 1
            skip = ET.SubElement(case, "skipped", {"message": _a(c.message)})
            skip.text = _check_details(c)
        else:
            failures += 1
            fail = ET.SubElement(case, "failure", {"type": _a(c.metric or "check"),
                                                   "message": _a(c.message)})
            fail.text = _check_details(c)
    ET.SubElement(suite, "system-out").text = clean_text(student.stdout, MAX_TEXT, multiline=True)
    ET.SubElement(suite, "system-err").text = clean_text(student.stderr, MAX_TEXT, multiline=True)
    # Attributes set after the counting, in a fixed order (ElementTree keeps insertion order).
    package = _a(f"wblab.{Path(str(run.rubric_path)).stem or 'rubric'}")
    for key, value in (("name", sid), ("package", package), ("id", str(index)), ("timestamp", stamp),
                       ("hostname", host), ("tests", str(1 + len(student.checks))),
                       ("failures", str(failures)), ("errors", str(errors)), ("skipped", str(skipped)),
                       ("time", _seconds(student.execution_time))):
        suite.set(key, value)
    return suite


def junit_bytes(run: GradeRun) -> bytes:
    """The JUnit XML document (UTF-8, with an XML declaration)."""
    students = sorted(run.students, key=lambda s: (str(s.id), s.submission_hash))
    root = ET.Element("testsuites")
    stamp, host = _timestamp(run), _hostname(run)
    for i, s in enumerate(students):
        root.append(_suite(s, i, run, stamp, host))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_junit(run: GradeRun, path: Path | str) -> None:
    """Write the run as JUnit XML to ``path`` (atomically)."""
    atomic_write_bytes(path, junit_bytes(run))

"""``--format junit``: JUnit XML for CI (GitLab, Jenkins, GitHub test reporters).

Layout::

    <testsuites name="wblab grade: <rubric>" tests= failures= errors= time=>
      <testsuite name="<student id>" id="<n>" tests= failures= errors= skipped="0" time=>
        <properties> score, max_score, verdict, rubric_hash, wblab_version </properties>
        <testcase classname="<student id>" name="submission">            ← always first
          <error type="<verdict kind>" message="<verdict message>"/>      ← only if verdict ≠ ok
        </testcase>
        <testcase classname="<student id>.<scenario>" name="<check name>">
          <failure type="<metric>" message="<check message>">details</failure>  ← if not passed
        </testcase>
        …

Decision for broken submissions: one testcase ``submission`` per student carries the verdict as
an ``<error>`` (so a broken submission counts once in ``errors``), and every rubric check is still
its own testcase, failed with the engine's message (e.g. "not scored: …") when it could not run.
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
from wblab.grade.results import CheckResult, GradeRun, StudentResult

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


def _suite(student: StudentResult, index: int, run: GradeRun) -> ET.Element:
    sid = _a(student.id)
    suite = ET.Element("testsuite")
    props = ET.SubElement(suite, "properties")
    for name, value in (("score", fmt_number(student.score)),
                        ("max_score", fmt_number(student.max_score)),
                        ("verdict", _a(student.verdict)),
                        ("isolation", _a(student.isolation)),
                        ("rubric_hash", _a(run.rubric_hash)),
                        ("wblab_version", _a(run.wblab_version))):
        ET.SubElement(props, "property", {"name": name, "value": value})
    failures = errors = 0
    case = ET.SubElement(suite, "testcase", {"classname": sid, "name": "submission"})
    if student.verdict != "ok":
        errors += 1
        err = ET.SubElement(case, "error", {"type": _a(student.verdict), "message": _a(student.message)})
        err.text = clean_text(student.message, MAX_TEXT, multiline=True)
    for c in student.checks:
        case = ET.SubElement(suite, "testcase",
                             {"classname": _a(f"{student.id}.{c.scenario}"), "name": _a(c.name)})
        if not c.passed:
            failures += 1
            fail = ET.SubElement(case, "failure", {"type": _a(c.metric or "check"),
                                                   "message": _a(c.message)})
            fail.text = _check_details(c)
    # Attributes set after the counting, in a fixed order (ElementTree keeps insertion order).
    for key, value in (("name", sid), ("id", str(index)), ("tests", str(1 + len(student.checks))),
                       ("failures", str(failures)), ("errors", str(errors)), ("skipped", "0"),
                       ("time", _seconds(student.execution_time))):
        suite.set(key, value)
    return suite


def junit_bytes(run: GradeRun) -> bytes:
    """The JUnit XML document (UTF-8, with an XML declaration)."""
    students = sorted(run.students, key=lambda s: (str(s.id), s.submission_hash))
    root = ET.Element("testsuites", {"name": _a(f"wblab grade: {run.rubric_name}")})
    totals = {"tests": 0, "failures": 0, "errors": 0}
    time_total = 0.0
    for i, s in enumerate(students):
        suite = _suite(s, i, run)
        root.append(suite)
        for key in totals:
            totals[key] += int(suite.get(key))
        time_total += float(suite.get("time"))
    for key, value in totals.items():
        root.set(key, str(value))
    root.set("time", _seconds(time_total))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_junit(run: GradeRun, path: Path | str) -> None:
    """Write the run as JUnit XML to ``path`` (atomically)."""
    atomic_write_bytes(path, junit_bytes(run))

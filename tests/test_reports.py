"""The report writers of ``wblab grade --format``: each format's structure, determinism,
atomicity, and robustness against hostile ids and messages and non-finite numbers."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab.errors import WblabError
from wblab.grade.reports import (FORMATS, GRADESCOPE_LAYOUT, RUN_AUTOGRADER, atomic_write_bytes,
                                 atomic_write_text, gradescope_paths, write_report)
from wblab.grade.reports.csv_report import POINTS_POSSIBLE, write_canvas_csv, write_csv
from wblab.grade.reports.gradescope import gradescope_results, write_gradescope
from wblab.grade.reports.json_report import write_json, write_student_json
from wblab.grade.reports.junit import MAX_ATTR, write_junit
from wblab.grade.reports.sanitize import NAME_LIMIT, clean_text, fmt_number, safe_filename
from wblab.grade.reports.student_report import student_dir, write_student_report
from wblab.grade.results import VISIBILITIES, CheckResult, GradeRun, StudentResult
from wblab.trajectory import Trajectory

HOSTILE_ID = "../../etc/pa ss\x00wd<x>]]>&\u202e$\\frac{"
HOSTILE_MSG = ("=HYPERLINK(\"http://x\")\x01\x1b[31m ]]> <script>alert(1)</script> | *bold* "
               "\u202eevil\u2066 \udcff lone surrogate\r\nsecond line " + "A" * 100_000)


# Records built by hand ---------------------------------------------------------------------------

def _check(scenario, name, metric, signal, *, score, max_score, passed, measured, bound,
           message, visibility="visible", edge_time=None) -> CheckResult:
    return CheckResult(name=name, scenario=scenario, score=score, max_score=max_score,
                       passed=passed, measured=measured, bound=bound, message=message,
                       visibility=visibility, metric=metric, signal=signal, edge_time=edge_time)


def good_student() -> StudentResult:
    checks = [
        _check("pitch step", "pitch rise time", "rise_time", "theta", score=10, max_score=10,
               passed=True, measured=0.71, bound=1.0, message="rise time 0.71 s ≤ 1 s", edge_time=1.0),
        _check("pitch step", "pitch overshoot", "overshoot", "theta", score=10, max_score=10,
               passed=True, measured=4.3, bound=10.0, message="overshoot 4.3% ≤ 10%", edge_time=1.0),
        _check("pitch step", "pitch settling", "settling_time", "theta", score=5, max_score=5,
               passed=True, measured=1.9, bound=3.0, message="settling time 1.9 s ≤ 3 s", edge_time=1.0),
        _check("yaw step", "roll bound", "angle_bound", "phi", score=5, max_score=5, passed=True,
               measured=12.5, bound=30.0, message="largest |angle| 12.5° ≤ 30°"),
        _check("yaw step", "yaw secret", "rise_time", "psi", score=10, max_score=10, passed=True,
               measured=2.345678, bound=3.0, message="rise time 2.35 s ≤ 3 s",
               visibility="hidden", edge_time=1.0),
        _check("yaw step", "pwm", "pwm_limits", "", score=5, max_score=5, passed=True,
               measured=0.0, bound=None, message="PWM commands stayed in [0, 100]"),
    ]
    return StudentResult("alice", 45.0, 45.0, "ok", "ran to the end of every scenario", checks,
                         isolation="bubblewrap", execution_time=3.25, stdout="hello\n",
                         submission_hash="a" * 64)


def failing_student() -> StudentResult:
    checks = [
        _check("pitch step", "pitch rise time", "rise_time", "theta", score=0, max_score=10,
               passed=False, measured=1.32, bound=1.0, message="rise time 1.32 s > 1.00 s", edge_time=1.0),
        _check("pitch step", "pitch overshoot", "overshoot", "theta", score=2.5, max_score=10,
               passed=False, measured=float("nan"), bound=10.0, message="overshoot nan", edge_time=1.0),
        _check("pitch step", "pitch settling", "settling_time", "theta", score=0, max_score=5,
               passed=False, measured=float("inf"), bound=float("-inf"), message="settling inf",
               edge_time=1.0),
        _check("yaw step", "roll bound", "angle_bound", "phi", score=5, max_score=5, passed=True,
               measured=20.0, bound=30.0, message="largest |angle| 20° ≤ 30°"),
        _check("yaw step", "yaw secret", "rise_time", "psi", score=0, max_score=10, passed=False,
               measured=9.87654, bound=3.0, message="rise time 9.88 s > 3 s", visibility="hidden",
               edge_time=1.0),
        _check("yaw step", "pwm", "pwm_limits", "", score=5, max_score=5, passed=True,
               measured=0.0, bound=None, message="PWM commands stayed in [0, 100]"),
    ]
    return StudentResult("bob", 12.5, 45.0, "ok", "ran to the end of every scenario", checks,
                         execution_time=2.5, submission_hash="b" * 64)


def broken_student() -> StudentResult:
    reason = "exception: ZeroDivisionError: division by zero (controller.py, line 12)"
    checks = [_check(c.scenario, c.name, c.metric, c.signal, score=0.0, max_score=c.max_score,
                     passed=False, measured=None, bound=c.bound, message=f"not scored: {reason}",
                     visibility=c.visibility)
              for c in good_student().checks]
    return StudentResult("carol", 0.0, 45.0, "exception", f"pitch step: {reason}", checks,
                         execution_time=0.5, submission_hash="c" * 64)


def hostile_student() -> StudentResult:
    checks = [_check("pitch step", "pitch rise time", "rise_time", "theta", score=0, max_score=10,
                     passed=False, measured=2.0, bound=1.0, message=HOSTILE_MSG, edge_time=1.0)]
    return StudentResult(HOSTILE_ID, 0.0, 45.0, "exception", HOSTILE_MSG, checks,
                         stdout=HOSTILE_MSG, stderr="\x00\x07", submission_hash="d" * 64)


def make_run(students=None) -> GradeRun:
    if students is None:  # deliberately not in id order: writers must sort
        students = [failing_student(), hostile_student(), broken_student(), good_student()]
    run = GradeRun("Lab 6: successive loop closure", "rubrics/lab6.toml", "f" * 64, 6, "0.1.0",
                   students)
    # What `wblab grade` records; without them JUnit's timestamp is the clock's, and two writes
    # a second apart (a busy machine) would differ.
    run.timestamp, run.hostname = "2026-12-18T12:00:00", "grader"
    return run


def step_trajectory(duration=6.0, ts=0.01) -> Trajectory:
    """θ and ψ steps of 20° at t = 1 s answered by an underdamped second-order response."""
    t = np.arange(0.0, duration + ts / 2, ts)
    r = np.radians(20.0)
    tau = np.clip(t - 1.0, 0.0, None)
    wn, z = 4.0, 0.6
    wd = wn * math.sqrt(1 - z * z)
    y = r * (1 - np.exp(-z * wn * tau) * (np.cos(wd * tau) + z / math.sqrt(1 - z * z) * np.sin(wd * tau)))
    x = np.zeros((len(t), 6))
    x[:, 0] = 0.2 * np.sin(2 * t)
    x[:, 1] = y
    x[:, 2] = y
    ref = np.column_stack([np.where(t >= 1.0, r, 0.0), np.where(t >= 1.0, r, 0.0)])
    return Trajectory(t=t, x=x, u=np.full((len(t), 2), 50.0), ref=ref)


# Atomic writes ----------------------------------------------------------------------------------

def test_atomic_write_replaces_the_whole_file_and_keeps_it_private(tmp_path):
    p = tmp_path / "sub" / "grades.txt"
    atomic_write_text(p, "first")
    assert p.stat().st_mode & 0o777 == 0o600 and p.parent.stat().st_mode & 0o777 == 0o700
    os.chmod(p, 0o640)
    atomic_write_text(p, "second ≤")
    assert p.read_text(encoding="utf-8") == "second ≤"
    assert p.stat().st_mode & 0o777 == 0o600  # the owner's bits stay, nobody else's
    assert sorted(os.listdir(p.parent)) == ["grades.txt"]


def test_a_failed_rename_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    p = tmp_path / "results.json"
    p.write_text("old contents")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(WblabError, match="results.json: cannot write"):
        atomic_write_bytes(p, b"new contents")
    with pytest.raises(WblabError):
        write_json(make_run(), p)
    assert p.read_text() == "old contents"
    assert os.listdir(tmp_path) == ["results.json"]


def test_unwritable_target_is_a_one_line_error(tmp_path):
    (tmp_path / "a_dir").mkdir()
    with pytest.raises(WblabError, match="a_dir: cannot write"):
        atomic_write_text(tmp_path / "a_dir", "x")
    assert os.listdir(tmp_path) == ["a_dir"]


# Every format: determinism, dispatch -------------------------------------------------------------

@pytest.mark.parametrize("fmt", FORMATS)
def test_every_format_is_byte_identical_when_written_twice(tmp_path, fmt):
    run = make_run()
    options = {"student": "bob"} if fmt == "gradescope" else {}
    write_report(fmt, run, tmp_path / "one", **options)
    write_report(fmt, make_run(list(reversed(run.students))), tmp_path / "two", **options)
    assert (tmp_path / "one").read_bytes() == (tmp_path / "two").read_bytes()
    assert (tmp_path / "one").stat().st_size > 100


def test_unknown_format_and_option_are_one_line_errors(tmp_path):
    with pytest.raises(WblabError, match="expected one of: json, gradescope, csv, canvas, junit"):
        write_report("xlsx", make_run(), tmp_path / "x")
    with pytest.raises(WblabError, match="'csv' has no option 'assignment'"):
        write_report("csv", make_run(), tmp_path / "x", assignment="Lab 6")
    with pytest.raises(WblabError, match="4 students"):
        write_report("gradescope", make_run(), tmp_path / "x")
    with pytest.raises(WblabError, match="no student 'dave'"):
        write_report("gradescope", make_run(), tmp_path / "x", student="dave")
    assert not (tmp_path / "x").exists()


# JSON ---------------------------------------------------------------------------------------------

def _strict_json(text: str):
    def no_constants(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=no_constants)


def test_json_has_every_record_in_the_documented_shape(tmp_path):
    p = tmp_path / "run.json"
    write_json(make_run(), p)
    text = p.read_text(encoding="utf-8")
    assert not re.search(r"\bNaN\b|Infinity", text)
    data = _strict_json(text)
    assert data["wblab_version"] == "0.1.0" and data["rubric"]["hash"] == "f" * 64
    assert data["schema"] == "wblab-grade/1" and data["complete"] is True
    ids = [s["id"] for s in data["students"]]
    assert ids == sorted(ids) and ids[1:] == ["alice", "bob", "carol"]  # "../" sorts first
    bob = data["students"][2]
    for key in ("id", "score", "max_score", "verdict", "message", "checks"):
        assert key in bob
    assert bob["score"] == 12.5 and bob["verdict"] == "ok"
    for c in bob["checks"]:
        assert set(c) >= {"name", "scenario", "score", "max_score", "passed", "measured", "bound",
                          "message", "visibility"}
    nan_check, inf_check = bob["checks"][1], bob["checks"][2]
    assert nan_check["measured"] is None and "measured value nan is not a finite number" in nan_check["message"]
    assert inf_check["measured"] is None and inf_check["bound"] is None
    assert "measured value inf" in inf_check["message"] and "bound value -inf" in inf_check["message"]
    assert bob["checks"][0]["measured"] == 1.32  # finite values untouched
    assert data["students"][1]["checks"][4]["visibility"] == "hidden"


def test_json_round_trips_a_student_and_cleans_hostile_text(tmp_path):
    p = tmp_path / "carol.json"
    write_student_json(broken_student(), p)
    assert StudentResult.from_dict(_strict_json(p.read_text(encoding="utf-8"))) == broken_student()
    write_json(make_run([hostile_student()]), p)
    raw = p.read_bytes().decode("utf-8")  # valid UTF-8 despite the lone surrogate
    s = _strict_json(raw)["students"][0]
    assert not re.search("[\x00-\x08\x0b-\x1f\u202e\u2066\udcff]", s["id"] + s["message"] + s["stdout"])
    assert s["message"].startswith("=HYPERLINK") and len(s["message"]) <= 65_536


# Gradescope ---------------------------------------------------------------------------------------

# Written from Gradescope's "Autograder Specifications" (results.json): key → allowed types.
GRADESCOPE_TOP = {"score": (int, float), "execution_time": (int, float), "output": str,
                  "output_format": str, "test_output_format": str, "test_name_format": str,
                  "visibility": str, "stdout_visibility": str, "extra_data": dict, "tests": list,
                  "leaderboard": list}
GRADESCOPE_TEST = {"score": (int, float), "max_score": (int, float), "status": str, "name": str,
                   "name_format": str, "number": str, "output": str, "output_format": str,
                   "tags": list, "visibility": str, "extra_data": dict}
REQUIRED_TOP = ("score", "execution_time", "output", "stdout_visibility", "tests")
REQUIRED_TEST = ("name", "score", "max_score", "status", "output", "visibility")
FORMAT_VALUES = ("text", "simple_format", "html", "md", "ansi")


def assert_gradescope_schema(data: dict) -> None:
    assert set(data) <= set(GRADESCOPE_TOP), set(data) - set(GRADESCOPE_TOP)
    for key in REQUIRED_TOP:
        assert key in data, key
    for key, value in data.items():
        assert isinstance(value, GRADESCOPE_TOP[key]) and not isinstance(value, bool), key
    assert math.isfinite(data["score"]) and data["execution_time"] >= 0
    assert data["stdout_visibility"] in VISIBILITIES
    assert data.get("visibility", "visible") in VISIBILITIES
    for key in ("output_format", "test_output_format", "test_name_format"):
        assert data.get(key, "text") in FORMAT_VALUES
    assert data["tests"]
    for test in data["tests"]:
        assert set(test) <= set(GRADESCOPE_TEST), set(test) - set(GRADESCOPE_TEST)
        for key in REQUIRED_TEST:
            assert key in test, key
        for key, value in test.items():
            assert isinstance(value, GRADESCOPE_TEST[key]) and not isinstance(value, bool), key
        assert test["status"] in ("passed", "failed")
        assert test["visibility"] in VISIBILITIES
        assert math.isfinite(test["score"]) and math.isfinite(test["max_score"])


def test_gradescope_results_follow_the_spec_for_every_kind_of_student(tmp_path):
    for student in (good_student(), failing_student(), broken_student(), hostile_student()):
        p = tmp_path / "results" / "results.json"
        write_gradescope(student, p)
        data = _strict_json(p.read_text(encoding="utf-8"))
        assert_gradescope_schema(data)
        assert data["score"] == student.score
        assert len(data["tests"]) == len(student.checks)
        assert data["output_format"] == "text"  # hostile text is never rendered as HTML
        assert data["stdout_visibility"] == "hidden"


def test_gradescope_test_entries_carry_scores_status_and_visibility():
    data = gradescope_results(failing_student())
    first, nan, _, _, secret, _ = data["tests"]
    assert first == {"name": "pitch step: pitch rise time", "score": 0.0, "max_score": 10.0,
                     "status": "failed", "output": "rise time 1.32 s > 1.00 s",
                     "visibility": "visible",
                     "extra_data": {"metric": "rise_time", "signal": "theta", "measured": 1.32,
                                    "bound": 1.0, "passed": False}}
    assert nan["score"] == 2.5 and nan["status"] == "failed"  # partial credit is not a pass
    assert secret["visibility"] == "hidden"
    # A hidden test is there, so the visible text must not give the total away.
    assert "12.5" not in data["output"] and "shown when every test is visible" in data["output"]
    good = gradescope_results(good_student(), stdout_visibility="visible", visibility="after_due_date")
    assert {t["status"] for t in good["tests"]} == {"passed"}
    assert good["visibility"] == "after_due_date" and good["stdout_visibility"] == "visible"


def test_a_broken_submission_still_gets_a_valid_results_json():
    data = gradescope_results(broken_student())
    assert_gradescope_schema(data)
    assert data["score"] == 0.0
    assert data["output"].startswith("Your submission could not be graded completely (exception): "
                                     "pitch step: exception: ZeroDivisionError")
    assert all(t["score"] == 0.0 and t["status"] == "failed" for t in data["tests"])
    assert sum(t["max_score"] for t in data["tests"]) == 45.0
    nothing = StudentResult("dan", 0.0, 45.0, "no_submission", "no controller.py found")
    data = gradescope_results(nothing)
    assert_gradescope_schema(data)
    assert data["tests"] == [{"name": "submission", "score": 0.0, "max_score": 45.0,
                              "status": "failed", "output": "no controller.py found",
                              "visibility": "visible"}]
    infra = StudentResult("erin", 0.0, 45.0, "infrastructure", "sandbox failed to start",
                          infrastructure_error=True)
    assert "not a problem with your submission" in gradescope_results(infra)["output"]


def test_gradescope_layout_and_run_autograder():
    submission, results = gradescope_paths()
    assert submission == Path("/autograder/submission")
    assert results == Path("/autograder/results/results.json")
    assert gradescope_paths("/tmp/ag") == (Path("/tmp/ag/submission"), Path("/tmp/ag/results/results.json"))
    assert GRADESCOPE_LAYOUT["root"] == "/autograder"
    assert RUN_AUTOGRADER == "#!/usr/bin/env bash\nwblab grade --gradescope --rubric lab6\n"


# CSV and Canvas -----------------------------------------------------------------------------------

def _csv_rows(p: Path) -> list[list[str]]:
    with p.open(newline="", encoding="utf-8") as fh:
        return list(csv.reader(fh))


def test_plain_csv_has_a_row_per_student_and_a_column_per_check(tmp_path):
    p = tmp_path / "grades.csv"
    write_csv(make_run(), p)
    assert p.read_bytes().count(b"\r\n") == 5  # header + 4 students, RFC 4180 line ends
    header, *rows = _csv_rows(p)
    assert header == ["id", "score", "max_score", "verdict", "message", "isolation",
                      "pitch step/pitch rise time", "pitch step/pitch overshoot",
                      "pitch step/pitch settling", "yaw step/roll bound", "yaw step/yaw secret",
                      "yaw step/pwm"]
    by_id = {r[0]: r for r in rows}
    assert [r[0] for r in rows][1:] == ["alice", "bob", "carol"]
    assert by_id["bob"][:5] == ["bob", "12.5", "45", "ok", "ran to the end of every scenario"]
    assert by_id["bob"][6:] == ["0", "2.5", "0", "5", "0", "5"]
    assert by_id["carol"][3] == "exception" and set(by_id["carol"][6:]) == {"0"}
    hostile = rows[0]
    assert len(hostile) == len(header) and hostile[7:] == [""] * 5  # checks it lacks are empty
    assert hostile[4].startswith("'=HYPERLINK")  # never a spreadsheet formula
    assert "\n" not in hostile[4] and len(hostile[4]) <= 1001


def test_canvas_csv_matches_canvas_gradebook_layout(tmp_path):
    p = tmp_path / "canvas.csv"
    write_canvas_csv(make_run(), p, assignment="Lab 6 (12345)")
    header, points, *rows = _csv_rows(p)
    assert header == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", "Lab 6 (12345)"]
    assert points == ["    Points Possible", "", "", "", "", "45.00"] and points[0] == POINTS_POSSIBLE
    by_login = {r[3]: r for r in rows}
    assert by_login["bob"] == ["bob", "", "", "bob", "", "12.50"]
    assert by_login["alice"][5] == "45.00" and by_login["carol"][5] == "0.00"
    write_report("canvas", make_run([good_student()]), p, sis_login_ids={"alice": "alice42"},
                 points_possible=50)
    assert _csv_rows(p)[1][5] == "50.00"
    assert _csv_rows(p)[2] == ["alice", "", "", "alice42", "", "45.00"]


# JUnit --------------------------------------------------------------------------------------------

def test_junit_has_a_suite_per_student_and_a_case_per_check(tmp_path):
    p = tmp_path / "junit.xml"
    write_junit(make_run(), p)
    root = ET.parse(p).getroot()
    assert root.tag == "testsuites"
    suites = {s.get("name"): s for s in root.findall("testsuite")}
    assert len(suites) == 4
    bob = suites["bob"]
    assert (bob.get("tests"), bob.get("failures"), bob.get("errors")) == ("7", "4", "0")
    cases = bob.findall("testcase")
    assert cases[0].get("name") == "submission" and cases[0].find("error") is None
    assert (cases[1].get("classname"), cases[1].get("name")) == ("bob.pitch step", "pitch rise time")
    assert cases[1].find("failure").get("message") == "rise time 1.32 s > 1.00 s"
    assert "measured: 1.32" in cases[1].find("failure").text
    assert "measured: nan (not finite)" in cases[2].find("failure").text
    assert suites["alice"].get("failures") == "0" and not suites["alice"].findall(".//failure")
    props = {e.get("name"): e.get("value") for e in bob.find("properties")}
    assert props == {"score": "12.5", "max_score": "45", "verdict": "ok", "rubric_hash": "f" * 64,
                     "wblab_version": "0.1.0", "isolation": "", "rubric": "Lab 6: successive loop closure"}
    carol = suites["carol"]
    err = carol.find("testcase").find("error")
    assert err.get("type") == "exception" and "ZeroDivisionError" in err.get("message")
    # carol's checks could not run: "not scored" is <skipped>, not a failure
    assert (carol.get("tests"), carol.get("failures"), carol.get("errors"), carol.get("skipped")) == \
        ("7", "0", "1", "6")
    assert all(c.find("skipped") is not None for c in carol.findall("testcase")[1:])
    assert sum(int(s.get("errors")) for s in suites.values()) == 2  # carol and the hostile one
    assert not root.attrib  # the strict Ant schema allows no attributes on <testsuites>
    for suite in suites.values():
        assert suite.get("timestamp") and suite.get("hostname") and suite.get("package")
        assert all(c.get("time") for c in suite.findall("testcase"))
    assert_junit_schema(p)


def assert_junit_schema(path):
    """Valid against the strict Apache Ant JUnit XSD (windyroad/JUnit-Schema, tests/schemas)."""
    import xmlschema

    xmlschema.XMLSchema(str(Path(__file__).parent / "schemas" / "JUnit.xsd")).validate(str(path))


def test_junit_stays_well_formed_with_hostile_text(tmp_path):
    p = tmp_path / "junit.xml"
    write_junit(make_run([hostile_student()]), p)
    assert_junit_schema(p)
    root = ET.fromstring(p.read_bytes())  # parses: well-formed
    suite = root.find("testsuite")
    assert suite.get("name").startswith("../../etc/pa ss wd<x>]]>&")
    for el in root.iter():
        for value in list(el.attrib.values()) + [el.text or ""]:
            assert not re.search("[\x00-\x08\x0b-\x1f\udc80-\udcff\u202e]", value)
        for value in el.attrib.values():
            assert len(value) <= MAX_ATTR
    assert p.stat().st_size < 50_000  # the 100 kB message was capped


# Student reports ----------------------------------------------------------------------------------

def _png_is_drawn(p: Path) -> None:
    import matplotlib.image as mpimg

    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(p)
    assert img.shape[0] > 200 and img.shape[1] > 400
    colors = np.unique(img.reshape(-1, img.shape[2])[:, :3].round(2), axis=0)
    assert len(colors) > 20  # lines, bands, text: not a blank canvas


def test_student_report_writes_a_png_per_scenario_and_a_summary(tmp_path):
    trajs = {"pitch step": step_trajectory(), "yaw step": step_trajectory()}
    folder = write_student_report(tmp_path, failing_student(), trajs)
    assert folder == tmp_path / "bob"
    pngs = sorted(folder.glob("*.png"))
    assert [p.name for p in pngs] == [safe_filename("pitch step") + ".png",
                                      safe_filename("yaw step") + ".png"]
    for p in pngs:
        _png_is_drawn(p)
    summary = (folder / "summary.md").read_text(encoding="utf-8")
    assert "**Score:** 12.5 / 45" in summary and "**Verdict:** ok" in summary
    assert "| pitch step | pitch rise time | **failed** | 1.32 s | ≤ 1 s | 0 / 10 |" in summary
    assert "| yaw step | yaw secret | hidden | hidden | hidden | hidden / 10 |" in summary
    assert "9.87" not in summary  # a hidden check's measured value never shows
    assert f"]({pngs[0].name})" in summary
    first = {p.name: p.read_bytes() for p in folder.iterdir()}
    write_student_report(tmp_path, failing_student(), trajs)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == first  # deterministic, PNGs too


def test_student_report_of_broken_and_hostile_submissions_stays_inside_out_dir(tmp_path):
    out = tmp_path / "reports"
    short = step_trajectory(duration=0.5)
    empty = Trajectory(t=np.zeros(0), x=np.zeros((0, 6)), u=np.zeros((0, 2)), ref=np.zeros((0, 2)))
    folder = write_student_report(out, hostile_student(), {"pitch step": short, "../../x": empty})
    assert folder.parent == out and folder.resolve().is_relative_to(out.resolve())
    assert folder == student_dir(out, HOSTILE_ID)
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written and all(p.resolve().is_relative_to(folder.resolve()) for p in written)
    for p in folder.glob("*.png"):
        _png_is_drawn(p)
    summary = (folder / "summary.md").read_text(encoding="utf-8")
    assert "<script>" not in summary and "\\<script\\>" in summary
    assert all(line.count(" | ") in (0, 5) or not line.startswith("|") for line in summary.splitlines())
    broken = write_student_report(out, broken_student(), {})
    assert sorted(os.listdir(broken)) == ["summary.md"]
    assert "not scored: exception" in (broken / "summary.md").read_text(encoding="utf-8")


def test_labs_1_to_4_measured_values_say_they_are_relative_errors():
    """dave_wrong_fe's F_e on Lab 4 has the wrong sign: the table said "Measured 2, Bound
    ≤ 0.005" beside an answer of −5.22 N, which reads as his F_e being 2. What labs 1–4 measure
    is the largest relative error (the energy check: the relative drift), and the cells say so."""
    from wblab.grade.reports.html_report import student_html
    from wblab.grade.reports.student_report import summary_markdown

    fe = _check("answers at θ_e = 0°", "equilibrium force F_e", "answer", "", score=0, max_score=15,
                passed=False, measured=2.0, bound=0.005, message="F_e has the wrong sign")
    drift = _check("free flights", "energy", "energy", "", score=10, max_score=10, passed=True,
                   measured=1e-9, bound=1e-6, message="relative drift 1e-09 ≤ 1e-06")
    s = StudentResult("dave", 0.0, 25.0, "ok", "answered", [fe, drift])
    summary = summary_markdown(s, {})
    assert "| **failed** | 2 (relative error) | ≤ 0.005 (relative error) | 0 / 15 |" in summary
    assert "| passed | 1e-09 (relative drift) | ≤ 1e-06 (relative drift) |" in summary
    assert "2 (relative error)" in student_html(s)


def test_summary_gives_points_as_the_students_html_page_does():
    """dave_wrong_fe on Lab 6: summary.md said "41.062168 / 100" and "13.031084 / 15" where his
    index.html says 41.06 and 13.03; the two pages handed to one student must agree (the
    records keep every digit)."""
    from dataclasses import replace

    from wblab.grade.reports.html_report import student_html
    from wblab.grade.reports.student_report import summary_markdown

    bob = failing_student()
    rise = replace(bob.checks[0], score=13.031084, max_score=15.0)
    bob = replace(bob, score=41.062168, max_score=100.0, checks=[rise, *bob.checks[1:]])
    summary, page = summary_markdown(bob, {}), student_html(bob)
    assert "**Score:** 41.06 / 100" in summary and ">41.06</span> / 100" in page
    assert "| 13.03 / 15 |" in summary and ">13.03 / 15<" in page
    assert "41.062168" not in summary and "13.031084" not in summary


def test_a_scenario_whose_checks_are_all_hidden_gets_no_picture_on_the_students_page(tmp_path):
    """Its flight shows the hidden test itself (the step, its size and time), which a student
    could tune for; a staff copy draws it. A picture left from an earlier --show-hidden run into
    the same folder goes too, or the student's index.html would embed it."""
    from dataclasses import replace

    from wblab.grade.reports.html_report import write_student_page

    alice = good_student()
    secret = _check("secret step", "secret overshoot", "overshoot", "theta", score=5, max_score=5,
                    passed=True, measured=2.83, bound=3.0, message="overshoot 2.83% ≤ 3%",
                    visibility="hidden", edge_time=1.0)
    alice = replace(alice, checks=[*alice.checks, secret])
    trajs = {"pitch step": step_trajectory(), "yaw step": step_trajectory(),
             "secret step": step_trajectory()}
    order = ["pitch step", "yaw step", "secret step"]
    staff = write_student_report(tmp_path, alice, trajs, show_hidden=True)
    assert len(list(staff.glob("*.png"))) == 3  # the staff copy draws it
    folder = write_student_report(tmp_path, alice, trajs)
    pngs = sorted(p.name for p in folder.glob("*.png"))
    assert len(pngs) == 2 and not any(n.startswith("secret") for n in pngs), pngs
    summary = (folder / "summary.md").read_text(encoding="utf-8")
    assert "![secret step]" not in summary
    assert "| secret step | secret overshoot | hidden | hidden | hidden | hidden / 5 |" in summary
    page = write_student_page(tmp_path, alice, order).read_text(encoding="utf-8")
    assert page.count("<img ") == 2 and 'alt="secret step"' not in page


def test_a_diverging_response_still_gets_its_picture(tmp_path):
    traj = step_trajectory()
    traj.x[150:, 1] = np.nan  # the response blew up mid-step
    traj.ref[300:, 0] = np.nan
    folder = write_student_report(tmp_path, good_student(), {"pitch step": traj})
    (png,) = folder.glob("*.png")
    _png_is_drawn(png)


# Sanitizing ----------------------------------------------------------------------------------------

@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200), st.text(max_size=200))
def test_safe_filename_is_safe_deterministic_and_injective(a, b):
    fa = safe_filename(a)
    assert re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", fa)
    assert ".." not in fa and len(fa) <= NAME_LIMIT and fa == safe_filename(a)
    if a != b:
        assert fa != safe_filename(b)


def test_safe_filename_keeps_plain_ids_and_hashes_anything_changed():
    assert safe_filename("alice_01.v2") == "alice_01.v2"
    for bad in ("..", ".", "", "../x", "a/b", "a\\b", ".hidden", "-rf", "CON", "x" * 65,
                "alice-0123456789ab"):
        out = safe_filename(bad)
        assert re.fullmatch(r".*-[0-9a-f]{12}", out), (bad, out)
        assert "/" not in out and "\\" not in out and not out.startswith(".")


def test_clean_text_and_fmt_number():
    assert clean_text("a\x00b\r\nc\u202ed", 100) == "a b c d"
    assert clean_text("a\r\nb\rc", 100, multiline=True) == "a\nb\nc"
    clipped = clean_text("x" * 50, 20)
    assert len(clipped) == 20 and clipped.endswith("[truncated]")
    assert [fmt_number(v) for v in (10.0, 7.5, 1 / 3, float("nan"), None, -0.0)] == \
        ["10", "7.5", "0.333333", "", "", "0"]


def test_isolation_is_in_every_report(tmp_path):
    """Issue 7: every report says which isolation the student's code ran under."""
    import json as _json

    from wblab.grade.reports import write_report
    from wblab.grade.reports.student_report import summary_markdown

    st = StudentResult("zoe", 10.0, 10.0, "ok", "ran to the end of every scenario", [],
                       isolation="bubblewrap")
    run_ = GradeRun("r", "r.toml", "f" * 64, 6, "0.1.0", [st])
    for fmt, name in (("json", "r.json"), ("gradescope", "g.json"), ("csv", "r.csv"), ("junit", "r.xml")):
        write_report(fmt, run_, tmp_path / name)
        assert "bubblewrap" in (tmp_path / name).read_text(), fmt
    assert "isolation: bubblewrap" in _json.loads((tmp_path / "g.json").read_text())["output"]
    assert "**Isolation:** bubblewrap" in summary_markdown(st, {})

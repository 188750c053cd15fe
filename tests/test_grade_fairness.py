"""A grade never depends on the machine: the same class graded idle, with ``--jobs 1`` and
``--jobs 6`` while this test keeps both cores busy gives the same scores and verdicts; a classmate
who spins processes or threads cannot move anyone else's grade; one submission that trips the
grader (an infinite force, a folder a thousand deep, a sandbox that will not start) is that
student's record, never the end of the run; the grader's own failures are regraded and reported.

Budgets are CPU seconds (the kernel's count), so none of this rests on timing: a loaded machine
makes the tests slower, not different.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import run
from fs_helpers import nested

from wblab.grade.classroom import grade_class
from wblab.grade.rubric import load_rubric
from wblab.grade.sandbox import Limits, SandboxSession, SubmissionFailed
from wblab.grade.submissions import discover

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = Path(__file__).parent / "hostile"
ALICE = ROOT / "submissions" / "alice_good" / "controller.py"


@pytest.fixture
def busy_machine():
    """Two bounded busy loops of our own, one per core of a 2-core CI machine (ended at teardown,
    and by themselves after five minutes whatever happens)."""
    loop = "import time\nend = time.monotonic() + 300\nwhile time.monotonic() < end:\n    pass\n"
    procs = [subprocess.Popen([sys.executable, "-c", loop]) for _ in range(2)]
    yield procs
    for p in procs:
        p.kill()
        p.wait()


def _rubric(tmp_path: Path, limits: str, base: str = "lab6.toml") -> Path:
    """A bundled rubric with other [limits] (the test's budgets, smaller so it runs fast)."""
    text = (ROOT / "rubrics" / base).read_text()
    head, _, rest = text.partition("[limits]")
    rest = rest[rest.index("\n[[scenario]]"):]
    path = tmp_path / base
    path.write_text(f"{head}[limits]\n{limits}\n{rest}")
    return path


def _slow(dest: Path, ms: float) -> None:
    dest.mkdir(parents=True)
    shutil.copy(ALICE, dest / "alice.py")
    (dest / "controller.py").write_text((HOSTILE / "slow_good" / "controller.py").read_text()
                                        .replace("@MS@", str(ms)))


def _class(tmp_path: Path) -> Path:
    cls = tmp_path / "class"
    for name in ("alice_good", "erin_raises", "grace_hangs", "heidi_mathscript"):
        shutil.copytree(ROOT / "submissions" / name, cls / name)
    for i in range(3):
        _slow(cls / f"slow{i}", 0.25)
    return cls


def _outcomes(run_) -> dict[str, tuple[float, str, str, tuple]]:
    # The words too: a student regraded on a busy machine must read what they read before (a
    # timeout names its budget, never how far past it the watchdog happened to look).
    return {s.id: (s.score, s.verdict, s.message,
                   tuple((c.name, c.score, c.passed, c.message) for c in s.checks))
            for s in run_.students}


def test_scores_do_not_depend_on_load_or_jobs(tmp_path, busy_machine):
    # 1 s of CPU per scenario: the hanging student is stopped after 2 s of its own CPU time, and
    # the slow ones (≈ 0.25 ms × 3,200 periods ≈ 0.8 s) stay well inside.
    rubric = load_rubric(_rubric(tmp_path, "cpu_per_scenario = 1.0\ncpu_total = 10.0"))
    subs = discover([_class(tmp_path)])
    for p in busy_machine:  # the idle run first: the loops wait stopped
        os.kill(p.pid, 19)  # SIGSTOP
    idle, _ = grade_class(subs, rubric, jobs=2)
    for p in busy_machine:
        os.kill(p.pid, 18)  # SIGCONT: both cores busy from here on
    loaded1, _ = grade_class(subs, rubric, jobs=1)
    loaded6, _ = grade_class(subs, rubric, jobs=6)
    a, b, c = _outcomes(idle), _outcomes(loaded1), _outcomes(loaded6)
    assert a == b == c
    assert a["alice_good"][:2] == (100.0, "ok") and a["heidi_mathscript"][:2] == (100.0, "ok")
    assert all(a[f"slow{i}"][:2] == (100.0, "ok") for i in range(3))
    assert a["grace_hangs"][:2] == (0.0, "timeout")
    grace = next(s for s in loaded6.students if s.id == "grace_hangs")
    # what the student sees: the CPU seconds, the scenario and the time in the flight
    assert "of CPU time" in grace.message and "pitch step, yaw step: t = 0.740 s: " in grace.message
    assert 2.0 <= grace.cpu_seconds < 3.5
    assert not any(s.infrastructure_error for s in loaded6.students)


@pytest.mark.parametrize("spinner", ["setsid_spinners", "thread_spinners"])
def test_a_spinning_classmate_cannot_sink_the_one_beside_it(tmp_path, spinner):
    cls = tmp_path / "class"
    shutil.copytree(ROOT / "submissions" / "alice_good", cls / "alice_good")
    (cls / "mallory").mkdir()
    shutil.copy(HOSTILE / spinner / "controller.py", cls / "mallory" / "controller.py")
    rubric = load_rubric(_rubric(tmp_path, "cpu_per_scenario = 1.0\ncpu_total = 4.0"))
    graded, _ = grade_class(discover([cls]), rubric, jobs=2)
    alice, mallory = graded.students
    assert (alice.score, alice.verdict) == (100.0, "ok")
    assert mallory.score == 0.0
    if spinner == "setsid_spinners":  # no second process, ever
        assert mallory.verdict == "exception" and "PermissionError" in mallory.message
    else:  # its threads spend its own CPU budget, and only its own
        assert mallory.verdict == "timeout" and "of CPU time" in mallory.message


@pytest.mark.parametrize("lab", ["lab3.toml", "lab5.toml"])
def test_an_infinite_force_still_gives_gradescope_its_results(tmp_path, lab):
    root = tmp_path / "gs"
    (root / "submission").mkdir(parents=True)
    shutil.copy(HOSTILE / "huge_pwm" / "controller.py", root / "submission" / "controller.py")
    r = run("grade", "--gradescope", "--gradescope-root", root, "--rubric", ROOT / "rubrics" / lab,
            "--results-dir", tmp_path / "res")
    assert r.exit_code == 0, r.stdout + r.stderr
    doc = json.loads((root / "results" / "results.json").read_text())
    assert doc["score"] == 0 and doc["tests"]
    assert any("not measured" in t["output"] for t in doc["tests"])


def test_every_student_has_a_record_when_one_trips_the_grader(tmp_path):
    cls = tmp_path / "class"
    shutil.copytree(ROOT / "submissions" / "alice_good", cls / "alice_good")
    (cls / "huge").mkdir()
    shutil.copy(HOSTILE / "huge_pwm" / "controller.py", cls / "huge" / "controller.py")
    deep = cls / "deep"
    shutil.copytree(ROOT / "submissions" / "alice_good", deep)
    with nested(deep, 1000):
        _grade_the_trippers(tmp_path, cls)


def _grade_the_trippers(tmp_path: Path, cls: Path) -> None:
    res = tmp_path / "res"
    for lab in ("lab3.toml", "lab5.toml"):
        r = run("grade", cls, "--rubric", ROOT / "rubrics" / lab, "--results-dir", res / lab,
                "--format", "json", "--out", tmp_path / f"{lab}.json")
        assert "Traceback" not in r.stdout + r.stderr
        students = {s["id"]: s for s in json.loads((tmp_path / f"{lab}.json").read_text())["students"]}
        assert set(students) == {"alice_good", "huge", "deep"}
        alone, _ = grade_class(discover([ROOT / "submissions" / "alice_good"]),
                               load_rubric(ROOT / "rubrics" / lab), jobs=1)
        assert students["alice_good"]["verdict"] == "ok"
        assert students["alice_good"]["score"] == alone.students[0].score  # unmoved by her classmates
        huge = students["huge"]
        assert huge["score"] == 0 and not huge["infrastructure_error"]
        force = [c for c in huge["checks"] if c["metric"] == "equilibrium_force"]
        assert force and all(c["measured"] is None and "not measured" in c["message"] for c in force)
        assert students["deep"]["verdict"] != "ok"
        summary = json.loads((res / lab / "summary.json").read_text())
        assert {s["id"] for s in summary["students"]} == {"alice_good", "huge", "deep"}
        assert summary["complete"] is True


def _fake_unshare(folder: Path) -> Path:
    """An ``unshare`` that passes the grader's probe but will not start the sandbox's runner: a
    machine-side fault that no student caused."""
    real = shutil.which("unshare")
    folder.mkdir()
    fake = folder / "unshare"
    fake.write_text("#!/bin/sh\ncase \"$*\" in *runner.py*) echo 'broken machine' >&2; exit 3;; esac\n"
                    f"exec {real or 'false'} \"$@\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return folder


@pytest.mark.skipif(shutil.which("unshare") is None, reason="needs unshare(1) to stand in for")
def test_a_sandbox_that_will_not_start_is_the_graders_fault_and_resume_retries_it(tmp_path):
    cls = tmp_path / "class"
    shutil.copytree(ROOT / "submissions" / "alice_good", cls / "alice_good")
    res = tmp_path / "res"
    bin_dir = _fake_unshare(tmp_path / "bin")
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}"}
    cmd = [sys.executable, "-m", "wblab", "grade", str(cls), "--rubric", str(ROOT / "rubrics" / "lab6.toml"),
           "--results-dir", str(res), "--isolation", "process"]
    broken = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert broken.returncode == 1, broken.stdout + broken.stderr
    assert "could not be graded because of the grader itself" in broken.stderr
    assert "alice_good" in broken.stderr and "Traceback" not in broken.stderr
    record = json.loads((res / "students" / "alice_good.json").read_text())["result"]
    assert record["verdict"] == "infrastructure" and record["infrastructure_error"] is True
    assert "graded twice" in record["message"]
    fixed = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=600)
    assert fixed.returncode == 0, fixed.stdout + fixed.stderr
    record = json.loads((res / "students" / "alice_good.json").read_text())["result"]
    assert (record["verdict"], record["score"]) == ("ok", 100.0)


def test_the_wall_clock_backstop_is_the_machines_fault_not_the_students(tmp_path):
    """A controller that works hard but within its CPU budget, on a machine "too slow" for the
    backstop (a backstop of 1 s stands in for an overloaded machine): infrastructure, never
    a student's timeout."""
    sub = tmp_path / "busy"
    sub.mkdir()
    (sub / "controller.py").write_text(
        "import time\nclass Controller:\n    def __init__(self, params, ts): pass\n"
        "    def update(self, t, state, ref):\n        end = time.thread_time() + 3\n"
        "        while time.thread_time() < end: pass\n        return 50.0, 50.0\n")
    limits = Limits(cpu_per_scenario=30.0, cpu_total=60.0, wall_backstop=1.5)
    with SandboxSession(sub, kind="python", controller_params={"m1": 1.0}, ts=0.01, n_scenarios=1,
                        limits=limits, isolation="process") as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.step([[0.0] * 15])
    v = err.value.verdict
    assert v.kind == "infrastructure" and s.machine_busy
    assert "not your submission's fault" in v.message


def test_a_backstop_failure_is_regraded_alone_then_reported(tmp_path):
    cls = tmp_path / "class"
    shutil.copytree(ROOT / "submissions" / "alice_good", cls / "alice_good")
    _slow(cls / "slow", 5.0)  # 5 ms a period: ~16 s of CPU, far inside a 60 s budget
    rubric = load_rubric(_rubric(tmp_path, "cpu_per_scenario = 30.0\ncpu_total = 60.0\nwall_backstop = 4.0"))
    graded, _ = grade_class(discover([cls]), rubric, jobs=2, results_dir=tmp_path / "res")
    alice, slow = graded.students
    assert (alice.score, alice.verdict) == (100.0, "ok")
    assert slow.verdict == "infrastructure" and slow.infrastructure_error and slow.machine_busy
    assert "graded twice" in slow.message and "not your submission's fault" in slow.message


def test_a_bug_in_the_grader_is_that_students_record(monkeypatch):
    from wblab.grade import classroom, engine

    def broken(*args, **kwargs):
        raise RuntimeError("a bug in the grader")

    monkeypatch.setattr(engine, "grade_submission", broken)
    sub = discover([ROOT / "submissions" / "alice_good"])[0]
    data, trajs = classroom._work(classroom.Job(sub, load_rubric(ROOT / "rubrics" / "lab6.toml"), "auto", False))
    assert data["verdict"] == "infrastructure" and data["infrastructure_error"] is True
    assert "RuntimeError: a bug in the grader" in data["message"] and trajs == {}


def test_a_report_that_cannot_be_written_is_that_students_and_the_class_goes_on(tmp_path):
    cls = tmp_path / "class"
    for name in ("alice_good", "bob_underdamped"):
        shutil.copytree(ROOT / "submissions" / name, cls / name)
    written = []

    def report(result, trajs):
        if result.id == "bob_underdamped":
            raise OSError(28, "No space left on device")
        written.append((result.id, sorted(trajs)))

    graded, _ = grade_class(discover([cls]), load_rubric(ROOT / "rubrics" / "lab6.toml"), jobs=2,
                            results_dir=tmp_path / "res", report=report)
    alice, bob = graded.students
    assert written == [("alice_good", ["pitch step", "yaw step"])]
    assert (alice.verdict, alice.score) == ("ok", 100.0)
    assert bob.verdict == "infrastructure" and bob.infrastructure_error
    assert "No space left on device" in bob.message and "provisional" in bob.message
    assert bob.score == 55.0  # what was measured is kept, marked provisional
    saved = json.loads((tmp_path / "res" / "students" / "bob_underdamped.json").read_text())["result"]
    assert saved["infrastructure_error"] is True


def test_labs_1_4_grades_do_not_depend_on_load_or_jobs(tmp_path, busy_machine):
    """The same for a dynamics rubric: per-call CPU budgets, so an endless f is stopped at the
    same CPU time however busy the machine, and every honest f scores the same."""
    cls = tmp_path / "class"
    for name in ("alice_good", "bob_underdamped", "carol_saturates"):
        shutil.copytree(ROOT / "submissions" / name, cls / name)
    shutil.copytree(HOSTILE / "f_loop", cls / "loops")
    shutil.copytree(HOSTILE / "f_sleep", cls / "sleeps")
    text = (ROOT / "rubrics" / "lab3-dynamics.toml").read_text()
    rubric_file = tmp_path / "lab3-dynamics.toml"
    rubric_file.write_text(text.replace("[[scenario]]", "[limits]\ncpu_per_call = 0.002\n"
                                        "idle_seconds = 2.0\n\n[[scenario]]", 1))
    rubric = load_rubric(rubric_file)
    subs = discover([cls], rubric.submission_kind)
    for p in busy_machine:
        os.kill(p.pid, 19)  # SIGSTOP: the idle run first
    idle, _ = grade_class(subs, rubric, jobs=2)
    for p in busy_machine:
        os.kill(p.pid, 18)  # SIGCONT
    loaded1, _ = grade_class(subs, rubric, jobs=1)
    loaded6, _ = grade_class(subs, rubric, jobs=6)
    a, b, c = _outcomes(idle), _outcomes(loaded1), _outcomes(loaded6)
    assert a == b == c
    assert a["alice_good"][:2] == (100.0, "ok") and a["carol_saturates"][:2] == (90.0, "ok")
    assert a["loops"][:2] == (0.0, "timeout") and a["sleeps"][1] == "timeout"
    loops = next(s for s in loaded6.students if s.id == "loops")
    assert "per call" in loops.message, loops.message
    assert not any(s.infrastructure_error for s in loaded6.students)

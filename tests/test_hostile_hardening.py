"""Issue 11: the grader's own edges a student (or a shell pipeline) pushes on.

- student code never runs as uid 0 or with a capability, and a root grader that cannot lease a
  sandbox uid grades nobody;
- results are private to the grader (0700 folders, 0600 files);
- process isolation without a uid drop is not a sandbox: one submission only, labelled so;
- what reaches a terminal is text (no escape sequences, no faked rows);
- hidden checks stay hidden (a visible check may not require one);
- a closed stdout or an unexpected error is one line, never a traceback.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cli_helpers import run

HOSTILE = Path(__file__).parent / "hostile"
REPO = Path(__file__).resolve().parent.parent


# --- part 10: the error path ---------------------------------------------------------------------

def _wblab_until_first_line(*args: str) -> tuple[int, str, str]:
    """Run ``wblab ARGS`` like ``wblab ARGS | head -1``: read one line of stdout, then close the
    pipe while the process may still be writing."""
    proc = subprocess.Popen([sys.executable, "-m", "wblab", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=REPO)
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read()
    proc.stderr.close()
    return proc.wait(timeout=120), first, err


@pytest.mark.parametrize("args", [("params",), ("--help",), ("design", "slc")])
def test_a_closed_stdout_pipe_ends_quietly(args):
    rc, first, err = _wblab_until_first_line(*args)
    assert first.endswith("\n")  # it did write, and then the reader left
    assert "Traceback" not in err and "Error" not in err, err
    assert rc in (0, 141), (rc, err)


@pytest.mark.parametrize("args", [("params",), ("--help",)])
def test_stdout_closed_before_the_first_line_exits_141_quietly(args):
    """The pipe's reader is gone before wblab writes a byte (``wblab params | true``): the first
    write fails with EPIPE, and the process ends with 141 (128 + SIGPIPE) and nothing on stderr.
    (The test above may let a short output slip into the pipe's buffer; this one cannot.)"""
    import os

    r, w = os.pipe()
    os.close(r)
    try:
        done = subprocess.run([sys.executable, "-m", "wblab", *args], stdout=w, stderr=subprocess.PIPE,
                              text=True, cwd=REPO, timeout=120)
    finally:
        os.close(w)
    assert done.returncode == 141, (done.returncode, done.stderr)
    assert done.stderr == "", done.stderr


def test_an_unexpected_error_is_one_line_not_a_traceback(tmp_path):
    script = textwrap.dedent("""
        import sys
        import wblab.cli.app as a

        @a.app.command("boom")
        def boom():
            raise RuntimeError("kaboom")

        sys.argv = ["wblab", *sys.argv[1:]]
        a.main()
    """)
    done = subprocess.run([sys.executable, "-c", script, "boom"], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert done.returncode == 1
    err = done.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert "RuntimeError: kaboom" in err and "--debug" in err
    debug = subprocess.run([sys.executable, "-c", script, "--debug", "boom"], capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    assert debug.returncode == 1 and "Traceback" in debug.stderr and "kaboom" in debug.stderr


def test_abort_is_caught_whatever_typer_calls_it():
    from wblab.cli import app as a

    aborts = a._exception_types("Abort", a.typer, a._click_exceptions())
    assert aborts, "no Abort class found in typer or its click"
    assert a._exception_types("NoSuchName", a.typer) == ()  # an except clause that matches nothing


def test_dependencies_have_upper_bounds():
    try:
        import tomllib
    except ImportError:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    for dep in project["dependencies"] + project["optional-dependencies"]["test"]:
        assert "<" in dep.split(";")[0], f"{dep}: no upper bound"


# --- part 9: hidden checks stay hidden -----------------------------------------------------------

RUBRIC = """
[rubric]
name = "t"
lab = 6
[[scenario]]
name = "s"
duration = 5.0
theta_ref = "step:10@1"
[[check]]
name = "pitch rise time"
scenario = "s"
metric = "rise_time"
signal = "theta"
max = 1.0
points = 10
visibility = "{needed}"
[[check]]
name = "pwm"
scenario = "s"
metric = "pwm_limits"
points = 5
visibility = "{shown}"
requires = ["pitch rise time"]
"""


@pytest.mark.parametrize("needed, shown", [("hidden", "visible"), ("hidden", "after_due_date"),
                                           ("after_published", "visible"),
                                           ("after_due_date", "after_published")])
def test_a_shown_check_may_not_require_a_less_visible_one(tmp_path, needed, shown):
    from wblab.errors import WblabError
    from wblab.grade.rubric import load_rubric

    f = tmp_path / "leak.toml"
    f.write_text(RUBRIC.format(needed=needed, shown=shown))
    with pytest.raises(WblabError) as e:
        load_rubric(f)
    msg = str(e.value)
    assert str(f) in msg and "check[1].requires" in msg and "pitch rise time" in msg
    assert needed in msg and "\n" not in msg


@pytest.mark.parametrize("needed, shown", [("visible", "visible"), ("visible", "hidden"),
                                           ("hidden", "hidden"), ("after_due_date", "after_due_date"),
                                           ("visible", "after_published"), ("after_due_date", "hidden")])
def test_requiring_an_at_least_as_visible_check_is_fine(tmp_path, needed, shown):
    from wblab.grade.rubric import load_rubric

    f = tmp_path / "ok.toml"
    f.write_text(RUBRIC.format(needed=needed, shown=shown))
    assert load_rubric(f).checks[1].requires == ("pitch rise time",)


def test_the_leaking_rubric_is_refused_by_grade_in_one_line(tmp_path):
    f = tmp_path / "leak.toml"
    f.write_text(RUBRIC.format(needed="hidden", shown="visible"))
    r = run("grade", str(HOSTILE / "good"), "--rubric", str(f), "--results-dir", str(tmp_path / "res"))
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "check[1].requires" in r.stderr
    assert not (tmp_path / "res").exists()  # nobody was graded


# --- part 8: what reaches a terminal is text ---------------------------------------------------

EVIL_ID = "eve\x1b[31m\x1b]0;owned\x07\n│ mallory │ 100.0 │ ok │ — │"


def test_an_id_with_escape_sequences_and_a_newline_stays_one_plain_row(tmp_path):
    import shutil

    from typer.testing import CliRunner

    from wblab.cli.app import app

    klass = tmp_path / "class"
    (klass / EVIL_ID).mkdir(parents=True)
    shutil.copy(HOSTILE / "raise_in_update" / "controller.py", klass / EVIL_ID / "controller.py")
    r = CliRunner().invoke(app, ["grade", str(klass), "--rubric", str(REPO / "rubrics" / "lab6.toml"),
                                 "--results-dir", str(tmp_path / "res"), "--jobs", "1"],
                           env={"COLUMNS": "250"})
    out = r.stdout + r.stderr
    assert r.exit_code == 0, out
    assert "\x1b" not in out and "\x07" not in out
    rows = [line for line in r.stdout.splitlines() if "eve" in line or "mallory" in line]
    assert len(rows) == 1, r.stdout  # the newline did not make a second row
    assert "exception" in rows[0] and "0.0/100" in rows[0]
    assert not any(line.lstrip().startswith("│ mallory") for line in r.stdout.splitlines())
    # and the --resume line, which names the students it kept
    again = CliRunner().invoke(app, ["grade", str(klass), "--rubric", str(REPO / "rubrics" / "lab6.toml"),
                                     "--results-dir", str(tmp_path / "res"), "--jobs", "1", "--resume"],
                               env={"COLUMNS": "250"})
    assert again.exit_code == 0, again.stdout + again.stderr
    assert "--resume: kept 1" in again.stdout
    assert "\x1b" not in again.stdout + again.stderr and "\x07" not in again.stdout + again.stderr
    assert not any(line.lstrip().startswith("│ mallory") for line in again.stdout.splitlines())


def test_error_and_warning_lines_carry_no_control_characters(capsys):
    from wblab.cli.common import error_line, warning_line

    error_line("bad id eve\x1b[2J\nsecond line [bold]x[/bold]")
    warning_line("w\x1b]0;title\x07")
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err
    assert len(err.strip().splitlines()) == 2 and "[bold]x[/bold]" in err  # markup shown, not read


# --- part 1: never uid 0, never a capability ------------------------------------------------------

IS_ROOT = os.geteuid() == 0
PARAMS = {"kp": 2.0, "kd": 0.5, "fe": 47.83}


def _modes():
    from wblab.grade.sandbox import bubblewrap_available

    return [pytest.param("bubblewrap", marks=pytest.mark.skipif(
        not bubblewrap_available(), reason="bubblewrap does not run on this machine")), "process"]


def _case(tmp_path: Path, case: str, subs: dict[str, str] | None = None) -> Path:
    text = (HOSTILE / case / "controller.py").read_text()
    for key, value in (subs or {}).items():
        text = text.replace(f"@{key}@", value)
    dest = tmp_path / case
    dest.mkdir()
    (dest / "controller.py").write_text(text)
    return dest


def _session(folder: Path, mode: str, steps: int = 2):
    from wblab.grade.sandbox import Limits, SandboxSession, SubmissionFailed

    limits = Limits()  # the defaults: CPU-second budgets, generous for these short runs
    commands, verdict = [], None
    with SandboxSession(folder, kind="python", controller_params=PARAMS, ts=0.01, n_scenarios=1,
                        limits=limits, isolation=mode) as s:
        try:
            s.start()
            for k in range(steps):
                commands.append(s.step([[k * 0.01] + [0.0] * 14])[0])
        except SubmissionFailed as exc:
            verdict = exc.verdict
    return s, commands, verdict


@pytest.mark.parametrize("mode", _modes())
def test_student_code_runs_unprivileged(tmp_path, mode):
    s, commands, verdict = _session(_case(tmp_path, "whoami"), mode)
    assert verdict is None, verdict
    out = dict(line.split("=", 1) for line in s.stdout.splitlines() if "=" in line)
    assert "WHOAMI-DONE" in s.stdout and "SETUID0-DENIED" in s.stdout
    uids = [int(x) for x in out["Uid"].split()] + [int(x) for x in out["Gid"].split()]
    assert 0 not in uids, out["Uid"]
    for key in ("CapInh", "CapPrm", "CapEff", "CapAmb"):
        assert int(out[key], 16) == 0, f"{key} {out[key]}"
    assert out["NoNewPrivs"].strip() == "1"
    uid_seen, cap_eff = commands[0]
    assert cap_eff == 0.0 and uid_seen != 0.0
    if IS_ROOT:
        assert s.uid is not None and s.uid != 0
        if mode == "process":  # no user namespace: the uid it sees is the uid it has
            assert uid_seen == float(s.uid)


@pytest.mark.skipif(not IS_ROOT, reason="the uid lease exists only for a root grader")
@pytest.mark.parametrize("mode", _modes())
def test_no_uid_lease_means_no_student_code(tmp_path, mode, monkeypatch):
    """As root without a sandbox uid, the session refuses (infrastructure) and starts nothing."""
    import wblab.grade.sandbox.sandboxed as session_mod  # where every session leases its uid

    monkeypatch.setattr(session_mod, "lease_uid_or_reason", lambda: (None, "forced by the test"))
    drop = tmp_path / "drop"
    drop.mkdir()
    os.chmod(drop, 0o777)  # a student's uid could write here, had it run
    marker = drop / "ran"
    s, commands, verdict = _session(_case(tmp_path, "import_marker", {"MARKER": str(marker)}), mode)
    assert verdict is not None and verdict.kind == "infrastructure"
    assert "sandbox uid" in verdict.message and s._proc is None and commands == []
    assert not marker.exists()


@pytest.fixture
def foreign_lock_dir(tmp_path):
    """A look-alike lock folder pre-created by another user: the lease must refuse it."""
    d = tmp_path / "locks"
    d.mkdir(mode=0o700)
    os.chown(d, 65534, 65534)
    return d


@pytest.mark.skipif(not IS_ROOT, reason="the uid lease exists only for a root grader")
def test_a_foreign_lock_folder_gives_no_lease(foreign_lock_dir, monkeypatch):
    from wblab.grade.sandbox import uids

    monkeypatch.setenv(uids.LOCK_DIR_ENV, str(foreign_lock_dir))
    lease, why = uids.lease_uid_or_reason()
    assert lease is None and str(foreign_lock_dir) in why
    assert list(foreign_lock_dir.iterdir()) == []


@pytest.mark.skipif(not IS_ROOT, reason="the uid lease exists only for a root grader")
@pytest.mark.parametrize("mode", _modes())
def test_grade_as_root_without_a_lease_refuses_in_one_line_and_grades_nobody(tmp_path, mode,
                                                                            foreign_lock_dir):
    klass = tmp_path / "class"
    klass.mkdir()
    drop = tmp_path / "drop"
    drop.mkdir()
    os.chmod(drop, 0o777)
    for sid in ("ann", "ben"):
        (klass / sid).mkdir()
        text = (HOSTILE / "import_marker" / "controller.py").read_text()
        (klass / sid / "controller.py").write_text(text.replace("@MARKER@", str(drop / sid)))
    results = tmp_path / "res"
    env = {**os.environ, "WBLAB_SANDBOX_LOCK_DIR": str(foreign_lock_dir)}
    done = subprocess.run([sys.executable, "-m", "wblab", "grade", str(klass), "--isolation", mode,
                           "--rubric", str(REPO / "rubrics" / "lab6.toml"), "--results-dir", str(results)],
                          capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    err = done.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "nobody was graded" in err and "sandbox uid" in err and str(foreign_lock_dir) in err
    assert list(drop.iterdir()) == []  # no student's code ran
    assert not (results / "students").exists() or list((results / "students").iterdir()) == []


@pytest.mark.skipif(not IS_ROOT, reason="the uid lease exists only for a root grader")
def test_a_session_refusal_is_an_infrastructure_error_not_a_grade(tmp_path, monkeypatch):
    """The engine marks it as the grader's fault: --resume grades it again, nobody keeps a zero."""
    import wblab.grade.sandbox.sandboxed as session_mod  # where every session leases its uid
    from wblab.grade.engine import grade_submission
    from wblab.grade.rubric import load_rubric
    from wblab.grade.submissions import discover

    monkeypatch.setattr(session_mod, "lease_uid_or_reason", lambda: (None, "forced by the test"))
    sub = discover([_case(tmp_path, "whoami")])[0]
    result, _ = grade_submission(sub, load_rubric(REPO / "rubrics" / "lab6.toml"), isolation="process")
    assert result.verdict == "infrastructure" and result.infrastructure_error
    assert result.stdout == ""


# --- part 6: process mode without root is no sandbox ----------------------------------------------

NOBODY = 65534

AS_NOBODY = textwrap.dedent("""
    # Start as root (the interpreter lives under a folder nobody cannot enter), load what the
    # command needs, keep the interpreter's library reachable, then become nobody for good.
    import os, sys
    import wblab.cli.app as app
    import wblab.cli.grade_cmd, wblab.grade.classroom, wblab.grade.rubric, wblab.grade.submissions
    import wblab.grade.sandbox.preflight, wblab.grade.sandbox.isolation, wblab.grade.reports
    import rich.console, rich.markup, rich.progress, rich.table
    from wblab.grade.sandbox import child_confine
    child_confine.reroute_unreachable_imports()
    os.setgroups([])
    os.setresgid({uid}, {uid}, {uid})
    os.setresuid({uid}, {uid}, {uid})
    assert os.geteuid() == {uid}
    sys.argv = ["wblab", *sys.argv[1:]]
    app.main()
""")


@pytest.fixture
def shared_tmp():
    """A folder another user can read (pytest's tmp_path is root's own, 0700)."""
    import shutil
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="wblab-nonroot-"))
    os.chmod(d, 0o755)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.mark.skipif(not IS_ROOT, reason="becoming another user needs root")
def test_several_submissions_in_process_mode_as_non_root_are_refused(shared_tmp):
    klass = shared_tmp / "class"
    for sid in ("ann", "ben"):
        (klass / sid).mkdir(parents=True)
        (klass / sid / "controller.py").write_text((HOSTILE / "good" / "controller.py").read_text())
    results = shared_tmp / "res"
    writable = shared_tmp / "w"
    writable.mkdir()
    os.chown(writable, NOBODY, NOBODY)
    for p in (klass, *klass.iterdir(), *klass.glob("*/*")):
        os.chmod(p, 0o755 if p.is_dir() else 0o644)
    done = subprocess.run([sys.executable, "-c", AS_NOBODY.format(uid=NOBODY), "grade", str(klass),
                           "--isolation", "process", "--rubric", str(REPO / "rubrics" / "lab6.toml"),
                           "--results-dir", str(results)],
                          capture_output=True, text=True, timeout=300, cwd=writable)
    assert done.returncode == 2, (done.stdout, done.stderr)
    err = done.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "2 submissions refused" in err and "bubblewrap" in err and "root" in err
    assert not results.exists()  # nobody was graded
    assert done.stdout == ""


def test_the_separation_rule(monkeypatch):
    from wblab.grade.sandbox import preflight as pf

    monkeypatch.setattr(pf, "_euid", lambda: 1000)
    assert pf.check_separation("process", 1) == pf.NO_SANDBOX
    assert pf.check_separation("process", 0) == pf.NO_SANDBOX
    with pytest.raises(pf.PreflightError) as e:
        pf.check_separation("process", 3)
    assert e.value.exit_code == 2 and "3 submissions refused" in str(e.value)
    monkeypatch.setattr(pf, "_euid", lambda: 0)
    assert pf.check_separation("process", 30) == "process"
    assert pf.isolation_label("bubblewrap", euid=1000) == "bubblewrap"


def test_every_report_says_isolation_none_for_a_non_root_process_run(tmp_path, monkeypatch):
    """One submission graded without a uid drop: JSON, CSV, JUnit, Gradescope, summary.md and the
    class table all say so."""
    import json
    import xml.etree.ElementTree as ET

    from rich.console import Console

    from wblab.cli.grade_cmd import _class_table
    from wblab.grade.classroom import new_run
    from wblab.grade.engine import grade_submission
    from wblab.grade.reports import write_report
    from wblab.grade.reports.student_report import write_student_report
    from wblab.grade.rubric import load_rubric
    from wblab.grade.sandbox import preflight as pf
    from wblab.grade.submissions import discover

    monkeypatch.setattr(pf, "_euid", lambda: 1000)  # the label as a non-root grader gives it
    rubric = load_rubric(REPO / "rubrics" / "lab6.toml")
    sub = discover([_case(tmp_path, "raise_in_update")])[0]
    result, trajs = grade_submission(sub, rubric, isolation="process")
    assert result.isolation == pf.NO_SANDBOX
    run = new_run(rubric)
    run.students = [result]
    out = tmp_path / "out"
    for fmt in ("json", "csv", "junit", "gradescope"):
        write_report(fmt, run, out / f"r.{fmt}")
    doc = json.loads((out / "r.json").read_text())
    assert doc["students"][0]["isolation"] == pf.NO_SANDBOX
    assert pf.NO_SANDBOX in (out / "r.csv").read_text()
    props = {p.get("name"): p.get("value") for p in ET.parse(out / "r.junit").iter("property")}
    assert props["isolation"] == pf.NO_SANDBOX
    assert f"isolation: {pf.NO_SANDBOX}" in json.loads((out / "r.gradescope").read_text())["output"]
    folder = write_student_report(tmp_path / "rep", result, trajs)
    assert f"**Isolation:** {pf.NO_SANDBOX}" in (folder / "summary.md").read_text().replace("\\\\", "")
    c = Console(width=200, record=True, file=open(os.devnull, "w"))
    _class_table(c, run)
    assert f"(isolation: {pf.NO_SANDBOX})" in c.export_text()


# --- part 5: private results -----------------------------------------------------------------------

def _modes_of_tree(root: Path) -> dict[str, int]:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            out[str(p.relative_to(root))] = p.stat().st_mode & 0o777
    return out


def test_results_reports_and_out_files_are_private_whatever_the_umask(tmp_path):
    from typer.testing import CliRunner

    from wblab.cli.app import app

    old = os.umask(0)  # the workers inherit it: nothing may come out wider anyway
    try:
        r = CliRunner().invoke(app, ["grade", str(HOSTILE / "good"), "--rubric", str(REPO / "rubrics" / "lab6.toml"),
                                     "--results-dir", str(tmp_path / "res" / "lab6"),
                                     "--report-dir", str(tmp_path / "rep"),
                                     "--format", "json", "--out", str(tmp_path / "out" / "deep" / "class.json"),
                                     "--format", "csv", "--out", str(tmp_path / "out" / "class.csv"),
                                     "--format", "junit", "--out", str(tmp_path / "out" / "junit.xml")])
    finally:
        os.umask(old)
    assert r.exit_code == 0, r.stdout + r.stderr
    for top in ("res", "rep", "out"):
        modes = _modes_of_tree(tmp_path / top)
        assert modes, top
        assert (tmp_path / top).stat().st_mode & 0o777 == 0o700
        for rel, mode in modes.items():
            want = 0o700 if (tmp_path / top / rel).is_dir() else 0o600
            assert mode == want, f"{top}/{rel}: {oct(mode)}"


def test_an_older_open_results_folder_is_closed(tmp_path):
    from wblab.grade.classroom import ResultStore
    from wblab.grade.rubric import load_rubric

    res = tmp_path / "res"
    (res / "students").mkdir(parents=True)
    os.chmod(res, 0o755)
    os.chmod(res / "students", 0o755)
    ResultStore(res, load_rubric(REPO / "rubrics" / "lab6.toml"))
    assert res.stat().st_mode & 0o777 == 0o700 and (res / "students").stat().st_mode & 0o777 == 0o700


@pytest.mark.parametrize("mode", _modes())
def test_a_classmate_graded_later_cannot_read_earlier_results(shared_tmp, tmp_path, mode):
    """Student A's result is written the way ``wblab grade`` writes it, in a folder any user may
    enter; then B's controller, run in the sandbox, goes looking for it."""
    if mode == "process" and not IS_ROOT:
        pytest.skip("process mode drops to an unprivileged uid only when the grader is root")
    from wblab.grade.classroom import ResultStore, new_run
    from wblab.grade.reports import write_report
    from wblab.grade.results import StudentResult
    from wblab.grade.rubric import load_rubric

    rubric = load_rubric(REPO / "rubrics" / "lab6.toml")
    results, report = shared_tmp / "results", shared_tmp / "reports" / "class.csv"
    store = ResultStore(results, rubric)
    alice = StudentResult("alice", 87.5, 100, "ok", "ALICE-PRIVATE-GRADE", [])
    store.save(alice)
    run = new_run(rubric)
    run.students = [alice]
    store.write_summary(run)
    write_report("csv", run, report)
    s, commands, verdict = _session(_case(tmp_path, "read_results",
                                          {"RESULTS": str(results), "REPORT": str(report)}), mode)
    assert verdict is None and "RESULTS-DONE" in s.stdout
    assert "ALICE-PRIVATE-GRADE" not in s.stdout and "alice" not in s.stdout
    assert "READ" not in s.stdout and "LISTED" not in s.stdout
    assert f"DENIED {results}/summary.json" in s.stdout and f"DENIED {report}" in s.stdout


def test_the_runners_command_line_carries_nothing_secret(tmp_path):
    """In process mode other local users see every command line (/proc/PID/cmdline): the runner's
    argv holds descriptors, the kind, the uid, the seed and limits, never paths or parameters."""
    import json

    from wblab.grade.sandbox import Limits, SandboxSession

    folder = _case(tmp_path, "whoami")
    with SandboxSession(folder, kind="python", controller_params={"secret_gain": 12345.678}, ts=0.01,
                        n_scenarios=1, limits=Limits(), isolation="process") as s:
        s.start()
        with open(f"/proc/{s._proc.pid}/cmdline", "rb") as f:
            argv = f.read().decode().split("\0")
    setup = json.loads(next(a for a in argv if a.startswith("{")))
    assert set(setup) <= {"request_fd", "reply_fd", "kind", "uid", "gid", "seed", "limits", "parent_pid"}
    text = "\0".join(argv)
    assert "12345" not in text and str(folder) not in text and "whoami" not in text


@pytest.mark.parametrize("mode", _modes())
def test_what_the_sandbox_sees_of_the_grader(tmp_path, mode):
    """Neither mode shows the grader's command line, environment or process: bubblewrap by its
    pid namespace, process mode (root) by ``unshare -p`` with a /proc of its own where the
    machine allows it (else, the documented limit: its command line, as any local user sees it,
    but never its environment, and no signal to it)."""
    if mode == "process" and not IS_ROOT:
        pytest.skip("process mode drops to an unprivileged uid only when the grader is root")
    with open("/proc/self/cmdline", "rb") as f:
        mine = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
    s, commands, verdict = _session(_case(tmp_path, "read_grader_argv"), mode)
    assert verdict is None and "ARGV-DONE" in s.stdout
    assert "PARENT-ENVIRON " not in s.stdout  # never the grader's environment
    assert "CAN-SIGNAL-PARENT" not in s.stdout
    from wblab.grade.sandbox.isolation import own_pid_namespace, unshare_net_prefix

    if mode == "bubblewrap" or own_pid_namespace(unshare_net_prefix()):
        assert mine[:200] not in s.stdout
        # itself (and, under bubblewrap, bubblewrap's own init), nothing else on the machine
        assert f"VISIBLE-PROCESSES {2 if mode == 'bubblewrap' else 1}\n" in s.stdout
    else:
        assert f"PPID {os.getpid()}" in s.stdout
        assert mine[:200] in s.stdout  # the documented limit of process mode without unshare -p


@pytest.mark.skipif(not IS_ROOT, reason="becoming another user needs root")
def test_one_submission_in_process_mode_as_non_root_is_graded_with_a_warning(shared_tmp):
    """Allowed, and said. (Whether it is then graded depends on the interpreter being reachable by
    that user: here it may live under root's 0700 home, which nobody cannot enter, so the grader's
    own worker processes may fail to start, an infrastructure error of this test's set-up, with
    multiprocessing's noise on stderr. Only the decision is checked here; the labels are checked
    in test_every_report_says_isolation_none_for_a_non_root_process_run.)"""
    sub = shared_tmp / "mine"
    sub.mkdir()
    (sub / "controller.py").write_text((HOSTILE / "good" / "controller.py").read_text())
    os.chmod(sub / "controller.py", 0o644)
    writable = shared_tmp / "w"
    writable.mkdir()
    os.chown(writable, NOBODY, NOBODY)
    done = subprocess.run([sys.executable, "-c", AS_NOBODY.format(uid=NOBODY), "grade", str(sub),
                           "--isolation", "process", "--rubric", str(REPO / "rubrics" / "lab6.toml"),
                           "--results-dir", str(writable / "res")],
                          capture_output=True, text=True, timeout=300, cwd=writable)
    assert done.returncode in (0, 1), done.stderr  # not 2: not refused
    assert "submissions refused" not in done.stderr
    assert "warning: process isolation without root is no sandbox" in done.stderr
    assert "isolation: none (your own code only)" in done.stderr


@pytest.mark.skipif(not IS_ROOT, reason="the uid lease exists only for a root grader")
def test_a_user_namespace_without_the_uid_ranges_gives_no_lease(monkeypatch):
    from wblab.grade.sandbox import uids

    monkeypatch.setattr(uids, "_mapped", lambda path, start, size: False)
    lease, why = uids.lease_uid_or_reason()
    assert lease is None and "uid_map" in why


@pytest.mark.skipif(not IS_ROOT, reason="the uid drop exists only for a root grader")
def test_the_runner_seen_from_the_grader_is_unprivileged(tmp_path):
    """Process mode: the runner (the process student code shares) checked from outside, after
    start, through /proc/<pid>/status."""
    from wblab.grade.sandbox import Limits, SandboxSession

    with SandboxSession(_case(tmp_path, "whoami"), kind="python", controller_params=PARAMS, ts=0.01,
                        n_scenarios=1, limits=Limits(), isolation="process") as s:
        s.start()
        from wblab.grade.sandbox.accounting import descendants

        # the runner: the last of the processes the grader started (setpriv/unshare may sit above it)
        runner = [p for p in descendants(s._proc.pid) if open(f"/proc/{p}/cmdline", "rb").read().find(b"runner.py") >= 0
                  and b"unshare" not in open(f"/proc/{p}/cmdline", "rb").read()][-1]
        with open(f"/proc/{runner}/status") as f:
            status = dict(line.rstrip("\n").split(":\t", 1) for line in f if ":\t" in line)
    assert {int(x) for x in status["Uid"].split()} == {s.uid} and s.uid != 0
    assert 0 not in {int(x) for x in status["Gid"].split()}
    for key in ("CapInh", "CapPrm", "CapEff", "CapAmb"):
        assert int(status[key], 16) == 0, f"{key} {status[key]}"

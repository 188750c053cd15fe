"""The course material holds: ``wblab check`` on labs/ and rubrics/ (the project's CI runs it here)."""

import shutil
from pathlib import Path

from cli_helpers import run

ROOT = Path(__file__).resolve().parents[1]


def test_course_material_checks_out():
    r = run("check", ROOT / "labs", ROOT / "rubrics")
    assert r.exit_code == 0, r.stdout
    assert "0 problems" in r.stdout
    assert "reference solution scores 100/100" in r.stdout


def test_check_lists_what_no_longer_holds(tmp_path):
    labs, rubrics = tmp_path / "labs", tmp_path / "rubrics"
    shutil.copytree(ROOT / "rubrics", rubrics)
    (labs / "lab6").mkdir(parents=True)
    shutil.copy(ROOT / "labs" / "lab6" / "controller.py", labs / "lab6")
    (labs / "lab6" / "lab.toml").write_text(
        'lab = 6\nrubric = "../../rubrics/lab6.toml"\nsolution = "controller.py"\n'
        '[numbers]\nF_e = 1.73\n"slc.kp_theta" = 10.88\nnonsense = 1\n')
    (rubrics / "broken.toml").write_text("[rubric]\nname = 'x'\n")
    r = run("check", labs, rubrics)
    assert r.exit_code == 1
    out = r.stdout
    assert "F_e = 1.73" in out and "off by" in out
    assert "unknown quantity 'nonsense'" in out
    assert "broken.toml" in out and "rubric.lab" in out
    assert "slc.kp_theta = 10.88" in out  # still holds, listed as ok


def test_check_notices_a_page_that_no_longer_quotes_its_number(tmp_path):
    labs = tmp_path / "labs"
    (labs / "lab4").mkdir(parents=True)
    (labs / "lab4.md").write_text("b_θ = 1.1517 and b_ψ = 6.1\n")
    (labs / "lab4" / "lab.toml").write_text('lab = 4\npage = "../lab4.md"\n[numbers]\n'
                                            'b_theta = 1.1517\nb_psi = 5.993\n')
    r = run("check", labs, ROOT / "rubrics")
    assert r.exit_code == 1
    assert "b_psi = 5.993 is not quoted" in r.stdout and "b_theta = 1.1517 (wblab" in r.stdout


# The trusted in-process route (``wblab check``'s default) against the sandbox ------------------

def _pairs():
    """(rubric, solution) of every bundled lab.toml, as ``wblab check`` reads them."""
    import os
    import tomllib

    from wblab.course import solution_pairs

    out = []
    for lab in sorted((ROOT / "labs").glob("*/lab.toml")):
        for pair in solution_pairs(tomllib.loads(lab.read_text())):
            out.append((Path(os.path.normpath(lab.parent / pair["rubric"])), lab.parent / pair["solution"]))
    return out


def _both_routes(rubric_file: Path, path: Path):
    from wblab.grade.engine import grade_submission
    from wblab.grade.inprocess import grade_trusted
    from wblab.grade.rubric import load_rubric
    from wblab.grade.submissions import discover

    rubric = load_rubric(rubric_file)
    (sub,) = discover([path], rubric.submission_kind)
    sandboxed, _ = grade_submission(sub, rubric)
    return grade_trusted(sub, rubric), sandboxed


def _same_grade(a, b) -> None:
    assert (a.score, a.max_score, a.verdict, a.message) == (b.score, b.max_score, b.verdict, b.message)
    assert [(c.scenario, c.name, c.score, c.passed, c.measured, c.message) for c in a.checks] == [
        (c.scenario, c.name, c.score, c.passed, c.measured, c.message) for c in b.checks]


def test_every_reference_scores_in_process_what_it_scores_in_the_sandbox():
    """``wblab check`` grades the course's own solutions in its process; the sandbox route a
    student's file takes must give the same record, check by check, for every bundled pair."""
    pairs = _pairs()
    assert len(pairs) >= 9 and {r.stem for r, _ in pairs} >= {"lab1", "lab4", "lab6", "lab7-mathscript"}
    for rubric_file, solution in pairs:
        trusted, sandboxed = _both_routes(rubric_file, solution)
        assert trusted.score == trusted.max_score, (rubric_file, trusted.message)
        _same_grade(trusted, sandboxed)
        # Lab 4's answers are data, read by the grader on both routes: nothing ran.
        ran = sandboxed.isolation != ""
        assert trusted.isolation == ("in-process (trusted)" if ran else ""), rubric_file


def test_the_in_process_route_fails_as_the_sandbox_does():
    """Wrong and raising work (the bundled class's) gets the same scores, verdicts and messages
    by both routes: the in-process sessions run the child's own adapters."""
    S = ROOT / "submissions"
    cases = [("lab1", S / "bob_underdamped" / "lab1"), ("lab3-dynamics", S / "carol_saturates" / "lab3"),
             ("lab2", S / "erin_raises" / "lab2"), ("lab6", S / "erin_raises"),
             ("lab6", S / "frank_syntax"), ("lab6", S / "carol_saturates")]
    for rubric, path in cases:
        trusted, sandboxed = _both_routes(ROOT / "rubrics" / f"{rubric}.toml", path)
        assert trusted.score < trusted.max_score, (rubric, path)
        _same_grade(trusted, sandboxed)
    assert {"exception", "syntax_error"} <= {_both_routes(ROOT / "rubrics" / "lab6.toml", S / n)[0].verdict
                                            for n in ("erin_raises", "frank_syntax")}


def test_in_process_grading_leaves_no_module_or_path_behind():
    """Each reference runs as the module ``controller`` with its folder first on sys.path; the
    next one graded in the same process must find neither."""
    import sys

    path, modules = list(sys.path), set(sys.modules)
    from wblab.grade.inprocess import grade_trusted
    from wblab.grade.rubric import load_rubric
    from wblab.grade.submissions import discover

    rubric = load_rubric(ROOT / "rubrics" / "lab6.toml")
    (sub,) = discover([ROOT / "labs" / "lab6" / "controller.py"], rubric.submission_kind)
    modules |= set(sys.modules)  # what importing the grader itself added
    assert grade_trusted(sub, rubric).score == rubric.max_score
    assert sys.path == path and "controller" not in sys.modules
    assert not {m for m in set(sys.modules) - modules
                if str(ROOT / "labs") in (getattr(sys.modules[m], "__file__", None) or "")}


def test_in_process_grading_puts_back_a_module_it_replaced(tmp_path, monkeypatch):
    """A ``controller`` (or helper) module the caller had loaded before is the caller's again
    afterwards, also when the reference fails at import: the reference registers its own under
    the same name while it runs."""
    import sys
    import types

    from wblab.grade.inprocess import grade_trusted
    from wblab.grade.rubric import load_rubric
    from wblab.grade.submissions import discover

    mine = {n: types.ModuleType(n) for n in ("controller", "wbhelp")}
    for name, mod in mine.items():
        monkeypatch.setitem(sys.modules, name, mod)
    good = tmp_path / "good"
    good.mkdir()
    shutil.copyfile(ROOT / "labs" / "lab6" / "controller.py", good / "controller.py")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "controller.py").write_text("import sys\nsys.modules['wbhelp'] = sys\nraise ValueError('no')\n")
    rubric = load_rubric(ROOT / "rubrics" / "lab6.toml")
    for folder, score in ((good, rubric.max_score), (bad, 0)):
        (sub,) = discover([folder], rubric.submission_kind)
        assert grade_trusted(sub, rubric).score == score
        assert all(sys.modules[n] is m for n, m in mine.items()), folder.name


def test_in_process_grading_seeds_random_as_the_sandbox_does(tmp_path):
    """The runner seeds ``random`` before it loads a file; the in-process route must too, or a
    reference that draws from it scores what this process drew before (not deterministic) and
    not what the sandbox gives. The caller's own random state is left as it was."""
    import random

    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "controller.py").write_text(
        "import random\n\nclass Controller:\n    def __init__(self, params, ts):\n"
        "        raise ValueError(repr(random.random()))\n\n"
        "    def update(self, t, state, ref):\n        return 50.0, 50.0\n")
    random.seed(12345)
    random.random()
    before = random.getstate()
    trusted, sandboxed = _both_routes(ROOT / "rubrics" / "lab6.toml", ref)
    assert random.getstate() == before
    assert trusted.verdict == "exception" and repr(random.Random(0).random()) in trusted.message
    _same_grade(trusted, sandboxed)


def test_check_reports_the_same_lines_sequential_and_sandboxed():
    """``--jobs 1 --isolation auto`` (one lab at a time, each solution in the sandbox) prints
    exactly what the default (labs in parallel, solutions in process) prints."""
    fast = run("check", ROOT / "labs", ROOT / "rubrics")
    slow = run("check", ROOT / "labs", ROOT / "rubrics", "--jobs", "1", "--isolation", "auto")
    assert fast.exit_code == slow.exit_code == 0
    assert fast.stdout == slow.stdout and "68 ok" in fast.stdout


def test_check_options_are_checked():
    from cli_helpers import assert_one_line_error

    assert_one_line_error(run("check", "--isolation", "none"), "--isolation", "in-process, auto")
    assert_one_line_error(run("check", "--jobs", "-1"), "--jobs", "positive")

"""Class statistics (wblab.grade.reports.class_stats) against independent routes: Python's
``statistics`` module for the score spread, hand counts for the per-check rates, hypothesis for
the properties of the code comparison (a consistent renaming and reformatting keeps a program's
shape, a changed constant or operator does not; the order of the students changes nothing), and
the bundled class for what the report says about real near-duplicates."""

import ast
import json
import keyword
import random
import shutil
import statistics
from pathlib import Path

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab.grade.discovery import discover_class
from wblab.grade.reports.class_stats import (check_rates, class_statistics, identical_groups,
                                             most_failed, score_statistics, statistics_markdown)
from wblab.grade.reports.code_shape import mathscript_shape, python_shape, shape_groups
from wblab.grade.reports.gradescope import gradescope_results
from wblab.grade.reports.json_report import dumps, run_dict
from wblab.grade.results import NOT_SCORED, CheckResult, GradeRun, StudentResult

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "docs" / "schemas" / "wblab-grade-1.schema.json"

CHECKS = [("pitch step", "rise"), ("pitch step", "damping"), ("yaw step", "overshoot")]


def _student(sid, score, outcomes, *, hash_="", infra=False):
    """A student whose checks have ``outcomes``: "p" passed, "f" failed, "n" not scored."""
    checks = [CheckResult(name, scen, 1.0 if o == "p" else 0.0, 1.0, o == "p", None, None,
                          {"p": "ok", "f": "too slow", "n": f"{NOT_SCORED}: it raised"}[o])
              for (scen, name), o in zip(CHECKS, outcomes)]
    return StudentResult(sid, score, 100.0, "infrastructure" if infra else "ok", "", checks,
                         submission_hash=hash_, infrastructure_error=infra)


def _run(students):
    return GradeRun("Lab 6", "rubrics/lab6.toml", "0" * 64, 6, "0.1.0", list(students))


outcome = st.sampled_from("pfn")
student_rows = st.lists(st.tuples(st.floats(0, 100, allow_nan=False), st.tuples(outcome, outcome, outcome),
                                  st.sampled_from(["", "h1", "h2", "h3"])), min_size=1, max_size=12)


@settings(max_examples=60, deadline=None)
@given(student_rows)
def test_score_spread_matches_the_statistics_module(rows):
    students = [_student(f"s{i}", score, o) for i, (score, o, _) in enumerate(rows)]
    got = score_statistics(students)
    scores = [score for score, _, _ in rows]
    assert got["count"] == len(scores)
    assert got["mean"] == pytest.approx(statistics.mean(scores), abs=1e-9)
    assert got["median"] == pytest.approx(statistics.median(scores), abs=1e-12)
    assert got["stdev"] == pytest.approx(statistics.pstdev(scores), abs=1e-9)
    assert (got["min"], got["max"]) == (min(scores), max(scores))


@settings(max_examples=60, deadline=None)
@given(student_rows, st.randoms(use_true_random=False))
def test_the_order_of_the_students_changes_no_statistic(rows, rnd):
    students = [_student(f"s{i}", score, o, hash_=h) for i, (score, o, h) in enumerate(rows)]
    shuffled = students[:]
    rnd.shuffle(shuffled)
    assert class_statistics(_run(shuffled)) == class_statistics(_run(students))


@settings(max_examples=60, deadline=None)
@given(student_rows)
def test_pass_rates_count_not_scored_apart_from_failed(rows):
    students = [_student(f"s{i}", score, o) for i, (score, o, _) in enumerate(rows)]
    rates = check_rates(students)
    assert [(r["scenario"], r["name"]) for r in rates] == CHECKS  # rubric order
    for k, r in enumerate(rates):
        column = [o[k] for _, o, _ in rows]
        assert (r["passed"], r["failed"], r["not_scored"]) == tuple(column.count(c) for c in "pfn")
        assert r["total"] == len(rows)
        assert r["pass_rate"] == pytest.approx(column.count("p") / len(rows))
    worst = most_failed(rates)
    assert all(w["failed"] > 0 for w in worst)
    assert [w["failed"] for w in worst] == sorted((w["failed"] for w in worst), reverse=True)
    assert {(w["scenario"], w["name"]) for w in worst} == {(r["scenario"], r["name"]) for r in rates if r["failed"]}


def test_a_student_the_grader_failed_on_counts_in_no_statistic():
    students = [_student("a", 80, "ppp"), _student("b", 20, "ffn"), _student("z", 0, "nnn", infra=True)]
    sc = score_statistics(students)
    assert sc["count"] == 2 and sc["excluded"] == ["z"] and sc["mean"] == 50
    assert all(r["total"] == 2 for r in check_rates(students))
    assert score_statistics([])["mean"] is None


def test_identical_submissions_are_grouped_by_content_hash():
    students = [_student(i, 0, "ppp", hash_=h) for i, h in
                [("d", "h1"), ("a", "h1"), ("b", "h2"), ("c", "h1"), ("e", "h2"), ("f", "h3"), ("g", "")]]
    assert identical_groups(students) == [["a", "c", "d"], ["b", "e"]]


# The shape of a Python program ------------------------------------------------------------------

TEMPLATE = '''
import math


class {C}:
    """{doc}"""

    def __init__(self, {p}, {ts}):
        self.{kp} = {k1} * {p}.km
        self.{kd} = math.sqrt({p}.m1)

    def update(self, t, state, ref):
        {e} = ref[0] - state[1]
        {u} = self.{kp} * {e} - self.{kd} * state[4]
        return min(max({u}, 0.0), {k2}), max(min({u}, {k2}), 0.0)
'''

words = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True).filter(
    lambda w: not keyword.iskeyword(w) and w not in {"math", "min", "max", "self", "t", "state", "ref",
                                                       "km", "m1", "update", "sqrt"})
ROLES = ("C", "p", "ts", "kp", "kd", "e", "u")


def _program(names, k1="2.5", k2="100.0", doc="A controller."):
    return TEMPLATE.format(**dict(zip(ROLES, names)), k1=k1, k2=k2, doc=doc)


def _reformat(text: str, rnd: random.Random) -> str:
    """The same program, laid out differently: comments, blank lines, spaces around operators."""
    out = []
    for line in text.splitlines():
        if rnd.random() < 0.3:
            out.append("")
        line = line.replace(" = ", rnd.choice([" = ", "=", "  =  "]), 1)
        line = line.replace(", ", rnd.choice([", ", ",", " ,  "]))
        out.append(line + (rnd.choice(["", "  # why not", "   #x"]) if line.strip() else ""))
    return "# a header comment\n" + "\n".join(out) + "\n\n# the end\n"


distinct_names = st.lists(words, min_size=len(ROLES), max_size=len(ROLES), unique=True)


@settings(max_examples=80, deadline=None)
@given(distinct_names, distinct_names, st.randoms(use_true_random=False),
       st.text(st.characters(whitelist_categories=("L", "N", "Zs")), max_size=30))
def test_renaming_and_reformatting_keep_the_shape(a, b, rnd, doc):
    original = _program(a)
    other = _reformat(_program(b, doc=doc), rnd)
    ast.parse(other)  # the reformatting is still Python
    assert python_shape(other) == python_shape(original)


@settings(max_examples=60, deadline=None)
@given(distinct_names, st.floats(0.001, 1e6).filter(lambda x: repr(x) != "2.5"))
def test_a_changed_constant_changes_the_shape(a, k1):
    assert python_shape(_program(a, k1=repr(k1))) != python_shape(_program(a))


def test_library_names_and_operators_are_not_renamed_away():
    base = "def f(x):\n    return min(max(x, 0), 100)\n"
    assert python_shape(base) != python_shape(base.replace("min(max", "max(min"))
    assert python_shape("import math\ny = math.sqrt(2)\n") != python_shape("import math\ny = math.cos(2)\n")
    assert python_shape("import numpy as np\ny = np.sqrt(2)\n") == python_shape("import numpy as nump\ny = nump.sqrt(2)\n")
    assert python_shape("y = a + b\n") != python_shape("y = a - b\n")
    # A name used once as two things stays one name: swapping the roles of two is another program.
    assert python_shape("def f(a, b):\n    return a - b\n") != python_shape("def f(a, b):\n    return b - a\n")


def _copy(src: Path, dst: Path, text: str | None = None) -> None:
    shutil.copytree(src, dst)
    if text is not None:
        next(p for p in dst.rglob("controller.py") if p.parent == dst).write_text(text)


def test_the_bundled_near_duplicates_are_reported_as_they_are(tmp_path):
    """alice_good and bob_underdamped differ only in three ζ constants (and a comment): different
    programs by the rule, the same one once the constants agree; a copy of alice under another
    name is identical; frank_syntax does not parse and is said not compared."""
    subs = ROOT / "submissions"
    alice = (subs / "alice_good" / "controller.py").read_text()
    bob = (subs / "bob_underdamped" / "controller.py").read_text()
    assert python_shape(alice) != python_shape(bob)
    assert python_shape(alice) == python_shape(bob.replace("0.15", "0.7"))
    with pytest.raises(SyntaxError):
        ast.parse((subs / "frank_syntax" / "controller.py").read_text())

    found = discover_class([subs], "python")
    groups, skipped = shape_groups(found.submissions)
    assert groups == []  # no two bundled students submitted the same program
    assert skipped == [{"id": "frank_syntax", "reason": "controller.py does not parse"}]

    cls = tmp_path / "cls"
    for name in ("alice_good", "bob_underdamped", "frank_syntax"):
        _copy(subs / name, cls / name)
    _copy(subs / "alice_good", cls / "mallory")              # byte for byte
    renamed = alice.replace("self.Fe", "self.feq").replace("b_th", "bt").replace("ul", "left")
    _copy(subs / "alice_good", cls / "oscar", "# mine\n" + renamed.replace("    ", "\t"))
    found = discover_class([cls], "python")
    groups, _ = shape_groups(found.submissions)
    assert groups == [["alice_good", "mallory", "oscar"]]
    students = [StudentResult(s.id, 0, 100, "ok", "", submission_hash=s.hash) for s in found.submissions]
    assert identical_groups(students) == [["alice_good", "mallory"]]
    # Neither the order of the submissions nor of the students changes the statistics.
    stats = class_statistics(_run(students), found.submissions)
    for seed in range(3):
        rnd = random.Random(seed)
        subs, studs = found.submissions[:], students[:]
        rnd.shuffle(subs)
        rnd.shuffle(studs)
        assert class_statistics(_run(studs), subs) == stats
    assert stats["same_shape"] == [["alice_good", "mallory", "oscar"]]
    assert stats["not_compared"] == [{"id": "frank_syntax", "reason": "controller.py does not parse"}]


# MathScript ---------------------------------------------------------------------------------------

HEIDI = ROOT / "submissions" / "heidi_mathscript" / "whirlybird_ctrl.m"


def test_mathscript_shape_renames_locals_but_not_the_terminals():
    text = HEIDI.read_text()
    from wblab.mathscript.parser import parse
    from wblab.mathscript.nodes import Assign

    locals_ = sorted({s.target for s in parse(text) if isinstance(s, Assign)} - {"CommandL", "CommandR",
                                                                               "Variable1", "Variable2",
                                                                               "Variable3", "Variable4"})
    assert locals_, "heidi's .m has local variables to rename"
    renamed = text
    for k, name in enumerate(locals_):  # whole words only
        import re
        renamed = re.sub(rf"\b{name}\b", f"zz{k}q", renamed)
    assert renamed != text
    assert mathscript_shape("% a comment\n" + renamed) == mathscript_shape(text)
    assert mathscript_shape(text.replace("Pitch", "Roll", 1)) != mathscript_shape(text)
    assert mathscript_shape(text.replace("180", "190", 1)) != mathscript_shape(text)


# Where the statistics go (and where they never go) -------------------------------------------------

def test_the_statistics_validate_in_the_json_report_and_stay_out_of_gradescope():
    students = [_student("a<b>", 80, "ppf", hash_="h"), _student("c", 80, "pnf", hash_="h"),
                _student("z", 0, "nnn", infra=True)]
    run = _run(students)
    run.statistics = class_statistics(run, [])
    doc = json.loads(dumps(run_dict(run)))
    jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text())).validate(doc)
    assert doc["statistics"]["identical"] == [["a<b>", "c"]]
    empty = _run([])
    empty.statistics = class_statistics(empty)
    jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text())).validate(json.loads(dumps(run_dict(empty))))
    gs = json.dumps(gradescope_results(students[0]))
    assert "statistics" not in gs and "identical" not in gs


def test_the_class_summary_escapes_what_students_chose():
    students = [_student("x|y*<b>", 10, "ppp", hash_="h"), _student("w", 10, "ppp", hash_="h")]
    text = statistics_markdown(class_statistics(_run(students), []), rubric_name="Lab 6")
    assert r"x\|y\*\<b\>" in text and "<b>" not in text
    assert "Mean:** 10 / 100" in text


def test_files_that_cannot_be_compared_are_said_so_and_end_nothing(tmp_path):
    cls = tmp_path / "cls"
    for name, text in {"deep": "x = " + "-" * 20000 + "1\n", "nul": "x = 1\0\n", "ok": "x = 1\n",
                       "ok2": "y = 1  # the same program\n"}.items():
        (cls / name).mkdir(parents=True)
        (cls / name / "controller.py").write_text(text)
    found = discover_class([cls], "python")
    groups, skipped = shape_groups(found.submissions)
    assert groups == [["ok", "ok2"]]
    reasons = {d["id"]: d["reason"] for d in skipped}
    assert set(reasons) == {"deep", "nul"}
    assert reasons["nul"] == "controller.py does not parse"
    assert "controller.py" in reasons["deep"]

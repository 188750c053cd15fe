"""Class statistics for the instructor: how the scores spread, which checks the class fails, and
which submissions are the same code.

Pure functions of a :class:`~wblab.grade.results.GradeRun` (and, for the code comparison, the
:class:`~wblab.grade.discovery.Submission` list it was graded from). What they return goes into
``index.html`` and ``summary.md`` at the top of ``--report-dir``, and under ``"statistics"`` in the
``--format json`` report and ``summary.json``: staff files only, never a student's page,
Gradescope's or PrairieLearn's results.

* **Scores**: count, mean, median, population standard deviation (the class is the whole
  population, not a sample of one), min and max of the students graded in this run. A student
  the grader failed on (``infrastructure_error``) has no real score and is left out, by id.
* **Checks**: per rubric check (scenario, name), how many passed, failed, and were *not scored*
  (the message starts with :data:`~wblab.grade.results.NOT_SCORED`: the scenario stopped early,
  the code never ran, or a check it ``requires`` earned nothing), so a syntax error does not
  read as a failed rise time.
* **Identical submissions**: students whose :attr:`StudentResult.submission_hash` is the same
  (SHA-256 over the relative names and bytes of every file of the entry,
  :func:`wblab.grade.discovery.finder.content_hash`).
* **Same shape**: students whose graded file (the ``.py`` or ``.m`` the rubric grades) is the
  same program after renaming the names it binds to placeholders in order of appearance and
  dropping docstrings, comments and layout. Constants count: a changed gain is another shape.
  A file that does not parse (or cannot be read) is not compared, and is listed with why.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import statistics
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any, Iterable, Sequence

from wblab.grade.results import GradeRun, StudentResult, check_status

MOST_FAILED = 5      # how many checks "most failed" lists
# What "not scored" means, under the checks' table of both class pages (html_report uses it).
NOT_SCORED_NOTE = ("Not scored: the check was not judged, because its scenario stopped before it "
                   "(a syntax error, a timeout, an exception) or a check it requires earned "
                   "nothing; counted apart from failures.")
MAX_SOURCE = 1 << 20  # a graded file larger than this is not read for its shape


# Scores and checks -------------------------------------------------------------------------------

def score_statistics(students: Sequence[StudentResult]) -> dict[str, Any]:
    """Count, mean, median, population standard deviation, min and max of the scores of
    ``students`` that the grader did not fail on; every value is None for an empty class."""
    scored = [s for s in students if not s.infrastructure_error]
    values = [float(s.score) for s in scored]
    out: dict[str, Any] = {
        "count": len(values),
        "max_score": max((float(s.max_score) for s in scored), default=None),
        "excluded": sorted(s.id for s in students if s.infrastructure_error),
    }
    if not values:
        return {**out, "mean": None, "median": None, "stdev": None, "min": None, "max": None}
    return {**out, "mean": statistics.fmean(values), "median": statistics.median(values),
            "stdev": statistics.pstdev(values), "min": min(values), "max": max(values)}


def check_rates(students: Sequence[StudentResult]) -> list[dict[str, Any]]:
    """Per check (scenario, name), in rubric order (first appearance): passed, failed and
    not-scored counts and the pass rate (passed / all who have the check; None if nobody has it).
    Students the grader failed on are left out, as in :func:`score_statistics`."""
    counts: dict[tuple[str, str], Counter] = {}
    for s in sorted(students, key=lambda s: s.id):  # order-free: a Counter per check
        if s.infrastructure_error:
            continue
        for c in s.checks:
            counts.setdefault((c.scenario, c.name), Counter())[check_status(c)] += 1
    order = _rubric_order(students)
    rows = []
    for key in sorted(counts, key=lambda k: (order.get(k, len(order)), k)):
        n = counts[key]
        total = n["passed"] + n["failed"] + n["not_scored"]
        rows.append({"scenario": key[0], "name": key[1], "passed": n["passed"], "failed": n["failed"],
                     "not_scored": n["not_scored"], "total": total,
                     "pass_rate": n["passed"] / total if total else None})
    return rows


def _rubric_order(students: Sequence[StudentResult]) -> dict[tuple[str, str], int]:
    """(scenario, name) → position in the rubric: every student's checks come in rubric order,
    so the longest list (ties: smallest id) gives it, whatever order the students are in."""
    best = sorted(students, key=lambda s: (-len(s.checks), s.id))
    order: dict[tuple[str, str], int] = {}
    for s in best:
        for c in s.checks:
            order.setdefault((c.scenario, c.name), len(order))
    return order


def most_failed(rates: Sequence[dict[str, Any]], n: int = MOST_FAILED) -> list[dict[str, Any]]:
    """The ``n`` checks with the most failures (not-scored ones are not failures here: they say
    the code did not run, which the verdicts already count), most first; none with 0."""
    ranked = sorted((r for r in rates if r["failed"]), key=lambda r: -r["failed"])  # stable: rubric order
    return [{"scenario": r["scenario"], "name": r["name"], "failed": r["failed"], "total": r["total"]}
            for r in ranked[:n]]


# Identical code -----------------------------------------------------------------------------------

def identical_groups(students: Sequence[StudentResult]) -> list[list[str]]:
    """Groups (two or more ids, sorted; groups sorted) of students with the same content hash."""
    by_hash: dict[str, list[str]] = defaultdict(list)
    for s in students:
        if s.submission_hash:
            by_hash[s.submission_hash].append(s.id)
    return sorted(sorted(ids) for ids in by_hash.values() if len(ids) > 1)


class _Bound(ast.NodeVisitor):
    """The names a Python module binds itself (assigned, parameters, defs, imports, loop and
    except targets) and the attributes it assigns (``self.kp = …``): the student's own names.
    Names it only reads (builtins like ``min``, attributes like ``params.m1``) keep their
    spelling, since they are what the code does: ``min(max(…))`` is not ``max(min(…))``."""

    def __init__(self) -> None:
        self.names: set[str] = set()
        self.attrs: set[str] = set()

    def visit_Name(self, node: ast.Name) -> None:
        if not isinstance(node.ctx, ast.Load):
            self.names.add(node.id)

    def visit_Attribute(self, node: ast.Attribute) -> None:
        if not isinstance(node.ctx, ast.Load):
            self.attrs.add(node.attr)
        self.generic_visit(node)

    def visit_arg(self, node: ast.arg) -> None:
        self.names.add(node.arg)
        self.generic_visit(node)

    def _def(self, node) -> None:
        self.names.add(node.name)
        self.generic_visit(node)

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _def

    def visit_alias(self, node: ast.alias) -> None:
        self.names.add(node.asname or node.name.split(".")[0])

    def visit_ExceptHandler(self, node: ast.ExceptHandler) -> None:
        if node.name:
            self.names.add(node.name)
        self.generic_visit(node)

    def visit_Global(self, node) -> None:
        self.names.update(node.names)

    visit_Nonlocal = visit_Global


class _Rename(ast.NodeTransformer):
    """Each bound name → ``n<k>``, each assigned attribute → ``a<k>``, k in order of first
    appearance in a fixed traversal, so two programs that differ only by a consistent renaming
    get the same tree. Docstrings are dropped."""

    def __init__(self, bound: _Bound) -> None:
        self.bound = bound
        self.names: dict[str, str] = {}
        self.attrs: dict[str, str] = {}

    def _n(self, name: str) -> str:
        if name not in self.bound.names:
            return name
        return self.names.setdefault(name, f"n{len(self.names)}")

    def _a(self, attr: str) -> str:
        if attr not in self.bound.attrs:
            return attr
        return self.attrs.setdefault(attr, f"a{len(self.attrs)}")

    def generic_visit(self, node: ast.AST) -> ast.AST:
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]  # a docstring says nothing about the code
        return super().generic_visit(node)

    def visit_Name(self, node: ast.Name) -> ast.AST:
        node.id = self._n(node.id)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        self.generic_visit(node)
        node.attr = self._a(node.attr)
        return node

    def visit_arg(self, node: ast.arg) -> ast.AST:
        node.arg = self._n(node.arg)
        node.type_comment = None
        return self.generic_visit(node)

    def _def(self, node):
        node.name = self._n(node.name)
        return self.generic_visit(node)

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _def

    def visit_alias(self, node: ast.alias) -> ast.AST:
        binding = node.asname or node.name.split(".")[0]
        new = self._n(binding)
        if node.asname:
            node.asname = new
        elif new != binding:  # ``import math``: keep the module, bind it under the placeholder
            node.asname = new
        return node

    def visit_keyword(self, node: ast.keyword) -> ast.AST:
        if node.arg is not None:
            node.arg = self._n(node.arg)  # a keyword naming the file's own parameter
        return self.generic_visit(node)

    def visit_ExceptHandler(self, node: ast.ExceptHandler) -> ast.AST:
        if node.name:
            node.name = self._n(node.name)
        return self.generic_visit(node)

    def visit_Global(self, node):
        node.names = [self._n(x) for x in node.names]
        return node

    visit_Nonlocal = visit_Global


def python_shape(source: str | bytes) -> str:
    """The normalised form of a Python module: ``ast.dump`` after :class:`_Rename` (names bound
    in the file → placeholders in order of appearance, docstrings dropped; comments and layout
    are gone with the parse). Raises SyntaxError (or ValueError) when it does not parse."""
    tree = ast.parse(source)
    bound = _Bound()
    bound.visit(tree)
    return ast.dump(_Rename(bound).visit(tree))


def mathscript_shape(source: str) -> str:
    """The normalised form of a MathScript program, from wblab's own parser
    (:func:`wblab.mathscript.parser.parse`; comments are gone there): the node's terminals
    (``Roll``, ``CommandL``, ``Gain1``…) and built-in calls keep their names, every other variable
    becomes ``v<k>`` in order of appearance, positions are dropped, numbers are their values
    (``1`` and ``1.0`` alike). Raises MathScriptError when it does not parse."""
    from wblab.mathscript import nodes as n
    from wblab.mathscript.interface import BY_NAME
    from wblab.mathscript.parser import parse

    stmts = parse(source)
    local: dict[str, str] = {}

    def var(name: str) -> str:
        if name in BY_NAME:
            return name
        return local.setdefault(name, f"v{len(local)}")

    assigned: set[str] = set()

    def collect(body) -> None:
        for s in body:
            if isinstance(s, n.Assign):
                assigned.add(s.target)
            elif isinstance(s, n.For):
                assigned.add(s.var)
                collect(s.body)
            elif isinstance(s, n.While):
                collect(s.body)
            elif isinstance(s, n.If):
                for _, b in s.branches:
                    collect(b)
                collect(s.orelse)

    collect(stmts)

    def form(node: Any) -> Any:
        if isinstance(node, tuple):
            return tuple(form(x) for x in node)
        if isinstance(node, n.Num):
            return ("Num", repr(float(node.value)))
        if isinstance(node, n.Name):
            return ("Name", var(node.name) if node.name in assigned else node.name)
        if isinstance(node, (n.Assign, n.For)):
            key = "target" if isinstance(node, n.Assign) else "var"
            rest = [form(getattr(node, f.name)) for f in dataclasses.fields(node)
                    if f.name not in ("line", "column", key)]
            return (type(node).__name__, var(getattr(node, key)), *rest)
        if dataclasses.is_dataclass(node):
            return (type(node).__name__, *[form(getattr(node, f.name)) for f in dataclasses.fields(node)
                                           if f.name not in ("line", "column")])
        return node

    return repr(form(stmts))


def _graded_file(sub) -> Path | None:
    """The file the rubric grades for ``sub`` (a folder and its ``entry``, or the one file)."""
    path = Path(sub.path)
    return path / sub.entry if sub.entry else path


def submission_shape(sub) -> tuple[str | None, str | None]:
    """(digest of the normalised program, None) for ``sub``'s graded file, or (None, why it
    is not compared). The file is read as discovery reads it: no link followed, bounded."""
    from wblab.grade.discovery.safe_io import Unreadable, read_regular

    if sub.problem:
        return None, "nothing graded"
    path = _graded_file(sub)
    suffix = path.suffix.lower()
    if suffix not in (".py", ".m"):
        return None, f"not code ({path.name})"
    try:
        data = read_regular(path, MAX_SOURCE)
    except Unreadable as exc:
        return None, f"{path.name} {exc}"
    from wblab.errors import WblabError

    try:
        if suffix == ".py":
            shape = "py:" + python_shape(data)
        else:
            shape = "m:" + mathscript_shape(data.decode("utf-8", "replace"))
    except (SyntaxError, ValueError, WblabError):  # WblabError: the MathScript parser's
        return None, f"{path.name} does not parse"
    except (RecursionError, MemoryError):
        return None, f"{path.name} is nested too deeply to compare"
    except Exception as exc:  # a student's file must never end the class's report
        return None, f"{path.name} could not be compared ({type(exc).__name__})"
    return hashlib.sha256(shape.encode("utf-8", "surrogatepass")).hexdigest(), None


def shape_groups(submissions: Iterable) -> tuple[list[list[str]], list[dict[str, str]]]:
    """(groups of two or more ids whose graded files have the same shape, the submissions not
    compared with why), both sorted."""
    by_shape: dict[str, list[str]] = defaultdict(list)
    skipped = []
    for sub in submissions:
        digest, why = submission_shape(sub)
        if digest is None:
            skipped.append({"id": sub.id, "reason": why})
        else:
            by_shape[digest].append(sub.id)
    groups = sorted(sorted(ids) for ids in by_shape.values() if len(ids) > 1)
    return groups, sorted(skipped, key=lambda d: d["id"])


# The whole --------------------------------------------------------------------------------------

def class_statistics(run: GradeRun, submissions: Iterable | None = None) -> dict[str, Any]:
    """Everything above for ``run``: the ``"statistics"`` object of the JSON reports (its JSON
    Schema is in docs/schemas/wblab-grade-1.schema.json). ``submissions`` (the list graded)
    enables the shape comparison; without it ``same_shape`` is empty and ``compared`` false.
    Only students of ``run`` are compared, so the order of either argument changes nothing."""
    students = sorted(run.students, key=lambda s: s.id)
    rates = check_rates(students)
    ids = {s.id for s in students}
    out: dict[str, Any] = {
        "scores": score_statistics(students),
        "checks": rates,
        "most_failed": most_failed(rates),
        "identical": identical_groups(students),
        "same_shape": [],
        "not_compared": [],
        "compared": submissions is not None,
    }
    if submissions is not None:
        subs = sorted((s for s in submissions if s.id in ids), key=lambda s: s.id)
        out["same_shape"], out["not_compared"] = shape_groups(subs)
    return out


def new_shape_groups(stats: dict[str, Any]) -> list[list[str]]:
    """The same-shape groups that are not just an identical group again (identical files are
    the same program too; a report lists them once)."""
    identical = [list(g) for g in stats["identical"]]
    return [g for g in stats["same_shape"] if list(g) not in identical]


def statistics_markdown(stats: dict[str, Any], *, rubric_name: str = "") -> str:
    """The class ``summary.md`` at the top of ``--report-dir``: the statistics as markdown,
    with every student-chosen string (ids, check names) escaped as the student's summary.md
    escapes it."""
    from wblab.grade.reports.sanitize import markdown_text as md, points_text

    sc = stats["scores"]
    lines = [f"# wblab grade: the class{': ' + md(rubric_name, 200) if rubric_name else ''}", "",
             "For staff: class statistics (never on a student's page).", "",
             "## Scores", "",
             f"- **Graded:** {sc['count']}" + (f" (left out, the grader failed on them: "
                                                 f"{', '.join(md(i, 200) for i in sc['excluded'])})"
                                                 if sc["excluded"] else "")]
    if sc["count"]:
        lines += [f"- **Mean:** {points_text(sc['mean'])} / {points_text(sc['max_score'])}",
                  f"- **Median:** {points_text(sc['median'])}",
                  f"- **Standard deviation (population):** {points_text(sc['stdev'])}",
                  f"- **Min / max:** {points_text(sc['min'])} / {points_text(sc['max'])}"]
    lines += ["", "## Checks", "", "| Scenario | Check | Passed | Failed | Not scored | Pass rate |",
              "|---|---|---|---|---|---|"]
    for r in stats["checks"]:
        rate = "—" if r["pass_rate"] is None else f"{100 * r['pass_rate']:.0f} %"
        lines.append(f"| {md(r['scenario'])} | {md(r['name'])} | {r['passed']} | {r['failed']} | "
                     f"{r['not_scored']} | {rate} |")
    lines += ["", NOT_SCORED_NOTE, "", "## Most failed", ""]
    lines += [f"- {md(r['scenario'])} / {md(r['name'])}: failed by {r['failed']} of {r['total']}"
              for r in stats["most_failed"]] or ["- none"]
    lines += ["", "## Identical submissions (same files, byte for byte)", ""]
    lines += [f"- {', '.join(md(i, 200) for i in g)}" for g in stats["identical"]] or ["- none"]
    lines += ["", "## Same program after renaming and reformatting (besides the identical ones)", ""]
    if not stats["compared"]:
        lines.append("- not compared (the submissions were not at hand)")
    else:
        lines += [f"- {', '.join(md(i, 200) for i in g)}" for g in new_shape_groups(stats)] or ["- none"]
        if stats["not_compared"]:
            lines += ["", "Not compared: " + "; ".join(f"{md(d['id'], 200)} ({md(d['reason'])})"
                                                        for d in stats["not_compared"])]
    return "\n".join(lines) + "\n"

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
* **Same shape**: students whose graded file is the same program after renaming and
  reformatting (:mod:`wblab.grade.reports.code_shape`); a file that does not parse (or cannot
  be read) is not compared, and is listed with why.
"""

from __future__ import annotations

import statistics
from collections import Counter, defaultdict
from typing import Any, Iterable, Sequence

from wblab.grade.reports.code_shape import shape_groups
from wblab.grade.results import GradeRun, StudentResult, check_status

MOST_FAILED = 5      # how many checks "most failed" lists
# What "not scored" means, under the checks' table of both class pages (html_report uses it).
NOT_SCORED_NOTE = ("Not scored: the check was not judged, because its scenario stopped before it "
                   "(a syntax error, a timeout, an exception) or a check it requires earned "
                   "nothing; counted apart from failures.")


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


def rate_text(rate: float | None) -> str:
    """A pass rate as both class pages write it: ``83 %``, or "—" when nobody had the check."""
    return "—" if rate is None else f"{100 * rate:.0f} %"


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


def safe_class_statistics(run: GradeRun, submissions: Iterable | None
                          ) -> tuple[dict[str, Any] | None, str | None]:
    """(:func:`class_statistics`, None), never raising: every grade is already saved, and a
    statistic must not lose the reports. When the code comparison (the part that reads the
    students' files) fails, the rest is computed without it ("not compared") and the second item
    says why; when even that fails, (None, why)."""
    try:
        return class_statistics(run, submissions), None
    except Exception as exc:  # a student's file, or a bug of ours: either way, warn and go on
        try:
            return class_statistics(run), (
                f"the students' code could not be compared ({type(exc).__name__}: {exc}); the "
                "other class statistics are written, 'not compared'")
        except Exception:
            return None, (f"the class statistics could not be computed ({type(exc).__name__}: "
                          f"{exc}); the grades and reports are written without them")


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
        rate = rate_text(r["pass_rate"])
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

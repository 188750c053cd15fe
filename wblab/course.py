"""The course material's own checks (``wblab check``): every rubric parses, every reference
solution scores full marks on its rubric, and every number a lab page quotes still holds.

Each lab folder has a ``lab.toml``::

    lab = 6
    rubric = "../../rubrics/lab6.toml"     # relative to this file
    solution = "controller.py"             # the instructor's solution, graded like a student's
    page = "../lab6.md"
    [[graded]]                             # more rubric/solution pairs (Lab 3: its dynamics.py too)
    rubric = "../../rubrics/lab3-dynamics.toml"
    solution = "dynamics.py"
    [numbers]                              # what the page quotes; recomputed by QUANTITIES
    F_e = 5.223                            # a bare number: within 0.05 % (4 significant digits)
    "slc.kp_theta" = { value = 10.88, tol = 0.005 }
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from wblab.errors import WblabError
from wblab.params import Params, read_toml

DEFAULT_REL_TOL = 5e-4

#: ``isolation`` for :func:`check_course` that grades the reference solutions in this process.
IN_PROCESS = "in-process"


@functools.lru_cache(maxsize=8)
def _design_entries(kind: str, p: Params) -> dict:
    """``design pd|slc|pid --json``'s entries at the defaults, computed once per parameter set
    (a lab.toml may quote several numbers of the same design)."""
    from wblab.design.presets import PD_DEFAULTS, slc_design
    from wblab.design.report import loop_entries, pid_entries, slc_entries

    slc = slc_design(p)
    if kind == "slc":
        return slc_entries(slc)
    if kind == "pd":
        from wblab.design.loops import pd_from_wn, wn_for_rise_time

        wn = wn_for_rise_time(PD_DEFAULTS["tr"], PD_DEFAULTS["zeta"])
        return loop_entries(pd_from_wn("pitch", p.b_theta, wn, PD_DEFAULTS["zeta"]))
    from wblab.design.pid import design_pid

    return pid_entries(design_pid(slc))


def quantity(name: str, p: Params) -> float:
    """The value of a named course quantity: a derived parameter (``F_e``, ``b_theta``, …) or a
    default design's entry (``slc.kp_theta``, ``pd.tr_theta``, ``pid.ki_psi``, …)."""
    derived = p.derived()
    if name in derived:
        return float(derived[name])
    if name in p.values():
        return float(p.values()[name])
    if name == "tr_unit_0707":  # the exact 10–90 % rise time of ω_n = 1, ζ = 0.707
        from wblab.metrics import second_order_predictions

        return second_order_predictions(1.0, 0.707)["rise_time"]
    kind, _, key = name.partition(".")
    if kind in ("pd", "slc", "pid") and key:
        v = _design_entries(kind, p).get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    raise WblabError(f"unknown quantity {name!r} (known: {', '.join(derived)}, the Appendix A "
                     "names, tr_unit_0707, and pd.*, slc.*, pid.* design entries)")


def _quotes(text: str, value: float) -> bool:
    """Whether the page states ``value`` as a number (as written in lab.toml, or with %g)."""
    import re

    forms = {repr(float(value)), f"{value:g}", str(value)}
    forms |= {f.rstrip("0").rstrip(".") for f in forms if "." in f}
    # trailing zeros allowed: a page writes 10.70 where TOML keeps 10.7
    return any(re.search(rf"(?<![\d.]){re.escape(f)}0*(?!\d)", text) for f in forms if f)


@dataclass
class CheckReport:
    """What ``wblab check`` found: passed lines and problems, each one readable line."""

    passed: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def check_rubrics(folder: Path, report: CheckReport) -> None:
    from wblab.grade.rubric import load_rubric

    files = sorted(folder.glob("*.toml"))
    if not files:
        report.problems.append(f"{folder}: no rubrics (*.toml) found")
    for f in files:
        try:
            r = load_rubric(f)
            ns, nc = len(r.scenarios), len(r.checks)
            report.passed.append(f"{f}: parses ({ns} scenario{'s' * (ns != 1)}, {nc} "
                                 f"check{'s' * (nc != 1)}, {r.max_score:g} points)")
        except WblabError as exc:
            report.problems.append(str(exc))


def check_lab(lab_file: Path, report: CheckReport, isolation: str = IN_PROCESS) -> None:
    try:
        meta = read_toml(lab_file, "lab file")
    except WblabError as exc:
        report.problems.append(str(exc))
        return
    unknown = sorted(set(meta) - {"lab", "rubric", "solution", "page", "numbers", "graded"})
    if unknown:
        report.problems.append(f"{lab_file}: unknown key '{unknown[0]}'")
        return
    base = lab_file.parent
    p = Params()
    page = meta.get("page")
    page_text = None
    if page:
        try:
            page_text = (base / page).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            page_text = None  # reported below as a missing page
    for name, spec in (meta.get("numbers") or {}).items():
        value, tol = (spec.get("value"), spec.get("tol")) if isinstance(spec, dict) else (spec, None)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            report.problems.append(f"{lab_file}: numbers.{name}: expected a number, got {value!r}")
            continue
        try:
            got = quantity(name, p)
        except WblabError as exc:
            report.problems.append(f"{lab_file}: numbers.{name}: {exc}")
            continue
        if page_text is not None and not _quotes(page_text, value):
            report.problems.append(f"{lab_file}: numbers.{name} = {value:g} is not quoted on {page} "
                                   "(the page changed? update lab.toml with it)")
            continue
        tol = tol if tol is not None else DEFAULT_REL_TOL * max(abs(value), 1e-12)
        line = f"{lab_file}: {name} = {value:g} (wblab computes {got:.6g})"
        (report.passed if math.isclose(got, value, abs_tol=tol) else report.problems).append(
            line if math.isclose(got, value, abs_tol=tol) else line + f", off by more than {tol:g}")
    graded = meta.get("graded", [])
    if not isinstance(graded, list) or not all(isinstance(g, dict) for g in graded):
        report.problems.append(f"{lab_file}: graded: expected [[graded]] tables (rubric, solution)")
        return
    for pair in solution_pairs(meta):
        _check_solution(lab_file, pair, report, isolation)
    if page and not (base / page).is_file():
        report.problems.append(f"{lab_file}: page {page} not found")


def solution_pairs(meta: dict) -> list[dict]:
    """The rubric/solution pairs a ``lab.toml`` (read as ``meta``) grades, as written (paths
    relative to it): its top-level pair, if it gives either key, then each ``[[graded]]``."""
    top = [{k: meta[k] for k in ("rubric", "solution") if k in meta}] if (
        "rubric" in meta or "solution" in meta) else []
    return top + list(meta.get("graded", []))


def _check_solution(lab_file: Path, pair: dict, report: CheckReport, isolation: str) -> None:
    """The reference solution ``pair["solution"]`` scores full marks on ``pair["rubric"]``:
    graded in this process when ``isolation`` is :data:`IN_PROCESS` (the course's own files are
    trusted), else in the sandbox exactly as a student's file is."""
    from wblab.grade.engine import grade_submission
    from wblab.grade.rubric import load_rubric
    from wblab.grade.submissions import discover

    extra = sorted(set(pair) - {"rubric", "solution"})
    if extra:
        report.problems.append(f"{lab_file}: graded: unknown key '{extra[0]}' (expected rubric, solution)")
        return
    if not ("rubric" in pair and "solution" in pair):
        report.problems.append(f"{lab_file}: give both 'rubric' and 'solution', or neither")
        return
    base = lab_file.parent
    try:
        rubric = load_rubric(Path(os.path.normpath(base / pair["rubric"])))
        (sub,) = discover([base / pair["solution"]], rubric.submission_kind)
    except (WblabError, ValueError) as exc:
        report.problems.append(f"{lab_file}: {exc}")
        return
    if isolation == IN_PROCESS:
        from wblab.grade.inprocess import grade_trusted

        result = grade_trusted(sub, rubric)
    else:
        result, _ = grade_submission(sub, rubric, isolation=isolation)
    line = (f"{lab_file}: reference solution scores {result.score:g}/{result.max_score:g} on "
            f"{rubric.path} ({pair['solution']})")
    if result.verdict == "ok" and result.score >= result.max_score - 1e-9:
        report.passed.append(line)
    else:
        failed = "; ".join(f"{c.name}: {c.message}" for c in result.checks if not c.passed)
        report.problems.append(f"{line} ({result.verdict}: {failed or result.message})")


def check_course(labs: Path | None, rubrics: Path | None, isolation: str = IN_PROCESS,
                 jobs: int | None = None) -> CheckReport:
    """Check the rubrics folder and every ``lab.toml`` under the labs folder. The reference
    solutions are graded in this process (``isolation=IN_PROCESS``, the default: they are the
    course's own code) or in the sandbox a student's file gets (``auto``, ``bubblewrap``,
    ``process``). Up to ``jobs`` labs (default: the number of cores) are checked at once; the
    report lists them in the same order whatever ``jobs`` is."""
    report = CheckReport()
    if rubrics is not None:
        if not rubrics.is_dir():
            raise WblabError(f"{rubrics}: no such folder of rubrics")
        check_rubrics(rubrics, report)
    if labs is not None:
        if not labs.is_dir():
            raise WblabError(f"{labs}: no such labs folder")
        files = sorted(labs.glob("*/lab.toml"))
        if not files:
            report.problems.append(f"{labs}: no */lab.toml found")
        for part in _lab_reports(files, isolation, jobs or os.cpu_count() or 1):
            report.passed += part.passed
            report.problems += part.problems
    return report


def _lab_report(lab_file: Path, isolation: str) -> CheckReport:
    part = CheckReport()
    check_lab(lab_file, part, isolation)
    return part


def _lab_reports(files: list[Path], isolation: str, jobs: int) -> list[CheckReport]:
    """Each lab's report, in the order of ``files``, checked by up to ``jobs`` forked workers.

    Forked, not spawned: the workers start with this process's imports (numpy, the grader), which
    a spawned worker would pay again, and ``wblab check`` holds no Python threads or children
    when it forks (OpenBLAS's idle pool, which Python 3.12 warns about, re-creates itself after a
    fork). Where fork is missing (Windows) or there is one lab, the labs are checked here."""
    import multiprocessing
    import warnings

    if jobs < 2 or len(files) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [_lab_report(f, isolation) for f in files]
    from concurrent.futures import ProcessPoolExecutor

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*use of fork\(\) may lead to deadlocks",
                                category=DeprecationWarning)
        with ProcessPoolExecutor(max_workers=min(jobs, len(files)),
                                 mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_lab_report, files, [isolation] * len(files)))

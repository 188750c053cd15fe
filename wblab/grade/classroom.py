"""Grading a whole class: submissions in parallel worker processes, each result written atomically
the moment it is known, a valid summary at every instant, and ``--resume`` after an interruption.

A worker crash is the grader's fault and is recorded as ``infrastructure`` (never as a student's
zero); a student's crash is already a verdict inside :func:`grade_submission`. Whatever goes wrong
while one student is graded or recorded (a bug in the grader, a report writer failing, a result
that cannot be serialized) becomes that student's ``infrastructure`` result with the reason, and
the class goes on. Every infrastructure result is graded once more at the end, alone (a machine
too busy for the wall-clock backstop is the usual cause); if it fails again it stays
``infrastructure`` with ``infrastructure_error: true``, and ``--resume`` regrades exactly those.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
from dataclasses import replace
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Callable

from wblab import __version__
from wblab.grade.results import GradeRun, StudentResult
from wblab.grade.rubric import Rubric
from wblab.grade.submissions import Submission


@dataclass(frozen=True)
class Job:
    """What a worker needs (picklable)."""

    submission: Submission
    rubric: Rubric
    isolation: str
    keep_trajectories: bool


def _work(job: Job):
    from wblab.grade.engine import grade_submission

    try:
        result, trajs = grade_submission(job.submission, job.rubric, isolation=job.isolation)
    except Exception as exc:  # the grader's own bug: this student's verdict, not the class's end
        return _infrastructure(job.submission, job.rubric, exc).to_dict(), {}
    return result.to_dict(), (trajs if job.keep_trajectories else {})


def _infrastructure(sub: Submission, rubric: Rubric, exc: BaseException, where: str = "") -> StudentResult:
    return StudentResult(
        sub.id, 0.0, rubric.max_score, "infrastructure",
        f"grader error{where} ({type(exc).__name__}: {exc}); not the student's fault — rerun with --resume",
        [], kind=sub.kind, submission_hash=sub.hash, infrastructure_error=True)


def _provisional(result: StudentResult, exc: BaseException, where: str) -> StudentResult:
    """A graded result whose recording failed: kept as measured, but marked the grader's fault."""
    from dataclasses import replace

    return replace(result, verdict="infrastructure", infrastructure_error=True,
                   message=f"grader error {where} ({type(exc).__name__}: {exc}); not the student's "
                           f"fault, the score is provisional — rerun with --resume. {result.message}")


class ResultStore:
    """``DIR/students/<id>.json`` per student plus ``DIR/summary.json``, all written atomically."""

    def __init__(self, root: Path, rubric: Rubric) -> None:
        from wblab.errors import WblabError
        from wblab.grade.reports.atomic import make_private_dirs

        self.root = Path(root)
        self.rubric = rubric
        try:
            make_private_dirs(self.root / "students", tighten=(self.root, self.root / "students"))
        except OSError as exc:
            raise WblabError(f"--results-dir {self.root}: cannot create it ({exc.strerror})") from None
        self._earlier = self._earlier_students()

    def _earlier_students(self) -> dict[str, dict]:
        """Students of an earlier run on this rubric, kept in the summary when a later run grades
        only some of the class (regrading one student must not drop the others)."""
        try:
            old = json.loads((self.root / "summary.json").read_text())
            if old["rubric"]["hash"] != self.rubric.hash:
                return {}
            return {s["id"]: s for s in old["students"]}
        except (OSError, ValueError, KeyError, TypeError):
            return {}

    def path(self, sid: str) -> Path:
        from wblab.grade.reports.sanitize import safe_filename

        return self.root / "students" / f"{safe_filename(sid)}.json"

    def save(self, result: StudentResult) -> None:
        from wblab.grade.reports.atomic import atomic_write_text

        from wblab.grade.results import RESULT_SCHEMA

        record = {"schema": RESULT_SCHEMA, "wblab_version": __version__,
                  "rubric_hash": self.rubric.hash, "result": result.to_dict()}
        atomic_write_text(self.path(result.id), json.dumps(record, indent=2, allow_nan=False))

    def previous(self, sub: Submission) -> StudentResult | None:
        """The stored result if submission, rubric and wblab version are unchanged."""
        try:
            record = json.loads(self.path(sub.id).read_text())
            result = StudentResult.from_dict(record["result"])
        except (OSError, ValueError, KeyError, TypeError):
            return None
        if (record.get("wblab_version") == __version__ and record.get("rubric_hash") == self.rubric.hash
                and result.submission_hash == sub.hash and not result.infrastructure_error
                and result.id == sub.id):
            return result
        return None

    def write_summary(self, run: GradeRun) -> None:
        from wblab.grade.reports.atomic import atomic_write_text

        doc = run.to_dict()
        now = {s["id"] for s in doc["students"]}
        kept = [s for sid, s in self._earlier.items() if sid not in now]
        doc["students"] = sorted(doc["students"] + kept, key=lambda s: s["id"])
        atomic_write_text(self.root / "summary.json", json.dumps(doc, indent=2, allow_nan=False))


def new_run(rubric: Rubric) -> GradeRun:
    return GradeRun(rubric.name, rubric.path, rubric.hash, rubric.lab, __version__)


@contextlib.contextmanager
def _uninterrupted():
    """SIGINT and SIGTERM held back (delivered on leaving) for a few lines that must not be torn."""
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def grade_class(
    submissions: list[Submission],
    rubric: Rubric,
    *,
    jobs: int | None = None,
    results_dir: Path | None = None,
    resume: bool = False,
    isolation: str = "auto",
    keep_trajectories: bool = False,
    on_result: Callable[[StudentResult, int, int], None] | None = None,
    report: Callable[[StudentResult, dict], None] | None = None,
) -> tuple[GradeRun, dict[str, dict]]:
    """Grade every submission; returns the run (students sorted by id) and, if asked, the
    trajectories per student. Scores do not depend on ``jobs`` or on completion order.

    ``report(result, trajectories)`` is called as each student is known (e.g. their pictures);
    if it raises, that student's result becomes ``infrastructure`` (provisional) and the class
    goes on. With ``report``, trajectories are not also kept in memory for the return value.
    """
    store = ResultStore(results_dir, rubric) if results_dir is not None else None
    run = new_run(rubric)
    done: dict[str, StudentResult] = {}
    trajectories: dict[str, dict] = {}
    todo = []
    for sub in submissions:
        prev = store.previous(sub) if (store and resume and not keep_trajectories) else None
        if prev is not None:
            done[sub.id] = prev
        else:
            todo.append(sub)
    total = len(submissions)

    def record(result: StudentResult, trajs: dict | None = None) -> None:
        # Ctrl-C waits until this student is saved and in the summary: an interrupt between the
        # two would leave a finished student's file that the summary does not list.
        with _uninterrupted():
            _record(result, trajs)

    def _record(result: StudentResult, trajs: dict | None = None) -> None:
        if report is not None:
            try:
                report(result, trajs or {})
            except Exception as exc:
                result = _provisional(result, exc, "while writing this student's report")
        if store:
            try:
                store.save(result)
            except Exception as exc:  # e.g. a value JSON cannot hold
                result = _provisional(result, exc, "while saving this student's result")
                result = replace(result, checks=[])
                try:
                    store.save(result)
                except Exception:
                    pass  # still in the summary below, and the run exits 1
        done[result.id] = result
        if store:
            run.students = sorted(done.values(), key=lambda r: r.id)
            run.complete = len(done) == total
            store.write_summary(run)
        if on_result:
            on_result(result, len(done), total)

    for r in list(done.values()):
        if on_result:
            on_result(r, len(done), total)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    want_trajs = keep_trajectories or report is not None

    flown_badly: set[str] = set()  # the grader failed while flying them (not while recording)

    def grade(batch: list[Submission], workers: int, again: bool = False) -> None:
        # spawn, not fork: the parent holds threads (progress bar) and open pipes of other children.
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(_work, Job(s, rubric, isolation, want_trajs)): s for s in batch}
            try:
                pending = set(futures)
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        sub = futures[fut]
                        trajs = {}
                        try:
                            data, trajs = fut.result()
                            result = StudentResult.from_dict(data)
                        except Exception as exc:  # a worker died or the engine has a bug
                            result = _infrastructure(sub, rubric, exc)
                        if result.infrastructure_error:
                            flown_badly.add(sub.id)
                        else:
                            flown_badly.discard(sub.id)
                        if again and result.infrastructure_error:
                            result = replace(result, message=result.message + " (graded twice, the "
                                             "second time alone: the same)")
                        if trajs and keep_trajectories:
                            trajectories[sub.id] = trajs
                        record(result, trajs)
            except BaseException:
                for f in futures:
                    f.cancel()
                run.students = sorted(done.values(), key=lambda r: r.id)
                run.complete = False
                if store:
                    store.write_summary(run)
                raise

    if todo:
        grade(todo, jobs)
        # The grader's own failures get one more try, one at a time, once the others are done: a
        # machine that was too busy (the wall-clock backstop) is then as quiet as it will be.
        # (A result that flew well but could not be recorded is not flown again: its report
        # writer or disk is at fault, and --resume retries it.)
        again = [s for s in todo if s.id in flown_badly]
        if again:
            grade(again, 1, again=True)
    run.students = sorted(done.values(), key=lambda r: r.id)
    run.complete = True
    if store:
        store.write_summary(run)
    return run, trajectories

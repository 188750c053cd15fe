"""A student's verdict and message from what happened, the same for every kind of rubric: a
submission refused before anything ran, and the scenarios that ended early."""

from __future__ import annotations

from wblab.grade.checks import unscored
from wblab.grade.results import StudentResult


def refusal(sub, rubric) -> StudentResult | None:
    """The result of a submission nothing can be run for (none found, two candidates, too large,
    unreadable, or the wrong kind for the rubric), or None if it can be graded."""
    if sub.problem:
        verdict = "infrastructure" if sub.infrastructure else (sub.verdict or "no_submission")
        return StudentResult(sub.id, 0.0, rubric.max_score, verdict, sub.problem,
                             [unscored(c, sub.problem) for c in rubric.checks], kind=sub.kind or "",
                             submission_hash=sub.hash, infrastructure_error=sub.infrastructure)
    wanted = accepted_kind(rubric)
    if wanted is not None and sub.kind != wanted:
        msg = f"this rubric grades {rubric.kind} {_WHAT.get(rubric.kind, 'controllers')}; the submission is {sub.kind}"
        return StudentResult(sub.id, 0.0, rubric.max_score, "no_submission", msg,
                             [unscored(c, msg) for c in rubric.checks], kind=sub.kind,
                             submission_hash=sub.hash)
    return None


_WHAT = {"kinematics": "files (kinematics.py)", "dynamics": "files (dynamics.py)",
         "answers": "files (answers.toml)"}


def accepted_kind(rubric) -> str | None:
    """The submission kind a rubric grades (``python``, ``mathscript``, ``answers``), or None for
    any controller."""
    if rubric.kind in ("kinematics", "dynamics"):
        return "python"
    return None if rubric.kind == "any" else rubric.kind


def failure_verdict(failed: list[tuple[str, str, str | None]], ok_message: str) -> tuple[str, str]:
    """(verdict, message) from the (label, why it ended, verdict kind) of every scenario that ended
    early, in rubric order; ("ok", ``ok_message``) when none did."""
    if not failed:
        return "ok", ok_message
    # The grader's own failure outranks the student's: such a grade cannot stand as it is.
    infra = [f for f in failed if f[2] == "infrastructure"]
    verdict = (infra or failed)[0][2] or "exception"
    # A failure of the whole submission ends every scenario still running with the same words:
    # said once, after the scenarios it ended.
    by_reason: dict[str, list[str]] = {}
    for label, why, _ in failed:
        by_reason.setdefault(why, []).append(label)
    return verdict, "; ".join(f"{', '.join(names)}: {why}" for why, names in by_reason.items())


def record_usage(info: dict, session) -> None:
    """Add what a sandbox session consumed and printed to ``info`` (several sessions add up)."""
    info["stdout"] = info.get("stdout", "") + session.stdout
    info["stderr"] = info.get("stderr", "") + session.stderr
    info["cpu_seconds"] = info.get("cpu_seconds", 0.0) + session.cpu_used
    info["machine_busy"] = info.get("machine_busy", False) or session.machine_busy


def student_result(sub, rubric, checks, verdict: str, message: str, info: dict,
                   t0: float) -> StudentResult:
    """The record of a graded submission, whatever the rubric's kind: the score is the checks'
    sum, and what the sandbox consumed and printed comes from ``info`` (:func:`record_usage`)."""
    import time

    return StudentResult(
        id=sub.id, score=round(sum(c.score for c in checks), 6), max_score=rubric.max_score,
        verdict=verdict, message=message, checks=checks, kind=sub.kind,
        isolation=info.get("isolation", ""), execution_time=round(time.monotonic() - t0, 3),
        stdout=info.get("stdout", ""), stderr=info.get("stderr", ""), submission_hash=sub.hash,
        infrastructure_error=verdict == "infrastructure",
        cpu_seconds=round(info.get("cpu_seconds", 0.0), 3), machine_busy=bool(info.get("machine_busy")))

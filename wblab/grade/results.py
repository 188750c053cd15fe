"""What grading produces: one result per check, per student, and per run — the trusted side's
records, from which every report format (JSON, Gradescope, CSV, JUnit, markdown) is written."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

#: The ``schema`` tag of a whole run (``--format json`` and ``summary.json``); the JSON Schema is
#: docs/schemas/wblab-grade-1.schema.json.
GRADE_SCHEMA = "wblab-grade/1"
#: The ``schema`` tag of a per-student record (``students/<id>.json``):
#: docs/schemas/wblab-result-1.schema.json.
RESULT_SCHEMA = "wblab-result/1"

VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")

# How a check's message begins when it could not be scored (its scenario stopped early, or a
# prerequisite earned nothing): reports that tell "skipped" from "failed" (JUnit) read it.
NOT_SCORED = "not scored"


def is_not_scored(check: "CheckResult") -> bool:
    """Whether ``check`` was skipped rather than judged (its scenario stopped early, or a
    prerequisite earned nothing): every report says "not scored" for it, never failed."""
    return not check.passed and str(check.message).startswith(NOT_SCORED)


def check_status(check: "CheckResult") -> str:
    """"passed", "failed" or "not_scored" (:func:`is_not_scored`): the one three-way rule every
    report spells in its own words (the class statistics count by these keys)."""
    if check.passed:
        return "passed"
    return "not_scored" if is_not_scored(check) else "failed"

# Verdict kinds: "ok" when the code ran to the end of every scenario; else the kind of failure.
STUDENT_VERDICTS = ("ok", "syntax_error", "import_error", "exception", "timeout", "memory",
                    "bad_output", "killed", "diverged", "no_submission", "infrastructure")


@dataclass(frozen=True)
class CheckResult:
    """One rubric check on one scenario: what was measured against what bound, and the points."""

    name: str
    scenario: str
    score: float
    max_score: float
    passed: bool
    measured: float | None
    bound: float | None
    message: str  # e.g. "rise time 0.71 s ≤ 1.00 s"
    visibility: str = "visible"
    metric: str = ""  # rise_time, overshoot, damping, settling_time, steady_state_error, …
    signal: str = ""  # "theta", "psi", "phi", "pwm", "force" — what the metric was measured on
    edge_time: float | None = None  # the reference edge a step metric was measured on (s)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class StudentResult:
    """Everything graded for one student (one submission)."""

    id: str
    score: float
    max_score: float
    verdict: str
    message: str
    checks: list[CheckResult] = field(default_factory=list)
    kind: str = "python"  # "python" | "mathscript"
    isolation: str = ""  # "bubblewrap" | "process" | preflight.NO_SANDBOX (not root) | "" (nothing ran)
    execution_time: float = 0.0
    stdout: str = ""
    stderr: str = ""
    submission_hash: str = ""
    infrastructure_error: bool = False  # the grader's fault, not the student's
    meta: dict[str, str] = field(default_factory=dict)  # from an LMS download: name, user id, …
    cpu_seconds: float = 0.0  # CPU time the submission consumed (kernel-counted; budgets use it)
    machine_busy: bool = False  # the wall-clock backstop fired with the budgets unspent

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["checks"] = [c.to_dict() for c in self.checks]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "StudentResult":
        d = dict(d)
        d["checks"] = [CheckResult(**c) for c in d.get("checks", [])]
        return cls(**d)


@dataclass
class GradeRun:
    """A whole class on one rubric."""

    rubric_name: str
    rubric_path: str
    rubric_hash: str
    lab: int | None
    wblab_version: str
    students: list[StudentResult] = field(default_factory=list)
    complete: bool = True  # False when interrupted: the students listed are all finished
    not_graded: list[dict[str, str]] = field(default_factory=list)  # class entries that are no submission
    timestamp: str = ""  # when grading started, UTC, ISO 8601 without zone (JUnit's timestamp)
    hostname: str = ""   # where it ran (JUnit's hostname)
    # Class statistics (wblab.grade.reports.class_stats), for staff files only: set by the
    # command after the run; None keeps the key out (a summary written while grading).
    statistics: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": GRADE_SCHEMA,
            "wblab_version": self.wblab_version,
            "rubric": {"name": self.rubric_name, "path": self.rubric_path,
                       "hash": self.rubric_hash, "lab": self.lab},
            "complete": self.complete,
            "students": [s.to_dict() for s in self.students],
            "not_graded": [dict(n) for n in self.not_graded],
            "timestamp": self.timestamp,
            "hostname": self.hostname,
        } | ({"statistics": self.statistics} if self.statistics is not None else {})

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)

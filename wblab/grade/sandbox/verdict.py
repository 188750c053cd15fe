"""What the sandbox says about a submission: a :class:`Verdict` (kind + a message the student can
act on) and :class:`SubmissionFailed`, raised when the whole submission stops."""

from __future__ import annotations

import re
from dataclasses import dataclass

KINDS = ("ok", "syntax_error", "import_error", "exception", "timeout", "memory", "bad_output",
         "killed", "output_limit", "infrastructure")

_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")
MAX_MESSAGE_CHARS = 300


@dataclass(frozen=True)
class Verdict:
    """One outcome. ``kind`` is one of :data:`KINDS`; ``message`` is one or two lines for the
    student (never a grader path or secret); ``scenario`` is the scenario index when the verdict
    concerns one scenario only."""

    kind: str
    message: str
    scenario: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown verdict kind {self.kind!r}")


class SubmissionFailed(Exception):
    """The whole submission stopped; ``verdict`` says why. ``detail`` is for the grader's own log
    (e.g. the sandbox's stderr when the infrastructure failed) and must not be shown to students."""

    def __init__(self, verdict: Verdict, detail: str = "") -> None:
        super().__init__(f"{verdict.kind}: {verdict.message}")
        self.verdict = verdict
        self.detail = detail


def clean(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """Text that came from the child, safe to put in a report: control characters and bidi
    overrides (which could disguise a report line) become spaces, and it is clipped."""
    text = _CONTROL.sub(" ", text.replace("\n", " | ")).strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."

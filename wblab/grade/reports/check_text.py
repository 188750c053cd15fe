"""How a check's result reads in words, the same on every page a person reads: its status
("passed", "FAILED", "not scored"), its measured value and bound with their units, how the one
stood against the other, and why a failed check still earned points. The pictures
(:mod:`~wblab.grade.reports.report_plots`), summary.md and index.html all write it from here.
"""

from __future__ import annotations

from wblab.grade.reports.sanitize import finite_or_none
from wblab.grade.results import CheckResult, check_status

_STATUS_LABEL = {"passed": "passed", "failed": "FAILED", "not_scored": "not scored"}


def status_label(c: CheckResult) -> str:
    """"passed", "FAILED" or "not scored": :func:`wblab.grade.results.check_status` as the
    pictures and summary.md write it (the keys of ``report_plots.STATUS_COLOR``)."""
    return _STATUS_LABEL[check_status(c)]


def result_text(c: CheckResult) -> str:
    """The result written at a check's point: :func:`status_label`, and for a check that failed
    with points, how many and why: its own bound held and ``requires`` scaled its credit (the
    grader records it as not passed, so "23.9° ≤ 40°: FAILED" alone reads as a contradiction),
    or it missed and earned partial credit."""
    status = status_label(c)
    score, top = finite_or_none(c.score), finite_or_none(c.max_score)
    if status != "FAILED" or not score or score <= 0 or top is None:
        return status
    comparison, ok = _bound_held(c)
    # A pass/fail metric (PWM limits, finite) has no partial credit of its own: its points can
    # only have been scaled.
    held = comparison is None or bool(ok)
    why = ("its own bound held; scaled by the credit of a check it requires" if held
           else "partial credit")
    return f"FAILED, {short_number(score)} of {short_number(top)} points ({why})"


def short_number(v: float) -> str:
    """``v`` to 3 significant digits; −0.0 (0 divided by a downward step) as "0", not "-0"."""
    return f"{v + 0.0:.3g}"


def metric_unit(metric: str) -> str:
    """The unit a metric is measured and bounded in (``s``, ``%``, ``°``, ``N``, ``PWM``, or ""
    for a pure number such as ζ), from the grader's metric table."""
    from wblab.grade.rubric import METRICS

    return METRICS[metric][1] if metric in METRICS else ""


def with_unit(v: float, unit: str, digits: int = 3) -> str:
    """``v`` to ``digits`` significant digits with its unit (``0.71 s``, ``12.5 %``, ``3°``)."""
    return f"{v:.{digits}g}" + (unit if unit == "°" else f" {unit}" if unit else "")


def _bound_held(c: CheckResult) -> tuple[str | None, bool | None]:
    """(the metric's comparison, "max" or "min" or None for pass/fail, and whether the measured
    value met the bound by the grader's own :func:`~wblab.grade.checks.linear_credit`, None when
    either number is missing)."""
    from wblab.grade.rubric import METRICS

    comparison = METRICS.get(c.metric, (None,))[0]
    bound, measured = finite_or_none(c.bound), finite_or_none(c.measured)
    if comparison is None or bound is None or measured is None:
        return comparison, None
    from wblab.grade.checks import linear_credit

    return comparison, linear_credit(comparison, bound, None, measured)[0]


def comparison_text(c: CheckResult) -> str:
    """" ≤ 1 s", " > 4 s", " < 0.6": how the measured value stood against the bound."""
    comparison, ok = _bound_held(c)
    if ok is None:
        return ""
    from wblab.grade.checks import COMPARISON_SIGNS

    return f" {COMPARISON_SIGNS[(comparison, bool(ok))]} {with_unit(finite_or_none(c.bound), metric_unit(c.metric))}"


def _relative(metric: str) -> str:
    """" (relative error)" for the metrics of labs 1–4, which measure the largest relative error
    of what the student's function or answer gave (" (relative drift)" for energy), else "": a
    bare "2" beside a wrong F_e reads as the student's F_e."""
    from wblab.grade.models.schema import MODEL_METRICS

    if metric not in MODEL_METRICS:
        return ""
    return " (relative drift)" if metric == "energy" else " (relative error)"


def measured_cell(c: CheckResult) -> str:
    """The Measured cell: the value with its unit, or "—" when nothing was measured."""
    v = finite_or_none(c.measured)
    return "—" if v is None else with_unit(v, metric_unit(c.metric), 4) + _relative(c.metric)


def bound_cell(c: CheckResult) -> str:
    """The Bound cell: the comparison and the bound with its unit (``≤ 1 s``, ``≥ 0.6``)."""
    from wblab.grade.rubric import METRICS

    if c.metric == "pwm_limits":
        from wblab.grade.checks import PWM_RANGE

        return f"within {PWM_RANGE} PWM"
    v = finite_or_none(c.bound)
    if v is None:
        return "—"
    op = {"max": "≤ ", "min": "≥ "}.get(METRICS.get(c.metric, ("max",))[0] or "", "")
    return op + with_unit(v, metric_unit(c.metric), 4) + _relative(c.metric)

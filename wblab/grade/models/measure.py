"""Scoring a labs 1–4 check on what the student's function returned: the largest relative error
against the reference over every sampled call, and where it was, in the student's units.

Every error here is relative to a scale fixed by the reference (never by the student's answer,
which could shrink its own error by being huge): the largest norm of the points rotated, the
distance of each key point from the pivot, the largest rate or acceleration over the samples, at
least 1 rad/s or 1 rad/s² (so a model whose true acceleration is zero everywhere, as Lab 2's θ̈,
is still measured in sensible units).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wblab.grade.checks import credit
from wblab.grade.models import reference as ref
from wblab.grade.models.schema import INPUTS, MODEL_METRICS, ModelCheck, SampleSet
from wblab.grade.results import CheckResult
from wblab.params import Params

_EQUATION = {"roll": (3,), "pitch": (4,), "yaw": (5,), "accelerations": (3, 4, 5)}
_SYMBOL = {"phi": "φ", "theta": "θ", "psi": "ψ", "phi_dot": "φ̇", "theta_dot": "θ̇", "psi_dot": "ψ̇",
           "force": "F", "torque": "τ", "u_l": "u_l", "u_r": "u_r"}


@dataclass(frozen=True)
class Measured:
    """A check's value: the largest relative error, the row it occurred at (None if no single
    row), and a reason when there is no value (a flight that diverged)."""

    value: float | None
    row: int | None = None
    why: str = ""


def reference_values(kind: str, model: str | None, p: Params, scen: SampleSet, convention: str) -> np.ndarray:
    """What the reference returns for every row of ``scen`` under ``convention``, flattened per
    row exactly as the sandbox carries the student's answers."""
    rows = scen.rows
    if convention == "rotate":
        return np.array([ref.rotate(scen.points, *r[:3]).ravel() for r in rows])
    if convention == "key_points":
        return np.array([np.concatenate([v for v in ref.key_points(*r[:3], p).values()]) for r in rows])
    if model == "simplified":
        return np.array([ref.f_simplified(r[:6], r[6], r[7], p) for r in rows])
    return np.array([ref.f_full(r[:6], r[6:8], p) for r in rows])


def call_rows(scen: SampleSet, convention: str) -> np.ndarray:
    """The rows sent for ``convention``: the sampled inputs, and for rotate() the points after
    the angles (row-major 3×P)."""
    if convention == "rotate":
        flat = np.broadcast_to(scen.points.ravel(), (len(scen.rows), scen.points.size))
        return np.hstack([scen.rows[:, :3], flat])
    return scen.rows


def _worst(err: np.ndarray) -> tuple[float, int]:
    i = int(np.argmax(err))
    return float(err[i]), i


def sampled_error(check: ModelCheck, scen: SampleSet, student: np.ndarray, reference: np.ndarray) -> Measured:
    """The largest relative error of the check's output over the scenario's rows."""
    n = len(scen.rows)
    if check.metric == "rotation":
        s, r = student.reshape(n, 3, -1), reference.reshape(n, 3, -1)
        scale = float(np.max(np.linalg.norm(scen.points, axis=0)))
        return Measured(*_worst(np.max(np.abs(s - r), axis=(1, 2)) / scale))
    if check.metric == "key_points":
        s, r = student.reshape(n, len(ref.KEY_POINTS), 3), reference.reshape(n, len(ref.KEY_POINTS), 3)
        pick = [ref.KEY_POINTS.index(check.point)] if check.point else list(range(len(ref.KEY_POINTS)))
        scale = float(np.max(np.linalg.norm(r[:, pick, :], axis=2)))
        return Measured(*_worst(np.max(np.abs(s[:, pick, :] - r[:, pick, :]), axis=(1, 2)) / scale))
    if check.metric == "rates":
        rates = scen.rows[:, 3:6]
        scale = max(float(np.max(np.abs(rates))), 1.0)
        return Measured(*_worst(np.max(np.abs(student[:, 0:3] - rates), axis=1) / scale))
    cols = list(_EQUATION[check.metric])
    scale = max(float(np.max(np.abs(reference[:, cols]))), 1.0)
    return Measured(*_worst(np.max(np.abs(student[:, cols] - reference[:, cols]), axis=1) / scale))


def where(scen: SampleSet, row: int, kind: str, model: str | None, states_only: bool = False) -> str:
    """The inputs of one row in the rubric's units: "(φ, θ, ψ) = (50°, −60°, 12°), …" (only the
    state with ``states_only``: an energy flight's inputs are zero)."""
    units = {c: (u, f) for c, u, f, _ in INPUTS[model if kind == "dynamics" else kind]}
    groups = [("phi", "theta", "psi"), ("phi_dot", "theta_dot", "psi_dot")]
    if not states_only:
        groups += [("force", "torque"), ("u_l", "u_r")]
    parts = []
    for g in groups:
        cols = [c for c in g if c in scen.columns]
        if not cols:
            continue
        shared = len({units[c][0] for c in cols}) == 1
        vals = []
        for c in cols:
            unit, factor = units[c]
            v = scen.rows[row, scen.columns.index(c)] / factor
            vals.append(f"{v:.4g}" + ("°" if unit == "°" else "" if shared else f" {unit}"))
        unit = units[cols[0]][0]
        tail = f" {unit}" if shared and unit != "°" else ""
        parts.append(f"({', '.join(_SYMBOL[c] for c in cols)}) = ({', '.join(vals)}){tail}")
    return ", ".join(parts)


def score(check: ModelCheck, measured: Measured, *, at: str = "", calls: int = 0,
          diagnoses: list[str] = ()) -> CheckResult:
    """The check's result: its points by the rubric's bound (and partial credit), and a message
    that says what was compared, how far off it was, where, and what the mistake looks like."""
    phrase = MODEL_METRICS[check.metric][1]
    if check.metric == "key_points" and check.point:
        phrase = f"key point {check.point}"
    base = dict(name=check.name, scenario=check.scenario, max_score=check.points, bound=check.bound,
                visibility=check.visibility, metric=check.metric, signal=check.signal)
    what = "relative drift" if check.metric == "energy" else "largest relative error"
    if measured.value is None or not math.isfinite(measured.value):
        return CheckResult(score=0.0, passed=False, measured=None,
                           message=f"{phrase} not measured: {measured.why or 'it came out non-finite'}", **base)
    passed, frac = credit(check, measured.value)
    op = "≤" if passed else ">"
    msg = f"{phrase}: {what} {measured.value:.3g} {op} {check.bound:g}"
    if passed:
        msg += f" over {calls} calls" if calls else ""
    else:
        if at:
            msg += f" at {at}"
        if frac > 0:
            msg += f"; partial credit {100 * frac:.0f} %"
        if diagnoses:
            msg += "; " + "; ".join(diagnoses)
    return CheckResult(score=round(check.points * frac, 6), passed=passed, measured=measured.value,
                       message=msg, **base)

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

from wblab.grade.checks import credit, result_fields
from wblab.grade.models import reference as ref
from wblab.grade.models.schema import INPUTS, MODEL_METRICS, ModelCheck, SampleSet
from wblab.grade.results import CheckResult
from wblab.params import PWM_MAX, Params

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


def sampled_error(check: ModelCheck, scen: SampleSet, student: np.ndarray, reference: np.ndarray,
                  rows: np.ndarray | None = None) -> Measured:
    """The largest relative error of the check's output over the scenario's rows; ``rows`` is
    :func:`row_errors` of the batch, for the equations' checks (computed once per batch)."""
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
    if check.metric == "clipping":
        raise AssertionError("clipping is measured by clipping_error, on two batches")
    return Measured(*_worst(np.max(rows[:, _ROWS[check.metric]], axis=1)))


_ROWS = {"roll": [0], "pitch": [1], "yaw": [2], "accelerations": [0, 1, 2]}
ROW_METRICS = frozenset(_ROWS)


def row_errors(model: str, p: Params, scen: SampleSet, student: np.ndarray,
               reference: np.ndarray) -> np.ndarray:
    """Each equation's own error at each sample (N, 3): δb = M(q)·(q̈_student − q̈_reference), the
    error in the row of M q̈ = Q − c − ∂P/∂q (eq. 3.3; eqs. 2.7–2.8 for Lab 2) where the mistake
    is, relative to the size of that row's terms (Σ |term|, at least its inertia × 1 rad/s²).
    Scored on q̈ instead, one wrong term of the pitch row would fail the yaw check too, through
    M's coupling. Lab 2 has no pitch row (θ̈ = 0): its θ̈ is compared as it is, in rad/s²."""
    from wblab.grade.models import terms
    from wblab.grade.models.diagnose_dynamics import Dynamics, motor_forces

    states, inputs = scen.rows[:, :6], scen.rows[:, 6:8]
    f_l, f_r = motor_forces(Dynamics(model), model, p, inputs)  # as the reference applies them
    v = terms.Vars.of(states, f_l, f_r, p)
    m = terms.mass(model, states, v, p)
    delta = np.abs(np.einsum("nij,nj->ni", m, student[:, 3:6] - reference[:, 3:6]))
    out = np.empty_like(delta)
    for i, row in enumerate(terms.ROWS):
        if row not in terms.TERMS[model]:  # Lab 2's pitch: θ̈ itself
            out[:, i] = delta[:, i] / max(float(np.max(np.abs(reference[:, 3 + i]))), 1.0)
            continue
        size = max(float(np.max(terms.row_size(model, row, v, p))), float(np.max(m[:, i, i])))
        out[:, i] = delta[:, i] / size
    return out


def clipped_rows(scen: SampleSet) -> np.ndarray:
    """The scenario's rows with both PWM commands limited to [0, PWM_MAX] (Lab 3 item 4)."""
    rows = scen.rows.copy()
    rows[:, 6:8] = np.clip(rows[:, 6:8], 0.0, PWM_MAX)
    return rows


def clipping_error(student: np.ndarray, student_clipped: np.ndarray, reference: np.ndarray) -> Measured:
    """Whether the student's f limits the PWM itself: f(x, u) against their own f(x, clip(u)),
    so that only what clipping changes is measured, whatever else is wrong with their model;
    relative to the reference's largest acceleration (at least 1 rad/s²)."""
    scale = max(float(np.max(np.abs(reference[:, 3:6]))), 1.0)
    return Measured(*_worst(np.max(np.abs(student[:, 3:6] - student_clipped[:, 3:6]), axis=1) / scale))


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
    base = result_fields(check)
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
        if check.metric == "clipping":  # what the metric compares is itself the diagnosis
            msg += ("; your f(x, u) is not your f(x, clip(u)): it does not limit u_l and u_r to "
                    "[0, 100] itself (Lab 3 item 4)")
        if diagnoses:
            msg += "; " + "; ".join(diagnoses)
    return CheckResult(score=round(check.points * frac, 6), passed=passed, measured=measured.value,
                       message=msg, **base)

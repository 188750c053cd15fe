"""The second mechanism of a dynamics diagnosis: which single term of a row explains the row's
error, fitted by least squares over the samples.

A student's acceleration error mapped into the rows by the reference mass matrix,
δb = M(q)·(q̈_student − q̈_reference), is what their row's right-hand side has that the true one
lacks (when their M is right). Each shape of the row's library (``terms``: the row's own terms,
every other row's as "extra" terms, and the named slips) is fitted alone; one is claimed only if
it leaves almost nothing (:data:`FIT_RTOL`), no other shape comes near (:data:`SEPARATION`: shapes
collinear over these samples cannot be told apart), it is spread over enough samples to be
identifiable (:data:`MIN_SUPPORT`), and the row's error is not negligible (:data:`NEGLIGIBLE`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wblab.grade.models.diagnosis import Diagnosis
from wblab.grade.models.terms import ROW_EQUATION, SLIPS, TERMS, Slip, Term, Vars, row_scale
from wblab.params import Params

# A shape explains a row's error when it leaves less than this fraction of ‖δb‖. Round-off in δb
# is ≲ 1e-13 of the row's scale, and δb is at least NEGLIGIBLE of it, so an exact explanation leaves
# ≲ 1e-7; a wrong one (noise, a term outside the library, two terms at once) leaves ≳ 1e-3.
FIT_RTOL = 1e-6
# If a second shape also leaves less than this, the two are (nearly) collinear over these samples
# and neither is claimed: with δb = k·s₁, what s₂ leaves is the sine of the angle between them.
# 100 × FIT_RTOL: a claimed shape explains the error at least a hundred times better than any other
# (e.g. a whole bracketed term and its largest part differ by ~(J_z − J_y)/(m1ℓ1²) ≈ 1e-3).
SEPARATION = 1e-4
# A row error below this fraction of the row's scale (``terms.row_scale``) is not diagnosed: it is
# too close to round-off for the fit's residual to mean anything, and too small to matter.
NEGLIGIBLE = 1e-6
# A shape is identifiable if it is seen on at least MIN_SUPPORT samples, each at least SUPPORT_LEVEL
# of the shape's norm: a fit within FIT_RTOL then pins its value on each of them to ≲ 1e-3, while a
# shape seen on one or two samples fits any error concentrated there (e.g. one saturated PWM).
MIN_SUPPORT = 3
SUPPORT_LEVEL = 1e-3
# The fitted coefficient is as good as the fit (≲ FIT_RTOL); a ratio within this of −1 or 0 is
# reported as "the wrong sign" or "missing", and a slip's within this of 1 as the slip itself.
COEF_RTOL = 1e-5


@dataclass(frozen=True)
class _Fit:
    residual: float
    coefficient: float
    entry: Term | Slip
    true: float  # the entry's coefficient in this row (0: the row lacks it); unused for a slip


def fit_row(model: str, row: str, delta: np.ndarray, v: Vars, p: Params) -> Diagnosis | None:
    """The one term that explains the row's error ``delta`` (N,), or None."""
    size = float(np.linalg.norm(delta))
    if not np.isfinite(size) or size <= NEGLIGIBLE * row_scale(model, row, v, p):
        return None
    fits = []
    for entry, true in _library(model, row, p):
        s = np.broadcast_to(entry.shape(v, p), delta.shape)  # a shape may be a constant
        ss = float(s @ s)
        if ss == 0.0 or np.count_nonzero(np.abs(s) >= SUPPORT_LEVEL * np.sqrt(ss)) < MIN_SUPPORT:
            continue
        k = float(s @ delta) / ss
        fits.append(_Fit(float(np.linalg.norm(delta - k * s)) / size, k, entry, true))
    near = [f for f in fits if f.residual < SEPARATION]
    if len(near) != 1 or near[0].residual >= FIT_RTOL:
        return None
    return _describe(model, row, near[0], p)


def _library(model: str, row: str, p: Params) -> list[tuple[Term | Slip, float]]:
    """The row's own terms with their coefficients, then every other row's shapes the row does not
    have (coefficient 0: "an extra … term"), then the row's slips."""
    own = TERMS[model][row]
    out = [(t, t.coefficient(p)) for t in own]
    labels = {t.label for t in own}
    for other, row_terms in TERMS[model].items():
        for t in row_terms if other != row else ():
            if t.label not in labels:
                labels.add(t.label)
                out.append((t, 0.0))
    out.extend((s, 0.0) for s in SLIPS[model].get(row, ()))
    return out


def _describe(model: str, row: str, fit: _Fit, p: Params) -> Diagnosis | None:
    """The sentence for a claimed fit: a slip only when its coefficient is the named one (else the
    shape fits but the story does not); a term by its coefficient relative to the true one."""
    entry, k = fit.entry, fit.coefficient
    if isinstance(entry, Slip):
        if abs(k / entry.expected(p) - 1.0) > COEF_RTOL:
            return None
        return Diagnosis(row, entry.message, fit.residual)
    if fit.true == 0.0:
        message = (f"your {row} equation has an extra {entry.label} term ({_number(k)}·{entry.label} "
                   f"in {ROW_EQUATION[model][row]})")
        return Diagnosis(row, message, fit.residual)
    ratio = (fit.true + k) / fit.true
    if abs(ratio + 1.0) <= COEF_RTOL:
        message = f"your {row} equation's {entry.printed} term has the wrong sign (−1 × the right one)"
    elif abs(ratio) <= COEF_RTOL:
        message = f"your {row} equation is missing its {entry.printed} term"
    else:
        message = (f"your {row} equation's {entry.printed} term has the wrong factor "
                   f"({_factor(ratio)} × the right one)")
    return Diagnosis(row, message, fit.residual)


def _factor(ratio: float) -> str:
    """``ratio`` with enough digits that it does not read as 1, −1 or 0 when it is not."""
    for digits in range(4, 17):
        text = f"{ratio:.{digits}g}"
        if float(text) not in (1.0, -1.0, 0.0):
            break
    return text.replace("-", "−")


def _number(x: float) -> str:
    return f"{x:.4g}".replace("-", "−")

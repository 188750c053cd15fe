"""What a diagnosis is, and the first of its two mechanisms: matching a student's outputs with
a library of known wrong models (the "whole-model candidates"), alone or two at a time.

A wrong model is the reference's own description (a frozen dataclass, e.g. which rotation order,
whether the motors are swapped) with some fields changed; a :class:`Mistake` is one such change
and the sentence that tells a student about it. Two mistakes combine when they do not set one
field to two values. The kinematics and dynamics diagnoses (``diagnose_kinematics``, ``diagnose_dynamics``) each
bring their description, their mistakes and the function that evaluates a description.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import combinations
from typing import Any, Callable, Sequence

import numpy as np

# Two outputs are "the same" when every element agrees to MATCH_RTOL of the elements' size, with a
# floor (the reference's typical size in that block of outputs) so that outputs that are 0 on some
# sample are compared on the block's scale. The same formula computed another way differs by
# round-off: a few ulp of the largest term summed, ≤ ~1e-13 of the block's size even after the
# 3×3 solve (M(q) is well conditioned away from θ = ±90°). Every mistake in the libraries changes
# the outputs by ≳ 1e-4 relative on a generic sample. 1e-9 sits between with margins of ~10⁴ each way.
MATCH_RTOL = 1e-9
# A whole-model candidate is claimed only if it leaves at most this fraction of the student's
# error (in the floor-weighted norm) unexplained; a match at MATCH_RTOL on every sample leaves far
# less unless the candidate itself barely differs from the reference (then there is no evidence).
WHOLE_MODEL_EVIDENCE = 1e-3


@dataclass(frozen=True)
class Diagnosis:
    """One explanation of why a student's function disagrees with the reference.

    ``equation`` is where the mistake is: ``"rotation"``, ``"key_points"``, ``"roll"``,
    ``"pitch"``, ``"yaw"`` (a row of M(q)q̈ + c(q, q̇) + ∂P/∂q = Q, guide eq. 3.3) or ``"rates"``
    (ẋ[0:3] and the state's order). ``message`` is one sentence for the student. ``evidence`` is the
    relative residual the explanation leaves (0 = explains the error exactly; smaller is better).
    """

    equation: str
    message: str
    evidence: float


@dataclass(frozen=True)
class Mistake:
    """A known wrong model: the fields it changes in the reference's description, the equations
    it lives in (one :class:`Diagnosis` each) and the sentence for the student."""

    key: str
    change: dict[str, Any] = field(hash=False)
    equations: tuple[str, ...]
    message: str


def close(a: np.ndarray, b: np.ndarray, floor) -> bool:
    """Every element of ``a`` equals ``b``'s to :data:`MATCH_RTOL` relative to |a| + |b| + floor
    (``floor`` broadcast against them). NaN or inf anywhere is never close."""
    with np.errstate(invalid="ignore", over="ignore"):
        return bool(np.all(np.abs(a - b) <= MATCH_RTOL * (np.abs(a) + np.abs(b) + floor)))


def weighted_norm(x: np.ndarray, floor) -> float:
    """‖x / floor‖₂, so that outputs of different units and sizes count alike."""
    return float(np.linalg.norm(np.asarray(x) / floor))


def block_floor(reference: np.ndarray, blocks: Sequence[slice], axis: int) -> np.ndarray:
    """Per-output floors for :func:`close`: along ``axis``, each block of outputs (e.g. the rates
    and the accelerations of ẋ, or the three coordinates of one point) gets the RMS of the
    reference over that block and all samples; broadcastable against ``reference``."""
    ref = np.moveaxis(np.asarray(reference, dtype=float), axis, -1)
    floor = np.empty(ref.shape[-1])
    for blk in blocks:
        floor[blk] = np.sqrt(np.mean(ref[..., blk] ** 2))
    shape = [1] * reference.ndim
    shape[axis] = floor.size
    return floor.reshape(shape)


def match_whole_model(
    student: np.ndarray,
    reference: np.ndarray,
    floor,
    base: Any,
    mistakes: Sequence[Mistake],
    evaluate: Callable[[Any], np.ndarray | None],
) -> list[Diagnosis] | None:
    """The mistakes (one, or else two that change different fields) whose wrong model the student's
    outputs equal on every sample (:func:`close`), while differing from the reference.

    ``base`` is the reference's description, ``evaluate`` turns a description into outputs shaped
    like ``student`` (None when it cannot be evaluated on these samples). Two mistakes combine if
    they set no field to different values. Returns the diagnoses of the combination that matches
    (several that say the same sentences count as one: variants of one mistake); ``[]`` if
    combinations that say different things match (the samples cannot tell them apart, so none is
    claimed); ``None`` if none does. A pair is tried only when no single mistake matches, and only
    if its outputs differ from each of its parts' alone (else one part is invisible on these
    samples and claiming it would have no support).
    """
    error = weighted_norm(student - reference, floor)
    singles = {(m,): evaluate(_describe(base, (m,))) for m in mistakes}
    hits = _hits(student, error, floor, singles)
    if not hits:
        pairs = {}
        for a, b in combinations(mistakes, 2):
            if any(a.change[k] != b.change[k] for k in a.change.keys() & b.change.keys()):
                continue
            out = evaluate(_describe(base, (a, b)))
            if out is None or any(singles[(m,)] is not None and close(out, singles[(m,)], floor)
                                  for m in (a, b)):
                continue
            pairs[(a, b)] = out
        hits = _hits(student, error, floor, pairs)
    if not hits:
        return None
    # Variants of one mistake (the same sentences) may all match; different sentences may not.
    said = {}
    for combo, evidence in hits.items():
        found = tuple(Diagnosis(eq, m.message, evidence) for m in combo for eq in m.equations)
        key = frozenset((d.equation, d.message) for d in found)
        if key not in said or evidence < said[key][0].evidence:
            said[key] = found
    if len(said) > 1:
        return []
    return list(next(iter(said.values())))


def _describe(base: Any, combo: tuple[Mistake, ...]) -> Any:
    for m in combo:
        base = replace(base, **m.change)
    return base


def _hits(student, error, floor, outputs) -> dict[tuple[Mistake, ...], float]:
    hits = {}
    for combo, out in outputs.items():
        if out is None or not close(student, out, floor):
            continue
        evidence = weighted_norm(student - out, floor) / error
        if evidence <= WHOLE_MODEL_EVIDENCE:
            hits[combo] = evidence
    return hits

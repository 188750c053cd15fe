"""The equations of motion as a list of terms, for telling a student which term they got wrong.

Each row of M(q)q̈ = Q − c(q, q̇) − ∂P/∂q (guide eq. 3.3; for Lab 2, J_x φ̈ and
(m1ℓ1² + m2ℓ2² + J_y s²_φ + J_z c²_φ) ψ̈ of eqs. 2.7–2.8) is written as Σ coefficient × shape, each
shape a function of the sampled states and forces, vectorised over the samples. A bracketed term
of the guide (e.g. θ̇ψ̇c_θ[J_x − (J_z − J_y)(c²_φ − s²_φ)]) is listed whole and also as its parts,
since a student may get either wrong; :func:`row_total` sums the terms without double counting.
The terms are those of ``wblab.dynamics`` (the guide's c₂ sign corrected, SPEC.md item 1), and the
tests check the sums against the sympy derivation from the Lagrangian.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from wblab.dynamics import mass_matrix
from wblab.params import Params

ROWS = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class Vars:
    """The samples as the shapes read them, each an (N,) array: the trig of φ and θ, the rates,
    and the total force F = f_l + f_r and the roll torque τ = d(f_l − f_r)."""

    sphi: np.ndarray
    cphi: np.ndarray
    sth: np.ndarray
    cth: np.ndarray
    dphi: np.ndarray
    dtheta: np.ndarray
    dpsi: np.ndarray
    F: np.ndarray
    tau: np.ndarray

    @classmethod
    def of(cls, states: np.ndarray, f_l: np.ndarray, f_r: np.ndarray, p: Params) -> "Vars":
        """From states (N, 6) in the contract's order and the motor forces (N,) in N."""
        x = np.asarray(states, dtype=float)
        return cls(np.sin(x[:, 0]), np.cos(x[:, 0]), np.sin(x[:, 1]), np.cos(x[:, 1]),
                   x[:, 3], x[:, 4], x[:, 5], f_l + f_r, p.d * (f_l - f_r))

    @property
    def sc(self) -> np.ndarray:
        return self.sphi * self.cphi

    @property
    def c2m(self) -> np.ndarray:
        return self.cphi**2 - self.sphi**2


Shape = Callable[[Vars, Params], np.ndarray]


@dataclass(frozen=True)
class Term:
    """One term of a row: its key, its shape's name (``label``, bare, for "an extra … term"),
    the term as the guide prints it (``printed``, for "the … term has the wrong sign"), the shape,
    its coefficient in the row's right-hand side, and the bracketed term it is a part of (if any)."""

    key: str
    label: str
    printed: str
    shape: Shape
    coefficient: Callable[[Params], float]
    part_of: str | None = None


@dataclass(frozen=True)
class Slip:
    """A named substitution: the student wrote another expression in place of a term, which leaves
    ``expected(p)`` × ``shape`` in their row's error, and ``message`` says so."""

    key: str
    label: str
    shape: Shape
    expected: Callable[[Params], float]
    message: str


def _a(p: Params) -> float:
    return p.Jz - p.Jy


def _mc(p: Params) -> float:
    return p.m1 * p.l1**2 + p.m2 * p.l2**2


def yaw_inertia(v: Vars, p: Params) -> np.ndarray:
    """m1ℓ1² + m2ℓ2² + J_y sin²φ + J_z cos²φ: eq. 2.8's denominator, and the bracket of c's ψ̇² and
    θ̇ψ̇ terms (guide §3.2)."""
    return _mc(p) + p.Jy * v.sphi**2 + p.Jz * v.cphi**2


def _grav(p: Params) -> float:
    return (p.m1 * p.l1 - p.m2 * p.l2) * p.g


_FULL_ROLL = (
    Term("roll.dth2_sc", "θ̇²·sinφ·cosφ", "(J_z − J_y)·θ̇²·sinφ·cosφ",
         lambda v, p: v.dtheta**2 * v.sc, _a),
    Term("roll.dpsi2_sc_cth2", "ψ̇²·sinφ·cosφ·cos²θ", "(J_z − J_y)·ψ̇²·sinφ·cosφ·cos²θ",
         lambda v, p: v.dpsi**2 * v.sc * v.cth**2, lambda p: -_a(p)),
    Term("roll.dth_dpsi", "θ̇ψ̇·cosθ·[J_x − (J_z − J_y)(cos²φ − sin²φ)]",
         "θ̇ψ̇·cosθ·[J_x − (J_z − J_y)(cos²φ − sin²φ)]",
         lambda v, p: v.dtheta * v.dpsi * v.cth * (p.Jx - _a(p) * v.c2m), lambda p: 1.0),
    Term("roll.dth_dpsi_jx", "θ̇ψ̇·cosθ", "J_x·θ̇ψ̇·cosθ",
         lambda v, p: v.dtheta * v.dpsi * v.cth, lambda p: p.Jx, "roll.dth_dpsi"),
    Term("roll.dth_dpsi_c2m", "θ̇ψ̇·cosθ·(cos²φ − sin²φ)", "(J_z − J_y)·θ̇ψ̇·cosθ·(cos²φ − sin²φ)",
         lambda v, p: v.dtheta * v.dpsi * v.cth * v.c2m, lambda p: -_a(p), "roll.dth_dpsi"),
    Term("roll.torque", "τ", "τ = d(f_l − f_r)", lambda v, p: v.tau, lambda p: 1.0),
)
_FULL_PITCH = (
    Term("pitch.dpsi2", "ψ̇²·sinθ·cosθ·[−J_x + m1ℓ1² + m2ℓ2² + J_y sin²φ + J_z cos²φ]",
         "ψ̇²·sinθ·cosθ·[−J_x + m1ℓ1² + m2ℓ2² + J_y sin²φ + J_z cos²φ]",
         lambda v, p: v.dpsi**2 * v.sth * v.cth * (yaw_inertia(v, p) - p.Jx), lambda p: -1.0),
    Term("pitch.dpsi2_const", "ψ̇²·sinθ·cosθ", "(m1ℓ1² + m2ℓ2² − J_x)·ψ̇²·sinθ·cosθ",
         lambda v, p: v.dpsi**2 * v.sth * v.cth, lambda p: p.Jx - _mc(p), "pitch.dpsi2"),
    Term("pitch.dpsi2_jy", "ψ̇²·sinθ·cosθ·sin²φ", "J_y·ψ̇²·sinθ·cosθ·sin²φ",
         lambda v, p: v.dpsi**2 * v.sth * v.cth * v.sphi**2, lambda p: -p.Jy, "pitch.dpsi2"),
    Term("pitch.dpsi2_jz", "ψ̇²·sinθ·cosθ·cos²φ", "J_z·ψ̇²·sinθ·cosθ·cos²φ",
         lambda v, p: v.dpsi**2 * v.sth * v.cth * v.cphi**2, lambda p: -p.Jz, "pitch.dpsi2"),
    Term("pitch.dphi_dth", "φ̇θ̇·sinφ·cosφ", "2(J_z − J_y)·φ̇θ̇·sinφ·cosφ",
         lambda v, p: v.dphi * v.dtheta * v.sc, lambda p: -2.0 * _a(p)),
    Term("pitch.dphi_dpsi", "φ̇ψ̇·cosθ·[−J_x + (J_z − J_y)(cos²φ − sin²φ)]",
         "φ̇ψ̇·cosθ·[−J_x + (J_z − J_y)(cos²φ − sin²φ)]",
         lambda v, p: v.dphi * v.dpsi * v.cth * (_a(p) * v.c2m - p.Jx), lambda p: 1.0),
    Term("pitch.dphi_dpsi_jx", "φ̇ψ̇·cosθ", "J_x·φ̇ψ̇·cosθ",
         lambda v, p: v.dphi * v.dpsi * v.cth, lambda p: -p.Jx, "pitch.dphi_dpsi"),
    Term("pitch.dphi_dpsi_c2m", "φ̇ψ̇·cosθ·(cos²φ − sin²φ)", "(J_z − J_y)·φ̇ψ̇·cosθ·(cos²φ − sin²φ)",
         lambda v, p: v.dphi * v.dpsi * v.cth * v.c2m, _a, "pitch.dphi_dpsi"),
    Term("pitch.gravity", "cosθ", "gravity (m1ℓ1 − m2ℓ2)g·cosθ",
         lambda v, p: v.cth, lambda p: -_grav(p)),
    Term("pitch.force", "(f_l + f_r)·cosφ", "ℓ1(f_l + f_r)·cosφ",
         lambda v, p: v.F * v.cphi, lambda p: p.l1),
)
_FULL_YAW = (
    Term("yaw.dth2", "θ̇²·sinφ·cosφ·sinθ", "(J_z − J_y)·θ̇²·sinφ·cosφ·sinθ",
         lambda v, p: v.dtheta**2 * v.sc * v.sth, lambda p: -_a(p)),
    Term("yaw.dphi_dth", "φ̇θ̇·cosθ·[J_x + (J_z − J_y)(cos²φ − sin²φ)]",
         "φ̇θ̇·cosθ·[J_x + (J_z − J_y)(cos²φ − sin²φ)]",
         lambda v, p: v.dphi * v.dtheta * v.cth * (p.Jx + _a(p) * v.c2m), lambda p: 1.0),
    Term("yaw.dphi_dth_jx", "φ̇θ̇·cosθ", "J_x·φ̇θ̇·cosθ",
         lambda v, p: v.dphi * v.dtheta * v.cth, lambda p: p.Jx, "yaw.dphi_dth"),
    Term("yaw.dphi_dth_c2m", "φ̇θ̇·cosθ·(cos²φ − sin²φ)", "(J_z − J_y)·φ̇θ̇·cosθ·(cos²φ − sin²φ)",
         lambda v, p: v.dphi * v.dtheta * v.cth * v.c2m, _a, "yaw.dphi_dth"),
    Term("yaw.dphi_dpsi", "φ̇ψ̇·sinφ·cosφ·cos²θ", "2(J_z − J_y)·φ̇ψ̇·sinφ·cosφ·cos²θ",
         lambda v, p: v.dphi * v.dpsi * v.sc * v.cth**2, lambda p: 2.0 * _a(p)),
    Term("yaw.dth_dpsi", "θ̇ψ̇·sinθ·cosθ·[J_x − m1ℓ1² − m2ℓ2² − J_y sin²φ − J_z cos²φ]",
         "2θ̇ψ̇·sinθ·cosθ·[J_x − m1ℓ1² − m2ℓ2² − J_y sin²φ − J_z cos²φ]",
         lambda v, p: v.dtheta * v.dpsi * v.sth * v.cth * (p.Jx - yaw_inertia(v, p)), lambda p: -2.0),
    Term("yaw.dth_dpsi_const", "θ̇ψ̇·sinθ·cosθ", "2(J_x − m1ℓ1² − m2ℓ2²)·θ̇ψ̇·sinθ·cosθ",
         lambda v, p: v.dtheta * v.dpsi * v.sth * v.cth, lambda p: 2.0 * (_mc(p) - p.Jx),
         "yaw.dth_dpsi"),
    Term("yaw.dth_dpsi_jy", "θ̇ψ̇·sinθ·cosθ·sin²φ", "2J_y·θ̇ψ̇·sinθ·cosθ·sin²φ",
         lambda v, p: v.dtheta * v.dpsi * v.sth * v.cth * v.sphi**2, lambda p: 2.0 * p.Jy,
         "yaw.dth_dpsi"),
    Term("yaw.dth_dpsi_jz", "θ̇ψ̇·sinθ·cosθ·cos²φ", "2J_z·θ̇ψ̇·sinθ·cosθ·cos²φ",
         lambda v, p: v.dtheta * v.dpsi * v.sth * v.cth * v.cphi**2, lambda p: 2.0 * p.Jz,
         "yaw.dth_dpsi"),
    Term("yaw.force", "(f_l + f_r)·cosθ·sinφ", "ℓ1(f_l + f_r)·cosθ·sinφ",
         lambda v, p: v.F * v.cth * v.sphi, lambda p: p.l1),
    Term("yaw.torque", "τ·sinθ", "τ·sinθ = d(f_l − f_r)·sinθ",
         lambda v, p: v.tau * v.sth, lambda p: -1.0),
)
_SIMPLIFIED_ROLL = (
    Term("roll.dpsi2_sc", "ψ̇²·sinφ·cosφ", "(J_y − J_z)·ψ̇²·sinφ·cosφ",
         lambda v, p: v.dpsi**2 * v.sc, lambda p: -_a(p)),
    Term("roll.torque", "τ", "τ = d(f_l − f_r)", lambda v, p: v.tau, lambda p: 1.0),
)
_SIMPLIFIED_YAW = (
    Term("yaw.dphi_dpsi_sc", "φ̇ψ̇·sinφ·cosφ", "−2(J_y − J_z)·ψ̇φ̇·sinφ·cosφ",
         lambda v, p: v.dphi * v.dpsi * v.sc, lambda p: 2.0 * _a(p)),
    Term("yaw.force", "(f_l + f_r)·sinφ", "ℓ1(f_l + f_r)·sinφ",
         lambda v, p: v.F * v.sphi, lambda p: p.l1),
)

TERMS: dict[str, dict[str, tuple[Term, ...]]] = {
    "full": {"roll": _FULL_ROLL, "pitch": _FULL_PITCH, "yaw": _FULL_YAW},
    # Lab 2's model has no pitch equation: θ̈ = 0 (Lab 2 item 3).
    "simplified": {"roll": _SIMPLIFIED_ROLL, "yaw": _SIMPLIFIED_YAW},
}

SLIPS: dict[str, dict[str, tuple[Slip, ...]]] = {
    "full": {"pitch": (
        Slip("pitch.gravity_no_cos", "(1 − cosθ)", lambda v, p: 1.0 - v.cth, lambda p: -_grav(p),
             "your pitch equation's gravity term is missing its cos θ: it is "
             "(m1ℓ1 − m2ℓ2)g·cos θ (∂P/∂θ, guide §3.1)"),
        Slip("pitch.gravity_sin", "(sinθ − cosθ)", lambda v, p: v.sth - v.cth, lambda p: -_grav(p),
             "your pitch equation's gravity term is (m1ℓ1 − m2ℓ2)g·sin θ, the potential P itself; "
             "the equation takes its derivative ∂P/∂θ = (m1ℓ1 − m2ℓ2)g·cos θ (guide §3.1)"),
    )},
    "simplified": {},
}

#: How each row reads, for a message about a term the row should not have.
ROW_EQUATION = {
    "full": {row: f"the {row} row of M(q)q̈ = Q − c(q, q̇) − ∂P/∂q" for row in ROWS},
    "simplified": {"roll": "J_x·φ̈ = …, eq. 2.7",
                   "yaw": "(m1ℓ1² + m2ℓ2² + J_y sin²φ + J_z cos²φ)·ψ̈ = …, eq. 2.8"},
}


def term(model: str, key: str) -> Term:
    """The term ``key`` of ``model``'s equations."""
    return next(t for terms in TERMS[model].values() for t in terms if t.key == key)


def row_total(model: str, row: str, v: Vars, p: Params) -> np.ndarray:
    """The row's right-hand side Σ coefficient × shape (each bracket counted once, whole)."""
    return sum(t.coefficient(p) * t.shape(v, p) for t in TERMS[model][row] if t.part_of is None)


def row_size(model: str, row: str, v: Vars, p: Params) -> np.ndarray:
    """How big the row's terms are at each sample: Σ |coefficient × shape| (N,), which a
    (possibly cancelling) total would understate."""
    return sum(np.abs(t.coefficient(p) * t.shape(v, p)) for t in TERMS[model][row] if t.part_of is None)


def row_scale(model: str, row: str, v: Vars, p: Params) -> float:
    """How big the row's terms are on these samples: ‖row_size‖₂ over the samples. Round-off in
    a student's row is relative to this."""
    return float(np.linalg.norm(row_size(model, row, v, p)))


def mass(model: str, states: np.ndarray, v: Vars, p: Params) -> np.ndarray:
    """The matrix (N, 3, 3) that takes q̈ to the rows' right-hand sides: M(q) of eq. 3.3 for the
    full model; for Lab 2's, diag(J_x, 1, m1ℓ1² + m2ℓ2² + J_y s²_φ + J_z c²_φ) (eqs. 2.7–2.8; the
    model has no pitch row, θ̈ = 0, and the 1 only keeps the matrix invertible)."""
    if model == "full":
        return np.array([mass_matrix(p, x[0], x[1]) for x in np.asarray(states, dtype=float)])
    out = np.zeros((len(v.sphi), 3, 3))
    out[:, 0, 0], out[:, 1, 1], out[:, 2, 2] = p.Jx, 1.0, yaw_inertia(v, p)
    return out

"""Diagnoses of a student's Lab 1 ``rotate`` and ``key_points`` (guide §1.3–1.4, Figure 1.7): the
known wrong rotations (another order of Rx, Ry, Rz, Rᵀ, degrees for radians, one angle's sign),
and for the key points also the rotors swapped and the counterweight on the head's side.

A student's function is compared with each wrong model, and with each pair of them, on all the
sampled poses (``diagnosis.match_whole_model``). The counterweight rolling with the head is not a
mistake and needs no entry: Rx(φ) leaves the rod's axis, where the counterweight sits, in place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import permutations

import numpy as np

from wblab.grade.models import reference
from wblab.grade.models.diagnosis import (
    Diagnosis, Mistake, block_floor, close, match_whole_model,
)
from wblab.params import Params
from wblab.viz.whirlybird import rot_x, rot_y, rot_z

# Each factor of R by its letter: the elementary rotation, which angle it takes, the motion's name
# and how the guide writes it.
_FACTORS = {"x": (rot_x, 0, "roll", "Rx(φ)"), "y": (rot_y, 1, "pitch", "Ry(θ)"),
            "z": (rot_z, 2, "yaw", "Rz(ψ)")}
_GUIDE_ORDER = "zyx"  # R = Rz(ψ)Ry(θ)Rx(φ), the factors read left to right
_ANGLE = ("φ", "θ", "ψ")
_FIELD = ("phi", "theta", "psi")
# Guide §1.3's matrices as a student would check them.
_MATRIX = {"x": "[[1, 0, 0], [0, cos φ, −sin φ], [0, sin φ, cos φ]]",
           "y": "[[cos θ, 0, sin θ], [0, 1, 0], [−sin θ, 0, cos θ]]",
           "z": "[[cos ψ, −sin ψ, 0], [sin ψ, cos ψ, 0], [0, 0, 1]]"}


@dataclass(frozen=True)
class Rotation:
    """How a ``rotate`` (or the rotation inside a ``key_points``) turns body points into world
    points: the factors of R left to right, whether it applies Rᵀ, what it multiplies the angles by
    before the trig, and the sign it gives each angle. The defaults are the guide's R."""

    order: str = _GUIDE_ORDER
    transpose: bool = False
    scale: float = 1.0
    sign_phi: float = 1.0
    sign_theta: float = 1.0
    sign_psi: float = 1.0

    def matrices(self, angles: np.ndarray) -> np.ndarray:
        """R for each pose, (N, 3, 3), from the rows (φ, θ, ψ) of ``angles``."""
        signs = (self.sign_phi, self.sign_theta, self.sign_psi)
        out = []
        for pose in np.asarray(angles, dtype=float):
            r = np.eye(3)
            for letter in self.order:
                rot, i, _, _ = _FACTORS[letter]
                r = r @ rot(signs[i] * self.scale * pose[i])
            out.append(r.T if self.transpose else r)
        return np.array(out)


@dataclass(frozen=True)
class KeyPoints(Rotation):
    """How a ``key_points`` places Figure 1.7's points: its rotation (the inherited fields), whether
    it has the rotors the wrong way round, and whether the counterweight sits at +ℓ2 (the head's
    side). Being a :class:`Rotation` itself, it takes every rotation mistake as it is."""

    rotors_swapped: bool = False
    counterweight_ahead: bool = False

    def body(self, p: Params) -> np.ndarray:
        """The body-frame points this model rotates, columns in ``reference.KEY_POINTS`` order."""
        pts = reference.body_key_points(p)
        if self.rotors_swapped:
            pts = pts[:, [0, 2, 1, 3]]
        if self.counterweight_ahead:
            pts = pts.copy()
            pts[0, 3] = -pts[0, 3]
        return pts


def _formula(order: str) -> str:
    return "R = " + "".join(_FACTORS[c][3] for c in order)


def _sequence(order: str) -> str:
    names = [_FACTORS[c][2] for c in reversed(order)]  # the right-most factor acts first
    return f"{names[0]}, then {names[1]}, then {names[2]}"


def rotation_mistakes(subject: str, equation: str) -> tuple[Mistake, ...]:
    """The library of wrong rotations, worded for ``subject`` (e.g. "your rotate"), each a
    diagnosis of ``equation``."""
    right = f"the guide's order is {_sequence(_GUIDE_ORDER)}: {_formula(_GUIDE_ORDER)}"
    out = [
        Mistake(f"order_{order}", {"order": order}, (equation,),
                f"{subject} applied {_sequence(order)} ({_formula(order)}); {right}")
        for order in ("".join(o) for o in permutations("xyz")) if order != _GUIDE_ORDER
    ]
    out.append(Mistake("transposed", {"transpose": True}, (equation,),
                       f"{subject} applied the transposed rotation Rᵀ (world to body); the body "
                       f"points go to the world frame by {_formula(_GUIDE_ORDER)} itself"))
    out.append(Mistake("degrees", {"scale": 180.0 / math.pi}, (equation,),
                       f"{subject} turned the angles into degrees (×180/π) before sin and cos; "
                       "numpy's sin and cos take radians, which the angles already are"))
    out.append(Mistake("radians_twice", {"scale": math.pi / 180.0}, (equation,),
                       f"{subject} converted the angles to radians (×π/180), but they already "
                       "are in radians"))
    for letter in "xyz":
        _, i, motion, written = _FACTORS[letter]
        out.append(Mistake(f"sign_{_FIELD[i]}", {f"sign_{_FIELD[i]}": -1.0}, (equation,),
                           f"{subject} turns the {motion} the wrong way (by −{_ANGLE[i]}): check "
                           f"the signs of sin {_ANGLE[i]} in {written} = {_MATRIX[letter]}"))
    return tuple(out)


_ROTATE_MISTAKES = rotation_mistakes("your rotate", "rotation")
_KEY_POINT_MISTAKES = (
    *rotation_mistakes("your key points' rotation", "key_points"),
    Mistake("rotors_swapped", {"rotors_swapped": True}, ("key_points",),
            "your left and right rotors are swapped: the left rotor is at −d along body j "
            "(j points to the right), the right rotor at +d"),
    Mistake("counterweight_ahead", {"counterweight_ahead": True}, ("key_points",),
            "your counterweight is on the head's side of the pivot (+ℓ2 along the rod); it sits "
            "ℓ2 behind the pivot, at (−ℓ2, 0, 0) in the body frame"),
)


def diagnose_rotation(angles: np.ndarray, points: np.ndarray, student: np.ndarray) -> list[Diagnosis]:
    """Why a student's ``rotate`` is wrong, if it is one (or two) of the known wrong rotations.

    ``angles`` (N, 3) are the sampled (φ, θ, ψ) in rad, ``points`` (3, P) the body-frame points,
    ``student`` (N, 3, P) what ``rotate`` returned for each pose. An empty list: no diagnosis.
    """
    angles, points, student = _as_arrays(angles, points, student)
    if student.shape != (len(angles), 3, points.shape[1]):
        raise ValueError(f"student is {student.shape}; expected (N, 3, P) = "
                         f"{(len(angles), 3, points.shape[1])}")
    if not np.all(np.isfinite(student)):
        return []

    def evaluate(rot: Rotation) -> np.ndarray:
        return rot.matrices(angles) @ points

    ref = np.array([reference.rotate(points, *pose) for pose in angles])
    floor = block_floor(ref, [slice(i, i + 1) for i in range(points.shape[1])], axis=2)
    if close(student, ref, floor):
        return []
    return match_whole_model(student, ref, floor, Rotation(), _ROTATE_MISTAKES, evaluate) or []


def diagnose_key_points(angles: np.ndarray, student: dict[str, np.ndarray], p: Params) -> list[Diagnosis]:
    """Why a student's ``key_points`` is wrong, if it is one (or two) of the known mistakes: the
    wrong rotations of :func:`diagnose_rotation` applied to the points, the rotors swapped, the
    counterweight at +ℓ2. ``student[name]`` is (N, 3) for each name in ``reference.KEY_POINTS``."""
    angles = np.asarray(angles, dtype=float)
    missing = [n for n in reference.KEY_POINTS if n not in student]
    if missing:
        raise ValueError(f"student has no {', '.join(missing)}; expected {reference.KEY_POINTS}")
    got = np.stack([np.asarray(student[n], dtype=float) for n in reference.KEY_POINTS], axis=2)
    if got.shape != (len(angles), 3, len(reference.KEY_POINTS)):
        raise ValueError(f"student's key points are {got.shape[:2]} each; expected ({len(angles)}, 3)")
    if not np.all(np.isfinite(got)):
        return []

    def evaluate(model: KeyPoints) -> np.ndarray:
        return model.matrices(angles) @ model.body(p)

    ref = np.array([np.column_stack([reference.key_points(*pose, p)[n] for n in reference.KEY_POINTS])
                    for pose in angles])
    floor = block_floor(ref, [slice(i, i + 1) for i in range(ref.shape[2])], axis=2)
    if close(got, ref, floor):
        return []
    return match_whole_model(got, ref, floor, KeyPoints(), _KEY_POINT_MISTAKES, evaluate) or []


def _as_arrays(*xs):
    return tuple(np.asarray(x, dtype=float) for x in xs)

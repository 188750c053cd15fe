"""Diagnoses of a student's Lab 1 ``rotate`` and ``key_points`` (guide §1.3–1.4, Figure 1.7): the
known wrong rotations (another order of Rx, Ry, Rz, Rᵀ, degrees for radians, one angle's sign),
and for the key points also the rotors swapped and the counterweight on the head's side.

A student's function is compared with each wrong model, and with each pair of them, on all the
sampled poses (``diagnosis.match_whole_model``). The counterweight rolling with the head is not a
mistake and has no entry: Rx(φ) leaves the rod's axis, where it sits, in place. With a wrong R it
does matter, so each wrong rotation is tried with the rod's points placed either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import permutations
from typing import Callable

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


Elementary = Callable[[str, float], np.ndarray]


def elementary_rotations(angles: np.ndarray) -> Elementary:
    """A function (letter, multiplier) → the elementary rotation of each pose, (N, 3, 3), about
    that axis by multiplier × its angle; each computed once, as the candidates share them."""
    angles = np.asarray(angles, dtype=float)
    cache: dict[tuple[str, float], np.ndarray] = {}

    def get(letter: str, multiplier: float) -> np.ndarray:
        if (letter, multiplier) not in cache:
            rot, i, _, _ = _FACTORS[letter]
            cache[(letter, multiplier)] = np.array([rot(multiplier * a) for a in angles[:, i]])
        return cache[(letter, multiplier)]

    return get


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

    def matrices(self, elementary: Elementary, roll: bool = True) -> np.ndarray:
        """R for each pose, (N, 3, 3); with ``roll`` False, R at φ = 0 (the arm's rotation:
        the Rx factor is the identity)."""
        signs = (self.sign_phi, self.sign_theta, self.sign_psi)
        r = None
        for letter in self.order:
            if letter == "x" and not roll:
                continue
            m = elementary(letter, signs[_FACTORS[letter][1]] * self.scale)
            r = m if r is None else r @ m
        return np.swapaxes(r, 1, 2) if self.transpose else r


@dataclass(frozen=True)
class KeyPoints(Rotation):
    """How a ``key_points`` places Figure 1.7's points: its rotation (the inherited fields), whether
    it has the rotors the wrong way round, whether the counterweight sits at +ℓ2 (the head's side),
    and which of the rod's points it places by the arm's rotation, R at φ = 0, rather than by R
    (the head then carries the rotors, at head + R·(0, ∓d, 0), as the guide's drawing does). With
    the right R the three ways agree, since Rx(φ) leaves the rod's axis in place; with a wrong R
    they do not, and a student may have written any of them."""

    rotors_swapped: bool = False
    counterweight_ahead: bool = False
    arm_points: tuple[str, ...] = ()

    def body(self, p: Params) -> np.ndarray:
        """The body-frame points, columns in ``reference.KEY_POINTS`` order."""
        pts = reference.body_key_points(p)
        if self.rotors_swapped:
            pts = pts[:, [0, 2, 1, 3]]
        if self.counterweight_ahead:
            pts = pts.copy()
            pts[0, 3] = -pts[0, 3]
        return pts

    def place(self, elementary: Elementary, p: Params) -> np.ndarray:
        """The world-frame points of each pose, (N, 3, 4)."""
        body = self.body(p)
        r = self.matrices(elementary)
        out = r @ body
        if self.arm_points:
            arm = self.matrices(elementary, roll=False)
            out[:, :, 3] = arm @ body[:, 3]
            if "head" in self.arm_points:
                out[:, :, 0] = arm @ body[:, 0]
                for j in (1, 2):
                    out[:, :, j] = out[:, :, 0] + r @ (body[:, j] - body[:, 0])
        return out


# The ways a key_points may place the rod's points (see KeyPoints): each wrong rotation is tried
# with each, under the same sentence.
_ARM_POINTS = ((), ("counterweight",), ("head", "counterweight"))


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
    *(replace(m, change={**m.change, "arm_points": arm})
      for m in rotation_mistakes("your key points' rotation", "key_points") for arm in _ARM_POINTS),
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

    elementary = elementary_rotations(angles)
    ref = np.array([reference.rotate(points, *pose) for pose in angles])
    return _diagnose(student, ref, Rotation(), _ROTATE_MISTAKES,
                     lambda rot: rot.matrices(elementary) @ points)


def diagnose_key_points(angles: np.ndarray, student: dict[str, np.ndarray], p: Params) -> list[Diagnosis]:
    """Why a student's ``key_points`` is wrong, if it is one (or two) of the known mistakes: the
    wrong rotations of :func:`diagnose_rotation` applied to the points, the rotors swapped, the
    counterweight at +ℓ2. ``student[name]`` is (N, 3) for each name in ``reference.KEY_POINTS``."""
    angles = np.asarray(angles, dtype=float)
    missing = [n for n in reference.KEY_POINTS if n not in student]
    if missing:
        raise ValueError(f"student has no {', '.join(missing)}; expected {reference.KEY_POINTS}")
    for name in reference.KEY_POINTS:
        if np.shape(student[name]) != (len(angles), 3):
            raise ValueError(f"student's {name} is {np.shape(student[name])}; expected ({len(angles)}, 3)")
    got = np.stack([np.asarray(student[n], dtype=float) for n in reference.KEY_POINTS], axis=2)
    if not np.all(np.isfinite(got)):
        return []
    elementary = elementary_rotations(angles)
    ref = np.array([np.column_stack([reference.key_points(*pose, p)[n] for n in reference.KEY_POINTS])
                    for pose in angles])
    return _diagnose(got, ref, KeyPoints(), _KEY_POINT_MISTAKES,
                     lambda model: model.place(elementary, p))


def _diagnose(student, ref, base, mistakes, evaluate) -> list[Diagnosis]:
    """Points (N, 3, P) against the reference's, each point on its own scale."""
    floor = block_floor(ref, [slice(i, i + 1) for i in range(ref.shape[2])], axis=2)
    if close(student, ref, floor):
        return []
    return match_whole_model(student, ref, floor, base, mistakes, evaluate) or []


def _as_arrays(*xs):
    return tuple(np.asarray(x, dtype=float) for x in xs)

"""Diagnoses of a student's Lab 2 or Lab 3 ``f`` (guide eqs. 2.7–2.8 and 3.3): what, in their
equations, makes ẋ differ from the reference.

In turn: the student's ẋ equal to a known wrong model (``diagnosis.match_whole_model``: motors
swapped, degrees in the trig, PWM not clipped, k_m not applied, the guide's printed c₂ sign, eq.
4.7's sign, the other lab's model, the guide's Lab 2 state order read or written; one, or two at
once); else ẋ a reordering of the right one; else, row by row, ẋ[0:3] held against the state's
rates and each acceleration row's error fitted to a single term (``term_fit``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wblab.dynamics import state_derivative
from wblab.grade.models import reference, terms
from wblab.grade.models.diagnosis import (
    Diagnosis, Mistake, block_floor, close, match_whole_model, weighted_norm,
)
from wblab.grade.models.term_fit import fit_row
from wblab.params import PWM_MAX, Params

MODELS = ("simplified", "full")
_STATE = ("φ", "θ", "ψ", "φ̇", "θ̇", "ψ̇")
_ACCEL = ("φ̈", "θ̈", "ψ̈")
# The guide's Lab 2 state (φ, φ̇, θ, θ̇, ψ, ψ̇) as indices of the contract's (φ, θ, ψ, φ̇, θ̇, ψ̇).
LAB2_ORDER = (0, 3, 1, 4, 2, 5)
_LAB2_READ = tuple(LAB2_ORDER.index(i) for i in range(6))  # the inverse permutation
_BLOCKS = (slice(0, 3), slice(3, 6))  # ẋ's rates and accelerations, each its own scale


@dataclass(frozen=True)
class Dynamics:
    """How an ``f`` computes ẋ: which equations of motion (``"full"``, eq. 3.3, or
    ``"simplified"``, eqs. 2.7–2.8) and the ways it departs from the contract. The defaults with
    ``equations`` = the lab's model are the reference."""

    equations: str
    swap_motors: bool = False
    angle_scale: float = 1.0
    clip: bool = True
    km: bool = True
    printed_c2: bool = False
    eq47_sign: bool = False
    reads_lab2: bool = False
    writes_lab2: bool = False

    def flipped(self) -> tuple[terms.Term, ...] | None:
        """The terms whose sign this model has the wrong way round, or None if it asks a flip of
        a term its equations do not have."""
        out = []
        for wanted, model, key in ((self.printed_c2, "full", "pitch.dphi_dth"),
                                   (self.eq47_sign, "simplified", "roll.dpsi2_sc")):
            if wanted:
                if model != self.equations:
                    return None
                out.append(terms.term(model, key))
        return tuple(out)


def order_message(order) -> str:
    """The sentence for an ẋ in another order: each entry named by the state it is the derivative
    of, ``order[j]`` being the index (contract order) of the state whose derivative ẋ[j] holds."""
    names = ", ".join(_STATE[i] for i in order)
    lab2 = " (the guide's Lab 2 order)" if tuple(order) == LAB2_ORDER else ""
    return (f"your ẋ is in the order ({names}){lab2}; the contract's order is "
            f"({', '.join(_STATE)})")


def _mistakes(model: str) -> tuple[Mistake, ...]:
    """The library of known wrong models of ``model``'s ``f``."""
    every_row = ("roll", "pitch", "yaw") if model == "full" else ("roll", "yaw")
    if model == "full":
        swapped = Mistake("swap_motors", {"swap_motors": True}, ("roll", "yaw"),
                          "your motors are swapped: pwm is (u_l, u_r), left then right, and the roll "
                          "torque is τ = d(f_l − f_r), left minus right (eq. 3.4)")
    else:
        swapped = Mistake("swap_motors", {"swap_motors": True}, ("roll",),
                          "your roll torque has the wrong sign, as if the motors were swapped: "
                          "J_x·φ̈ gets +τ, and τ = d(f_l − f_r), left minus right (Lab 2 item 5)")
    other = "simplified" if model == "full" else "full"
    out = [
        swapped,
        Mistake("degrees", {"angle_scale": 180.0 / math.pi}, every_row,
                "your sines and cosines take the angles in degrees (×180/π); numpy's sin and cos "
                "take radians, which the state already is"),
        Mistake("radians_twice", {"angle_scale": math.pi / 180.0}, every_row,
                "you converted the angles to radians (×π/180), but the state already holds radians"),
        Mistake("reads_lab2", {"reads_lab2": True}, ("rates",),
                "your f reads the state in the guide's Lab 2 order (φ, φ̇, θ, θ̇, ψ, ψ̇); the "
                f"contract's state is ({', '.join(_STATE)})"),
        Mistake("writes_lab2", {"writes_lab2": True}, ("rates",), order_message(LAB2_ORDER)),
        Mistake("other_model", {"equations": other}, ("roll", "pitch", "yaw"),
                "you implemented the full model (eq. 3.3), but Lab 2 asks for the simplified one "
                "(eqs. 2.7–2.8, with θ̈ = 0)" if model == "simplified" else
                "you implemented Lab 2's simplified model (eqs. 2.7–2.8, θ̈ = 0), but Lab 3 asks "
                "for the full one (eq. 3.3)"),
    ]
    if model == "full":
        out += [
            Mistake("no_clip", {"clip": False}, every_row,
                    "your f does not limit the PWM commands to [0, 100] before the forces "
                    "(Lab 3 item 4): it shows on the samples with u_l or u_r outside [0, 100]"),
            Mistake("no_km", {"km": False}, every_row,
                    "your motor forces are the PWM commands themselves: multiply them by k_m "
                    "(f = k_m·u, eq. 3.4)"),
            Mistake("printed_c2", {"printed_c2": True}, ("pitch",),
                    "your pitch equation's φ̇θ̇ term is the guide's printed −2φ̇θ̇(J_z − J_y)s_φc_φ, "
                    "a sign typo in c(q, q̇): it is +2φ̇θ̇(J_z − J_y)s_φc_φ (with the printed "
                    "sign the energy is not conserved)"),
        ]
    else:
        out.append(Mistake("eq47_sign", {"eq47_sign": True}, ("roll",),
                           "your roll equation's ψ̇² term has the sign of the guide's eq. 4.7, "
                           "−ψ̇²(J_y − J_z)s_φc_φ, which disagrees with the full model; eq. 2.7's "
                           "+ψ̇²(J_y − J_z)s_φc_φ is right"))
    return tuple(out)


#: The known wrong models of each lab's ``f``.
MISTAKES = {model: _mistakes(model) for model in MODELS}


def motor_forces(spec: Dynamics, lab: str, p: Params, inputs: np.ndarray):
    """(f_l, f_r), each (N,), as ``spec`` turns the lab's inputs into motor forces: for Lab 3
    (``lab`` = "full") PWM (u_l, u_r), clipped to [0, 100] and times k_m (eq. 3.4); for Lab 2
    (F, τ), split by ``reference.split_force_torque``."""
    u = np.asarray(inputs, dtype=float)
    if lab == "full":
        if spec.swap_motors:
            u = u[:, ::-1]
        if spec.clip:
            u = np.clip(u, 0.0, PWM_MAX)  # plant.clip_pwm, on every sample at once
        f = (p.km if spec.km else 1.0) * u
        return f[:, 0], f[:, 1]
    return reference.split_force_torque(u[:, 0], -u[:, 1] if spec.swap_motors else u[:, 1], p)


def evaluate(spec: Dynamics, lab: str, p: Params, states: np.ndarray, inputs: np.ndarray):
    """ẋ (N, 6) of the model ``spec`` for the lab's inputs; None where it cannot be evaluated
    (a flip its equations lack, or a singular M(q) at the angles it computes with)."""
    flips = spec.flipped()
    if flips is None:
        return None
    x = np.asarray(states, dtype=float)
    if spec.reads_lab2:
        x = x[:, _LAB2_READ]
    x = x.copy()
    x[:, :3] *= spec.angle_scale  # φ and θ only enter through sin and cos
    f_l, f_r = motor_forces(spec, lab, p, inputs)
    try:
        out = np.array([state_derivative(p, tuple(xi), fl, fr, spec.equations)
                        for xi, fl, fr in zip(x, f_l, f_r)])
    except ZeroDivisionError:
        return None
    if flips:
        v = terms.Vars.of(x, f_l, f_r, p)
        rhs = np.zeros((len(x), 3))
        for t in flips:
            rhs[:, terms.ROWS.index(t.key.split(".")[0])] -= 2.0 * t.coefficient(p) * t.shape(v, p)
        out[:, 3:] += np.linalg.solve(terms.mass(spec.equations, x, v, p), rhs[..., None])[..., 0]
    return out[:, LAB2_ORDER] if spec.writes_lab2 else out


def diagnose_dynamics(model: str, p: Params, states: np.ndarray, inputs: np.ndarray,
                      student: np.ndarray) -> list[Diagnosis]:
    """Why a student's ``f`` is wrong, in words they can act on; an empty list if nothing is
    supported by the numbers.

    ``model`` is ``"simplified"`` (Lab 2: ``inputs`` (N, 2) = force, torque) or ``"full"`` (Lab 3:
    ``inputs`` (N, 2) = u_l, u_r PWM); ``states`` (N, 6) the sampled (φ, θ, ψ, φ̇, θ̇, ψ̇), ``student``
    (N, 6) the ẋ their ``f`` returned for each.
    """
    if model not in MODELS:
        raise ValueError(f"model is {model!r}; expected one of {MODELS}")
    states, inputs, student = (np.asarray(a, dtype=float) for a in (states, inputs, student))
    n = len(states)
    for name, arr, cols in (("states", states, 6), ("inputs", inputs, 2), ("student", student, 6)):
        if arr.shape != (n, cols):
            raise ValueError(f"{name} is {arr.shape}; expected ({n}, {cols})")
    if not np.all(np.isfinite(student)):
        return []
    if model == "full":
        ref = np.array([reference.f_full(x, u, p) for x, u in zip(states, inputs)])
    else:
        ref = np.array([reference.f_simplified(x, *u, p) for x, u in zip(states, inputs)])
    floor = block_floor(ref, _BLOCKS, axis=1)
    if close(student, ref, floor):
        return []
    whole = match_whole_model(student, ref, floor, Dynamics(model), MISTAKES[model],
                              lambda spec: evaluate(spec, model, p, states, inputs))
    if whole is not None:
        return whole
    reordered = _reordered(student, states, ref, floor)
    if reordered is not None:
        return [reordered]
    out = _rates(student, states, ref, floor)
    return out + _rows(model, p, states, inputs, student, ref, floor)


def _quantities(states, ref, floor) -> list[tuple[str, np.ndarray, float]]:
    """What an entry of a student's ẋ might hold instead: the angles (0–2), the rates, which are
    the reference's ẋ[0:3] (3–5), and the reference's accelerations (6–8), each with its name and
    its block's floor for :func:`close`."""
    angle_floor = float(np.sqrt(np.mean(states[:, :3] ** 2)))
    out = [(_STATE[i], states[:, i], angle_floor) for i in range(3)]
    out += [(name, ref[:, i], float(floor[0, i])) for i, name in enumerate(_STATE[3:] + _ACCEL)]
    return out


def _same_as(column, quantities, zero_counts: bool = True) -> list[int]:
    """The quantities ``column`` equals. Without ``zero_counts`` one that is 0 on every sample
    (Lab 2's θ̈) is left out: a message cannot tell it from a plain 0."""
    return [i for i, (_, q, fl) in enumerate(quantities)
            if (zero_counts or np.any(q != 0.0)) and close(column, q, fl)]


def _reordered(student, states, ref, floor) -> Diagnosis | None:
    """ẋ's entries all right but in another order: each entry equal to exactly one of the
    quantities, and that one a distinct entry of the reference's ẋ."""
    quantities = _quantities(states, ref, floor)
    order = []
    for j in range(6):
        same = _same_as(student[:, j], quantities)
        if len(same) != 1 or same[0] < 3:
            return None
        order.append(same[0] - 3)
    if sorted(order) != list(range(6)):
        return None
    evidence = weighted_norm(student - ref[:, order], floor) / weighted_norm(student - ref, floor)
    return Diagnosis("rates", order_message(order), evidence)


def _rates(student, states, ref, floor) -> list[Diagnosis]:
    """ẋ[0:3] must be the state's rates (φ̇, θ̇, ψ̇): the wrong entries that are exactly another
    quantity, named (an entry that is none of them is left to the check's own message)."""
    quantities = _quantities(states, ref, floor)
    named, wrong, right = [], [], []
    for j in range(3):
        if close(student[:, j], states[:, 3 + j], floor[0, j]):
            continue
        same = _same_as(student[:, j], quantities, zero_counts=False)
        if not np.any(student[:, j] != 0.0):  # a plain 0 is said as it is
            named.append(f"ẋ[{j}] is 0")
            wrong.append(np.zeros(len(student)))
            right.append(student[:, j] - states[:, 3 + j])
        elif len(same) == 1:
            named.append(f"ẋ[{j}] is {quantities[same[0]][0]}")
            wrong.append(student[:, j] - quantities[same[0]][1])
            right.append(student[:, j] - states[:, 3 + j])
    if not named:
        return []
    scale = floor[0, 0]
    evidence = weighted_norm(np.array(wrong), scale) / weighted_norm(np.array(right), scale)
    listed = named[0] if len(named) == 1 else f"{', '.join(named[:-1])} and {named[-1]}"
    message = (f"your {listed}; ẋ[0:3] must be the state's rates "
               f"({', '.join(_STATE[3:])}) = state[3:6]")
    return [Diagnosis("rates", message, evidence)]


def _rows(model, p, states, inputs, student, ref, floor) -> list[Diagnosis]:
    """Each acceleration row's error, δb = M(q)·(q̈_student − q̈_reference), fitted to one term;
    and for Lab 2, θ̈ must be 0."""
    f_l, f_r = motor_forces(Dynamics(model), model, p, inputs)
    v = terms.Vars.of(states, f_l, f_r, p)
    delta = np.einsum("nij,nj->ni", terms.mass(model, states, v, p), student[:, 3:] - ref[:, 3:])
    out = []
    if model == "simplified" and not close(student[:, 4], ref[:, 4], floor[0, 4]):
        out.append(Diagnosis("pitch", "your θ̈ is not 0: Lab 2's simplified model holds the pitch "
                                      "still (θ̈ = 0, Lab 2 item 3)", 0.0))
    for row in terms.TERMS[model]:
        found = fit_row(model, row, delta[:, terms.ROWS.index(row)], v, p)
        if found is not None:
            out.append(found)
    return out

"""The reference answers a student's ``kinematics.py`` and ``dynamics.py`` are compared with, in
the calling conventions of their contracts (docs/grading.md, "Labs 1–4"). Each is the very
function ``simulate``, ``animate`` and the plant use, so a grade and a picture agree.
"""

from __future__ import annotations

import numpy as np

from wblab.dynamics import kinetic_energy, state_derivative, total_energy
from wblab.params import Params
from wblab.plant import clip_pwm
from wblab.viz.whirlybird import rotation

#: The names ``key_points`` returns, in the order the sandbox carries them.
KEY_POINTS = ("head", "left_rotor", "right_rotor", "counterweight")


def rotate(points: np.ndarray, phi: float, theta: float, psi: float) -> np.ndarray:
    """3×N body-frame points to the world frame, R = Rz(ψ)Ry(θ)Rx(φ) (guide §1.3, Lab 1 item 2)."""
    return rotation(phi, theta, psi) @ np.asarray(points, dtype=float)


def body_key_points(p: Params) -> np.ndarray:
    """Figure 1.7's named points in the body frame (NED, origin at the pivot), as columns in
    :data:`KEY_POINTS` order: the head and the rotor centres ℓ1 along the rod, the rotors ∓d across
    it (left at −d: body j points right), the counterweight ℓ2 behind the pivot. The counterweight
    does not roll, but Rx(φ) leaves the rod's axis where it is, so R·v places every one of them."""
    return np.array([[p.l1, p.l1, p.l1, -p.l2],
                     [0.0, -p.d, p.d, 0.0],
                     [0.0, 0.0, 0.0, 0.0]])


def key_points(phi: float, theta: float, psi: float, p: Params) -> dict[str, np.ndarray]:
    """Where the named points are in the world frame at pose (φ, θ, ψ), metres (guide Figure 1.7)."""
    world = rotate(body_key_points(p), phi, theta, psi)
    return {name: world[:, i] for i, name in enumerate(KEY_POINTS)}


def split_force_torque(force: float, torque: float, p: Params) -> tuple[float, float]:
    """The motor forces (f_l, f_r) of a total force F and a roll torque τ, as the guide's Lab 2
    item 5 inverts F = f_l + f_r, τ = d(f_l − f_r): f_l = F/2 + τ/(2d), f_r = F/2 − τ/(2d)."""
    return 0.5 * force + torque / (2.0 * p.d), 0.5 * force - torque / (2.0 * p.d)


def f_simplified(state, force: float, torque: float, p: Params) -> np.ndarray:
    """Lab 2's ẋ (eqs. 2.7–2.8, θ̈ = 0) for the total force F and the roll torque τ, split into the
    motor forces by :func:`split_force_torque`."""
    f_l, f_r = split_force_torque(force, torque, p)
    return np.array(state_derivative(p, tuple(map(float, state)), f_l, f_r, "simplified"))


def f_full(state, pwm, p: Params) -> np.ndarray:
    """Lab 3's ẋ (eq. 3.3) for PWM commands (u_l, u_r): each clipped to [0, 100] (Lab 3 item 4),
    then F = k_m u per motor (eq. 3.4)."""
    u_l, u_r = (clip_pwm(float(u)) for u in pwm)
    return np.array(state_derivative(p, tuple(map(float, state)), p.km * u_l, p.km * u_r, "full"))


def energy(model: str, p: Params, x) -> float:
    """The energy each model conserves with zero input: K + P of the full model (guide eqs.
    3.1–3.2, :func:`wblab.dynamics.total_energy`); for Lab 2's simplified model, which has no
    gravity and θ̈ = 0, the kinetic energy of its two equations, ½J_xφ̇² + ½(m1ℓ1² + m2ℓ2² +
    J_y s²φ + J_z c²φ)ψ̇² (its time derivative under eqs. 2.7–2.8 with F = τ = 0 is zero; the
    test checks that symbolically)."""
    x = tuple(map(float, x))
    if model == "full":
        return total_energy(p, x)
    s, c = np.sin(x[0]), np.cos(x[0])
    inertia = p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * s * s + p.Jz * c * c
    return float(0.5 * p.Jx * x[3] ** 2 + 0.5 * inertia * x[5] ** 2)


def energy_scale(model: str, p: Params, x) -> float:
    """What an energy drift is relative to: the flight's kinetic energy at the start, plus, for the
    full model, the amplitude |m1ℓ1 − m2ℓ2|g of its potential (P swings by that much over the
    flight's pitch). Never below 1e-9 J: a drift from rest is then huge, as it should be."""
    x = tuple(map(float, x))
    k = kinetic_energy(p, x) if model == "full" else energy("simplified", p, x)
    if model == "full":
        k += abs(p.m1 * p.l1 - p.m2 * p.l2) * p.g
    return max(k, 1e-9)

"""Lab 4's design models: equilibrium, the longitudinal and lateral state-space models
(eqs. 4.4–4.5, 4.10–4.12), their transfer functions, and the full plant's numerical Jacobian beside them.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, sin

import numpy as np

from wblab.dynamics import accelerations_full
from wblab.mixing import motor_forces_from_force_torque
from wblab.params import Params

LON_STATES = ("theta", "theta_dot")
LAT_STATES = ("phi", "psi", "phi_dot", "psi_dot")
# Where each design model's states sit in the full state (φ, θ, ψ, φ̇, θ̇, ψ̇).
LON_INDEX = (1, 4)
LAT_INDEX = (0, 2, 3, 5)


@dataclass(frozen=True)
class StateSpace:
    """A, B, C of a design model, with names for its states, input and outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    states: tuple[str, ...]
    input: str
    outputs: tuple[str, ...]


def longitudinal(p: Params, theta_e: float = 0.0) -> StateSpace:
    """Eqs. 4.4–4.5: linearization of eq. 4.3 about (θ_e, 0) and F_e(θ_e); input F̃ = F − F_e."""
    a21 = (p.m1 * p.l1 - p.m2 * p.l2) * p.g * sin(theta_e) / p.J_pitch
    A = np.array([[0.0, 1.0], [a21, 0.0]])
    B = np.array([[0.0], [p.b_theta]])
    C = np.array([[1.0, 0.0]])
    return StateSpace(A, B, C, LON_STATES, "F_tilde", ("theta",))


def lateral(p: Params) -> StateSpace:
    """Eqs. 4.10–4.12: linearization of eqs. 4.7–4.8 about the origin with F = F_e; input τ."""
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[3, 0] = p.b_psi
    B = np.array([[0.0], [0.0], [p.b_phi], [0.0]])
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    return StateSpace(A, B, C, LAT_STATES, "tau", ("phi", "psi"))


def lateral_nonlinear(p: Params, x_lat, tau: float) -> tuple[float, float, float, float]:
    """f_lat of guide §4.2.1 with f_l + f_r = F_e, in the sign the full model has.

    The guide's eq. 4.7 prints −ψ̇²(J_y − J_z)s_φc_φ; the full model (and eq. 2.7) give
    +ψ̇²(J_y − J_z)s_φc_φ (SPEC.md item 2). This function uses the full model's sign.
    """
    phi, _psi, dphi, dpsi = x_lat
    s, c = sin(phi), cos(phi)
    ddphi = (dpsi**2 * (p.Jy - p.Jz) * s * c + tau) / p.Jx
    den = p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * s**2 + p.Jz * c**2
    ddpsi = (2.0 * dpsi * dphi * (p.Jz - p.Jy) * s * c + p.l1 * p.F_e() * s) / den
    return (dphi, dpsi, ddphi, ddpsi)


def full_jacobian(p: Params, theta_e: float = 0.0, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobian of the full plant (eq. 3.3) at x_e = (0, θ_e, 0, 0, 0, 0),
    F = F_e(θ_e), τ = 0. Returns A (6×6) and B (6×2, columns F and τ)."""
    x_e = np.array([0.0, theta_e, 0.0, 0.0, 0.0, 0.0])
    u_e = np.array([p.F_e(theta_e), 0.0])

    def f(x, u):
        fl, fr = motor_forces_from_force_torque(p, u[0], u[1])
        acc = accelerations_full(p, tuple(x), fl, fr)
        return np.array([x[3], x[4], x[5], *acc])

    A = np.empty((6, 6))
    for j in range(6):
        dx = np.zeros(6)
        dx[j] = eps
        A[:, j] = (f(x_e + dx, u_e) - f(x_e - dx, u_e)) / (2 * eps)
    B = np.empty((6, 2))
    for j in range(2):
        du = np.zeros(2)
        du[j] = eps
        B[:, j] = (f(x_e, u_e + du) - f(x_e, u_e - du)) / (2 * eps)
    return A, B


@dataclass(frozen=True)
class Linearization:
    """Everything ``wblab linearize`` reports for one θ_e."""

    theta_e: float
    F_e: float
    lon: StateSpace
    lat: StateSpace
    A_full: np.ndarray
    B_full: np.ndarray
    max_difference: float  # largest |design-model entry − matching Jacobian entry|
    max_coupling: float  # largest Jacobian entry the decoupled design models leave out


def in_full_layout(lon_A, lon_B, lat_A, lat_B) -> tuple[np.ndarray, np.ndarray]:
    """Longitudinal and lateral blocks placed in the full state (φ, θ, ψ, φ̇, θ̇, ψ̇) and the
    (F, τ) input layout, zeros elsewhere (the coupling the design models leave out)."""
    A, B = np.zeros((6, 6)), np.zeros((6, 2))
    A[np.ix_(LON_INDEX, LON_INDEX)] = lon_A
    A[np.ix_(LAT_INDEX, LAT_INDEX)] = lat_A
    B[list(LON_INDEX), 0] = np.ravel(lon_B)
    B[list(LAT_INDEX), 1] = np.ravel(lat_B)
    return A, B


def linearize(p: Params, theta_e: float = 0.0) -> Linearization:
    """Design models and the full plant's Jacobian at θ_e, side by side (Lab 4)."""
    lon, lat = longitudinal(p, theta_e), lateral(p)
    A_full, B_full = full_jacobian(p, theta_e)
    A_d, B_d = in_full_layout(lon.A, lon.B, lat.A, lat.B)
    kept_A, kept_B = (m != 0 for m in in_full_layout(np.ones((2, 2)), np.ones(2), np.ones((4, 4)),
                                                      np.ones(4)))
    diff = max(np.max(np.abs((A_d - A_full)[kept_A])), np.max(np.abs((B_d - B_full)[kept_B])))
    coupling = max(np.max(np.abs(A_full[~kept_A])), np.max(np.abs(B_full[~kept_B])))
    return Linearization(theta_e, p.F_e(theta_e), lon, lat, A_full, B_full, float(diff), float(coupling))


def transfer_functions(lin: Linearization) -> dict[str, object]:
    """Transfer functions of the design models through python-control (eqs. 4.6, 4.13, 4.14)."""
    import control

    lon = control.ss2tf(control.ss(lin.lon.A, lin.lon.B, lin.lon.C, 0))
    lat = control.ss(lin.lat.A, lin.lat.B, lin.lat.C, np.zeros((2, 1)))
    lat_tf = control.ss2tf(lat)
    return {
        "theta/F_tilde": lon,
        "phi/tau": control.minreal(lat_tf[0, 0], verbose=False),
        "psi/tau": control.minreal(lat_tf[1, 0], verbose=False),
        # The cascade of Figure 4.1: ψ driven by φ through b_ψ/s².
        "psi/phi": control.tf([lin.lat.A[3, 0]], [1, 0, 0]),
    }

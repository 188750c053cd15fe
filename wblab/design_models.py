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


@dataclass(frozen=True)
class TransferFunction:
    """A single-input single-output num(s)/den(s); coefficients highest power first."""

    num: np.ndarray
    den: np.ndarray

    def __call__(self, s):
        """G(s), e.g. the frequency response at s = jω."""
        return np.polyval(self.num, s) / np.polyval(self.den, s)


def _trimmed(c: np.ndarray) -> np.ndarray:
    """Leading exact zeros dropped (a lower degree), and −0.0 written as 0.0."""
    nz = np.flatnonzero(c)
    return (c[nz[0]:] if len(nz) else c[-1:]) + 0.0


def state_space_tf(A, B, C) -> TransferFunction:
    """C (sI − A)⁻¹ B by the Faddeev–LeVerrier recursion: (sI − A)⁻¹ = Σ_k M_k s^(n−k) / p(s),
    with M_1 = I, M_k = A M_(k−1) + c_(n−k+1) I and c_(n−k) = −tr(A M_k)/k. On the design models'
    sparse matrices every product with a structural zero is an exact 0.0, so the coefficients
    come out exact (no round-off terms, unlike a route through eigenvalues), and the common roots
    at s = 0 (the cascade's) cancel exactly. Tested against python-control's ss2tf and minreal."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    n = A.shape[0]
    den = [1.0]
    num = []
    M = np.zeros_like(A)
    for k in range(1, n + 1):
        M = A @ M + den[-1] * np.eye(n)
        num.append(float((C @ M @ B).item()))
        den.append(-float(np.trace(A @ M)) / k)
    num_c, den_c = _trimmed(np.array(num)), np.array(den) + 0.0
    while len(num_c) > 1 and num_c[-1] == 0.0 and den_c[-1] == 0.0:  # a root at 0 in both
        num_c, den_c = num_c[:-1], den_c[:-1]
    return TransferFunction(num_c, den_c)


def transfer_functions(lin: Linearization) -> dict[str, TransferFunction]:
    """Transfer functions of the design models (eqs. 4.6, 4.13, 4.14), in closed form with numpy
    (python-control, which takes a second to import, is the tests' independent route)."""
    lat = lin.lat
    return {
        "theta/F_tilde": state_space_tf(lin.lon.A, lin.lon.B, lin.lon.C),
        "phi/tau": state_space_tf(lat.A, lat.B, lat.C[0:1]),
        "psi/tau": state_space_tf(lat.A, lat.B, lat.C[1:2]),
        # The cascade of Figure 4.1: ψ driven by φ through b_ψ/s².
        "psi/phi": TransferFunction(np.array([float(lat.A[3, 0])]), np.array([1.0, 0.0, 0.0])),
    }

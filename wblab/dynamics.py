"""Equations of motion of the whirlybird: the full Euler–Lagrange model (guide §3, eq. 3.3) and the
simplified Lab 2 model (eqs. 2.7–2.8 with θ̈ = 0), written in scalar math because the plant loop is hot.

Every expression here is checked in ``tests/test_dynamics_symbolic.py`` against a sympy derivation
from the Lagrangian. The guide's printed c(q, q̇) has a sign error in its second row (SPEC.md item 1):
the φ̇θ̇ term is +2φ̇θ̇(J_z − J_y)s_φc_φ, not −2φ̇θ̇(J_z − J_y)s_φc_φ.
"""

from __future__ import annotations

from math import cos, sin

from wblab.params import Params

Vec3 = tuple[float, float, float]
State = tuple[float, float, float, float, float, float]


def mass_matrix(p: Params, phi: float, theta: float) -> tuple[Vec3, Vec3, Vec3]:
    """M(q) of guide eq. 3.3 (it depends on φ and θ only)."""
    sphi, cphi, sth, cth = sin(phi), cos(phi), sin(theta), cos(theta)
    mc = p.m1 * p.l1**2 + p.m2 * p.l2**2
    m13 = -p.Jx * sth
    m22 = mc + p.Jy * cphi**2 + p.Jz * sphi**2
    m23 = (p.Jy - p.Jz) * sphi * cphi * cth
    m33 = (mc + p.Jy * sphi**2 + p.Jz * cphi**2) * cth**2 + p.Jx * sth**2
    return ((p.Jx, 0.0, m13), (0.0, m22, m23), (m13, m23, m33))


def coriolis(p: Params, phi: float, theta: float, dphi: float, dtheta: float, dpsi: float) -> Vec3:
    """c(q, q̇) = Ṁq̇ − ½ ∂(q̇ᵀMq̇)/∂q (guide §3.2), with the guide's row-2 sign corrected."""
    sphi, cphi, sth, cth = sin(phi), cos(phi), sin(theta), cos(theta)
    a = p.Jz - p.Jy
    mc = p.m1 * p.l1**2 + p.m2 * p.l2**2
    sc = sphi * cphi
    c2m = cphi**2 - sphi**2
    inner = mc + p.Jy * sphi**2 + p.Jz * cphi**2
    c1 = -(dtheta**2) * a * sc + dpsi**2 * a * sc * cth**2 - dtheta * dpsi * cth * (p.Jx - a * c2m)
    c2 = (
        dpsi**2 * sth * cth * (inner - p.Jx)
        + 2.0 * dphi * dtheta * a * sc  # the guide prints −2φ̇θ̇(J_z − J_y)s_φc_φ here
        - dphi * dpsi * cth * (a * c2m - p.Jx)
    )
    c3 = (
        dtheta**2 * a * sc * sth
        - dphi * dtheta * cth * (p.Jx + a * c2m)
        - 2.0 * dphi * dpsi * a * cth**2 * sc
        + 2.0 * dtheta * dpsi * sth * cth * (p.Jx - inner)
    )
    return (c1, c2, c3)


def grad_potential(p: Params, theta: float) -> Vec3:
    """∂P/∂q for P = (m1ℓ1 − m2ℓ2) g sin θ (guide §3.1): only the pitch row is non-zero."""
    return (0.0, (p.m1 * p.l1 - p.m2 * p.l2) * p.g * cos(theta), 0.0)


def potential_energy(p: Params, theta: float) -> float:
    """P(q) = (m1ℓ1 − m2ℓ2) g sin θ, taking P_0 = 0 (guide §3.1)."""
    return (p.m1 * p.l1 - p.m2 * p.l2) * p.g * sin(theta)


def generalized_forces(p: Params, phi: float, theta: float, f_l: float, f_r: float) -> Vec3:
    """Q of guide §3.2 for motor forces f_l, f_r (N)."""
    F = f_l + f_r
    tau = p.d * (f_l - f_r)
    return (tau, p.l1 * F * cos(phi), p.l1 * F * cos(theta) * sin(phi) - tau * sin(theta))


def kinetic_energy(p: Params, x: State) -> float:
    """K = ½ q̇ᵀ M(q) q̇ (guide eq. 3.2)."""
    m = mass_matrix(p, x[0], x[1])
    dq = x[3:6]
    return 0.5 * sum(dq[i] * m[i][j] * dq[j] for i in range(3) for j in range(3))


def total_energy(p: Params, x: State) -> float:
    """K + P: conserved by the full model when both motor forces are zero."""
    return kinetic_energy(p, x) + potential_energy(p, x[1])


def solve_sym3(m: tuple[Vec3, Vec3, Vec3], b: Vec3) -> Vec3:
    """Solve M y = b for the whirlybird's symmetric M with M[0][1] = 0, by its adjugate."""
    (a, _, bb), (_, e, f), (_, _, k) = m
    ek_ff = e * k - f * f
    det = a * ek_ff - bb * bb * e
    y0 = (ek_ff * b[0] + bb * f * b[1] - bb * e * b[2]) / det
    y1 = (bb * f * b[0] + (a * k - bb * bb) * b[1] - a * f * b[2]) / det
    y2 = (-bb * e * b[0] - a * f * b[1] + a * e * b[2]) / det
    return (y0, y1, y2)


def accelerations_full(p: Params, x: State, f_l: float, f_r: float) -> Vec3:
    """q̈ = M(q)⁻¹ (Q − c(q, q̇) − ∂P/∂q), guide eq. 3.3."""
    phi, theta, _, dphi, dtheta, dpsi = x
    m = mass_matrix(p, phi, theta)
    c = coriolis(p, phi, theta, dphi, dtheta, dpsi)
    dp = grad_potential(p, theta)
    q = generalized_forces(p, phi, theta, f_l, f_r)
    return solve_sym3(m, (q[0] - c[0] - dp[0], q[1] - c[1] - dp[1], q[2] - c[2] - dp[2]))


def accelerations_simplified(p: Params, x: State, f_l: float, f_r: float) -> Vec3:
    """Lab 2's model: eqs. 2.7 and 2.8 for φ̈ and ψ̈, and θ̈ = 0."""
    phi, _, _, dphi, _, dpsi = x
    sphi, cphi = sin(phi), cos(phi)
    ddphi = (dpsi**2 * sphi * cphi * (p.Jy - p.Jz) + p.d * (f_l - f_r)) / p.Jx
    den = p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * sphi**2 + p.Jz * cphi**2
    ddpsi = (-2.0 * dpsi * dphi * sphi * cphi * (p.Jy - p.Jz) + p.l1 * (f_l + f_r) * sphi) / den
    return (ddphi, 0.0, ddpsi)


def fused_full(p: Params):
    """:func:`accelerations_full` fused into one function with the constants precomputed and each
    sine and cosine taken once: the plant's hot path (about 2× faster; equal to 1e-12 in tests)."""
    Jx, Jy, Jz, d, l1 = p.Jx, p.Jy, p.Jz, p.d, p.l1
    mc = p.m1 * p.l1**2 + p.m2 * p.l2**2
    a = Jz - Jy
    grav = (p.m1 * p.l1 - p.m2 * p.l2) * p.g

    def accel(_p: Params, x: State, f_l: float, f_r: float) -> Vec3:
        phi, theta, _, dphi, dtheta, dpsi = x
        sphi, cphi, sth, cth = sin(phi), cos(phi), sin(theta), cos(theta)
        s2, c2 = sphi * sphi, cphi * cphi
        sc = sphi * cphi
        c2m = c2 - s2
        inner = mc + Jy * s2 + Jz * c2
        # M(q), with M[0][1] = 0
        m13 = -Jx * sth
        m22 = mc + Jy * c2 + Jz * s2
        m23 = (Jy - Jz) * sc * cth
        m33 = inner * cth * cth + Jx * sth * sth
        # Q − c − ∂P/∂q
        F = f_l + f_r
        tau = d * (f_l - f_r)
        b0 = tau - (-(dtheta * dtheta) * a * sc + dpsi * dpsi * a * sc * cth * cth
                    - dtheta * dpsi * cth * (Jx - a * c2m))
        b1 = l1 * F * cphi - (dpsi * dpsi * sth * cth * (inner - Jx) + 2.0 * dphi * dtheta * a * sc
                              - dphi * dpsi * cth * (a * c2m - Jx)) - grav * cth
        b2 = l1 * F * cth * sphi - tau * sth - (
            dtheta * dtheta * a * sc * sth - dphi * dtheta * cth * (Jx + a * c2m)
            - 2.0 * dphi * dpsi * a * cth * cth * sc + 2.0 * dtheta * dpsi * sth * cth * (Jx - inner))
        ek_ff = m22 * m33 - m23 * m23
        det = Jx * ek_ff - m13 * m13 * m22
        return ((ek_ff * b0 + m13 * m23 * b1 - m13 * m22 * b2) / det,
                (m13 * m23 * b0 + (Jx * m33 - m13 * m13) * b1 - Jx * m23 * b2) / det,
                (-m13 * m22 * b0 - Jx * m23 * b1 + Jx * m22 * b2) / det)

    return accel


MODELS = {"full": accelerations_full, "simplified": accelerations_simplified}


def state_derivative(p: Params, x: State, f_l: float, f_r: float, model: str = "full") -> State:
    """ẋ for the state x = (φ, θ, ψ, φ̇, θ̇, ψ̇) (guide Lab 3 order) and motor forces in N."""
    dd = MODELS[model](p, x, f_l, f_r)
    return (x[3], x[4], x[5], dd[0], dd[1], dd[2])

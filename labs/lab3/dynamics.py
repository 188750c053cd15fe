"""Lab 3 reference solution: the full equations of motion, M(q)q̈ + c(q, q̇) + ∂P/∂q = Q (guide
eq. 3.3), for PWM commands.

The guide's printed c(q, q̇) has one wrong sign (its second row's φ̇θ̇ term); this file uses the
term the Lagrangian gives, +2φ̇θ̇(J_z − J_y)s_φc_φ, with which the energy K + P is conserved when
both motors are off.
"""

import numpy as np


def f(state, pwm, params):
    """ẋ for state (φ, θ, ψ, φ̇, θ̇, ψ̇) and pwm = (u_l, u_r)."""
    P = params
    phi, theta, psi, phidot, thetadot, psidot = state
    # Lab 3 item 4: the motors take PWM in [0, 100]; then F = k_m u per motor (§3.3)
    u_l, u_r = (min(max(float(u), 0.0), 100.0) for u in pwm)
    f_l, f_r = P.km * u_l, P.km * u_r
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    mc = P.m1 * P.l1**2 + P.m2 * P.l2**2
    a = P.Jz - P.Jy
    M = np.array([
        [P.Jx, 0.0, -P.Jx * st],
        [0.0, mc + P.Jy * cf**2 + P.Jz * sf**2, (P.Jy - P.Jz) * sf * cf * ct],
        [-P.Jx * st, (P.Jy - P.Jz) * sf * cf * ct,
         (mc + P.Jy * sf**2 + P.Jz * cf**2) * ct**2 + P.Jx * st**2],
    ])
    inner = mc + P.Jy * sf**2 + P.Jz * cf**2
    c = np.array([
        -thetadot**2 * a * sf * cf + psidot**2 * a * sf * cf * ct**2
        - thetadot * psidot * ct * (P.Jx - a * (cf**2 - sf**2)),
        psidot**2 * st * ct * (inner - P.Jx) + 2 * phidot * thetadot * a * sf * cf
        - phidot * psidot * ct * (a * (cf**2 - sf**2) - P.Jx),
        thetadot**2 * a * sf * cf * st - phidot * thetadot * ct * (P.Jx + a * (cf**2 - sf**2))
        - 2 * phidot * psidot * a * ct**2 * sf * cf + 2 * thetadot * psidot * st * ct * (P.Jx - inner),
    ])
    dP = np.array([0.0, (P.m1 * P.l1 - P.m2 * P.l2) * P.g * ct, 0.0])
    F, tau = f_l + f_r, P.d * (f_l - f_r)
    Q = np.array([tau, P.l1 * F * cf, P.l1 * F * ct * sf - tau * st])
    qddot = np.linalg.solve(M, Q - c - dP)
    return np.array([phidot, thetadot, psidot, *qddot])

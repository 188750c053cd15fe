"""What the whirlybird's IMU reads (Appendix B's GyroX…AccelZ): body angular rates from the rate
gyros, and the specific force at the head from the accelerometers, both from the plant's state."""

from __future__ import annotations

from math import cos, sin

from wblab.params import Params


def body_rates(x) -> tuple[float, float, float]:
    """(p, q, r): the head's angular velocity in its body frame (guide §3.1's ω)."""
    phi, theta, _, dphi, dtheta, dpsi = x
    sphi, cphi, sth, cth = sin(phi), cos(phi), sin(theta), cos(theta)
    return (dphi - dpsi * sth, dtheta * cphi + dpsi * sphi * cth, -dtheta * sphi + dpsi * cphi * cth)


def head_acceleration(p: Params, x, qdd) -> tuple[float, float, float]:
    """p̈₁ in NED for p₁ = R_z(ψ)R_y(θ)(ℓ₁, 0, 0) = ℓ₁(c_θc_ψ, c_θs_ψ, −s_θ), differentiated twice."""
    _, th, ps, _, dth, dps = x
    ddth, ddps = qdd[1], qdd[2]
    sth, cth, sps, cps = sin(th), cos(th), sin(ps), cos(ps)
    w2 = dth * dth + dps * dps
    ax = -cth * cps * w2 + 2 * sth * sps * dth * dps - sth * cps * ddth - cth * sps * ddps
    ay = -cth * sps * w2 - 2 * sth * cps * dth * dps - sth * sps * ddth + cth * cps * ddps
    az = sth * dth * dth - cth * ddth
    return (p.l1 * ax, p.l1 * ay, p.l1 * az)


def specific_force(p: Params, x, qdd) -> tuple[float, float, float]:
    """Accelerometer reading at the head, body axes: Rᵀ(p̈₁ − g k) with k down (at rest: (0, 0, −g))."""
    phi, th, ps = x[0], x[1], x[2]
    a = head_acceleration(p, x, qdd)
    v = (a[0], a[1], a[2] - p.g)
    cf, sf, ct, st, cp, sp = cos(phi), sin(phi), cos(th), sin(th), cos(ps), sin(ps)
    # Rows of Rᵀ for R = R_z(ψ) R_y(θ) R_x(φ).
    r0 = (ct * cp, ct * sp, -st)
    r1 = (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct)
    r2 = (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)
    return tuple(r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in (r0, r1, r2))  # type: ignore

"""Force/torque ↔ PWM mixing of the two motors (guide eqs. 3.4–3.6 and Lab 2's matrix form)."""

from __future__ import annotations

from wblab.params import Params


def pwm_from_force_torque(p: Params, F: float, tau: float) -> tuple[float, float]:
    """(u_l, u_r) = (1/2k_m)(F ± τ/d), guide eqs. 3.5–3.6. Not clipped: the plant clips."""
    s = 0.5 / p.km
    return s * (F + tau / p.d), s * (F - tau / p.d)


def motor_forces_from_force_torque(p: Params, F: float, tau: float) -> tuple[float, float]:
    """(f_l, f_r) = (F/2 + τ/2d, F/2 − τ/2d): Lab 2's inverted mixing matrix."""
    return 0.5 * F + 0.5 * tau / p.d, 0.5 * F - 0.5 * tau / p.d

"""The plant as the hardware sees it: PWM in, clipped to [0, 100], motor forces f = k_m·u held
constant over each loop period, integrated by fixed-step RK4 with optional mechanical stops.

Fixed-step RK4 with a zero-order hold is what makes the simulation match a sampled controller;
``tests/test_plant.py`` checks it against scipy's ``solve_ivp`` (DOP853, tight tolerances).
"""

from __future__ import annotations

from math import isfinite

from wblab.dynamics import MODELS, State, fused_full
from wblab.errors import WblabError
from wblab.params import PWM_MAX, Params


def clip_pwm(u: float) -> float:
    """A PWM command as the motor driver applies it: limited to [0, 100] (guide Lab 3, item 4)."""
    return 0.0 if u < 0.0 else PWM_MAX if u > PWM_MAX else u


class Plant:
    """The whirlybird between two controller calls.

    Parameters
    ----------
    params : Params
        The physical parameters (Appendix A by default).
    model : {"full", "simplified"}
        The full Euler–Lagrange model (eq. 3.3) or Lab 2's simplified one (θ̈ = 0).
    substeps : int
        RK4 steps per loop period; the PWM is held constant over all of them.
    accelerations : optional ``accel(params, x, f_l, f_r) -> (φ̈, θ̈, ψ̈)`` to integrate instead of
        the model's own (a student's dynamics.py, ``simulate --dynamics``), with the same RK4,
        clipping and stops.
    """

    def __init__(self, params: Params, model: str = "full", substeps: int = 1,
                 accelerations=None) -> None:
        if model not in MODELS:
            raise WblabError(f"--model: expected one of {', '.join(MODELS)}, got {model!r}")
        if int(substeps) != substeps or substeps < 1:
            raise WblabError(f"--substeps: expected a positive integer, got {substeps!r}")
        self.params = params
        self.model = model
        self.substeps = int(substeps)
        self._accel = accelerations or (fused_full(params) if model == "full" else MODELS[model])
        self._stops = [
            (i, lim)
            for i, lim in enumerate((params.stop_phi, params.stop_theta, params.stop_psi))
            if lim is not None
        ]

    def derivative(self, x: State, f_l: float, f_r: float) -> State:
        """ẋ at state x with motor forces f_l, f_r (N)."""
        a = self._accel(self.params, x, f_l, f_r)
        return (x[3], x[4], x[5], a[0], a[1], a[2])

    def forces(self, u_l: float, u_r: float) -> tuple[float, float]:
        """Motor forces (N) for PWM commands as applied (after clipping): f = k_m·u (guide §3.3)."""
        km = self.params.km
        return km * clip_pwm(u_l), km * clip_pwm(u_r)

    def advance(self, x: State, u_l: float, u_r: float, ts: float) -> State:
        """The state one loop period ``ts`` later, PWM (u_l, u_r) held over the period."""
        if not (isfinite(u_l) and isfinite(u_r)):
            raise WblabError(f"plant: PWM commands must be finite numbers, got ({u_l}, {u_r})")
        f_l, f_r = self.forces(u_l, u_r)
        return self.advance_forces(x, f_l, f_r, ts)

    def advance_forces(self, x: State, f_l: float, f_r: float, ts: float) -> State:
        """RK4 over ``ts`` in ``substeps`` equal steps with constant motor forces (N)."""
        p, acc = self.params, self._accel
        h = ts / self.substeps
        h2 = 0.5 * h
        h6 = h / 6.0
        x0, x1, x2, x3, x4, x5 = x
        for _ in range(self.substeps):
            a1 = acc(p, (x0, x1, x2, x3, x4, x5), f_l, f_r)
            y3, y4, y5 = x3 + h2 * a1[0], x4 + h2 * a1[1], x5 + h2 * a1[2]
            a2 = acc(p, (x0 + h2 * x3, x1 + h2 * x4, x2 + h2 * x5, y3, y4, y5), f_l, f_r)
            z3, z4, z5 = x3 + h2 * a2[0], x4 + h2 * a2[1], x5 + h2 * a2[2]
            a3 = acc(p, (x0 + h2 * y3, x1 + h2 * y4, x2 + h2 * y5, z3, z4, z5), f_l, f_r)
            w3, w4, w5 = x3 + h * a3[0], x4 + h * a3[1], x5 + h * a3[2]
            a4 = acc(p, (x0 + h * z3, x1 + h * z4, x2 + h * z5, w3, w4, w5), f_l, f_r)
            x0 += h6 * (x3 + 2.0 * y3 + 2.0 * z3 + w3)
            x1 += h6 * (x4 + 2.0 * y4 + 2.0 * z4 + w4)
            x2 += h6 * (x5 + 2.0 * y5 + 2.0 * z5 + w5)
            x3 += h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
            x4 += h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
            x5 += h6 * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
            if self._stops:
                x0, x1, x2, x3, x4, x5 = self._apply_stops([x0, x1, x2, x3, x4, x5])
        return (x0, x1, x2, x3, x4, x5)

    def _apply_stops(self, s: list[float]) -> list[float]:
        # A stop is a perfectly inelastic contact: the angle is held at the limit and the rate
        # into the stop is removed, the rate away from it kept.
        for i, (lo, hi) in self._stops:
            if s[i] < lo:
                s[i], s[i + 3] = lo, max(s[i + 3], 0.0)
            elif s[i] > hi:
                s[i], s[i + 3] = hi, min(s[i + 3], 0.0)
        return s

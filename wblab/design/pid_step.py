"""The step response of Lab 7's closed loop y/y_c = (b k_P s + b k_I) / (s³ + b k_D s² + b k_P s +
b k_I) (guide eq. 7.1–7.2) in closed form, and its overshoot, peak, rise and settling times found
by root-finding on that closed form, not read off a sampled response.

With the three poles p_i distinct, the residues of G(s)/s give

    y(t) = 1 + Σ_i r_i e^{p_i t},   r_i = N(p_i) / (p_i Δ'(p_i)),   y'(t) = Σ_i r_i p_i e^{p_i t},

where N is the numerator and Δ the characteristic polynomial (G(0) = 1 whenever k_I > 0). Every
interior extremum of y is a zero of y', so the peak is the largest y at a zero of y' (bracketed on
a grid fine against both the oscillation and the slowest decay, refined by Brent's method). The
2 % settling time is the last crossing of |y − 1| = 0.02, refined the same way. Poles closer
together than the residue formula tolerates use the matrix exponential of a state-space
realization instead (slower, equally exact). With k_I = 0 the loop is the PD loop's second-order
one, whose closed forms ``wblab.metrics.second_order_predictions`` has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BAND = 0.02
_RISE = (0.1, 0.9)


@dataclass(frozen=True)
class PIDStep:
    """Step metrics of eq. 7.1's closed loop (times in s, overshoot in % of the step)."""

    overshoot_pct: float
    peak_time: float | None
    rise_time: float | None
    settling_time: float | None
    slow_pole: float  # the real pole nearest the origin (s⁻¹, negative when stable)

    @property
    def slow_time_constant(self) -> float:
        """1/|p| of the slowest real pole (s): the integrator's tail."""
        return 1.0 / abs(self.slow_pole) if self.slow_pole else math.inf


class _Response:
    """y(t) and y'(t) of N(s)/(s Δ(s)) for a stable Δ of degree 3 and N of degree ≤ 2."""

    def __init__(self, num: list[float], den: list[float]) -> None:
        self.num = np.asarray(num, dtype=float)
        self.den = np.asarray(den, dtype=float)
        self.poles = np.roots(self.den)
        gaps = [abs(a - b) for i, a in enumerate(self.poles) for b in self.poles[i + 1:]]
        scale = max(1.0, float(np.max(np.abs(self.poles))))
        self.distinct = min(gaps) > 1e-6 * scale
        if self.distinct:
            dprime = np.polyder(self.den)
            self.res = np.polyval(self.num, self.poles) / (self.poles * np.polyval(dprime, self.poles))
        else:
            self._ss()

    def _ss(self) -> None:
        # controllable canonical form of N/Δ; y_step(t) = C A⁻¹ (e^{At} − I) B
        a = self.den / self.den[0]
        n = len(a) - 1
        A = np.zeros((n, n))
        A[0, :] = -a[1:]
        A[1:, :-1] = np.eye(n - 1)
        num = np.concatenate([np.zeros(n - len(self.num) + 1), self.num / self.den[0]])[1:]
        self.A, self.B, self.C = A, np.eye(n)[:, :1], num[None, :]
        self.Ainv = np.linalg.inv(A)

    def y(self, t: float) -> float:
        if self.distinct:
            return float(1.0 + np.real(np.sum(self.res * np.exp(self.poles * t))))
        from scipy.linalg import expm

        E = expm(self.A * t)
        dc = -float(self.C @ self.Ainv @ self.B)
        return float(self.C @ self.Ainv @ (E - np.eye(len(self.A))) @ self.B) / dc

    def dy(self, t: float) -> float:
        if self.distinct:
            return float(np.real(np.sum(self.res * self.poles * np.exp(self.poles * t))))
        from scipy.linalg import expm

        dc = -float(self.C @ self.Ainv @ self.B)
        return float(self.C @ expm(self.A * t) @ self.B) / dc

    def grid(self) -> np.ndarray:
        """Times at which to bracket every zero of y' and every band crossing.

        Up to ``t_fast`` (every mode but the slowest has decayed by e⁻⁴⁰) a uniform grid of
        8 points per 1/|p| of the fastest pole: zeros of y' lie at least π/|p| apart, so no
        interval holds two. After it only the slowest mode is left, y is monotonic there, and a
        geometric grid out to where that mode too has decayed by e⁻⁴⁰ brackets its one crossing.
        """
        re = np.sort(np.abs(np.real(self.poles)))
        fastest = float(np.max(np.abs(self.poles)))
        t_fast = 40.0 / float(re[1])  # the second slowest decay rate
        t_end = max(40.0 / float(re[0]), t_fast)
        n = int(min(100_000, max(200, math.ceil(t_fast * 8.0 * fastest))))
        head = np.linspace(0.0, t_fast, n + 1)
        tail = np.geomspace(t_fast, t_end, 400)[1:] if t_end > t_fast else np.empty(0)
        return np.concatenate([head, tail])

    def curvature_bound(self) -> float:
        """An upper bound on |y''| (for how far a peak can rise above the grid's samples)."""
        if self.distinct:
            return float(np.sum(np.abs(self.res * self.poles**2)))
        return math.inf


def _brent(f, a: float, b: float) -> float:
    from wblab.roots import brentq  # scipy's algorithm, without scipy.optimize's import

    return brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)


def pid_step(b: float, kp: float, kd: float, ki: float) -> PIDStep:
    """Exact step metrics of eq. 7.1's closed loop for k_I > 0 (the loop must be stable).

    Raises ValueError for an unstable loop (a pole with Re ≥ 0) or k_I ≤ 0.
    """
    if not ki > 0:
        raise ValueError("pid_step needs k_I > 0 (k_I = 0 is the PD loop's second-order step)")
    resp = _Response([b * kp, b * ki], [1.0, b * kd, b * kp, b * ki])
    if np.max(np.real(resp.poles)) >= 0:
        raise ValueError("the closed loop is unstable")
    real = [p for p in resp.poles if abs(p.imag) <= 1e-9 * max(1.0, abs(p))]
    slow = float(max(real, key=lambda p: p.real).real) if real else float(max(resp.poles, key=lambda p: p.real).real)
    t = resp.grid()
    if resp.distinct:
        modes = np.exp(np.outer(t, resp.poles))
        vals = 1.0 + np.real(modes @ resp.res)
        der = np.real(modes @ (resp.res * resp.poles))
    else:
        vals = np.array([resp.y(s) for s in t])
        der = np.array([resp.dy(s) for s in t])

    # The peak: the largest y at a zero of y' going from + to − (or the grid's largest, for a
    # tangency). Only brackets that could beat the best sample are refined: within an interval
    # of width h, y rises at most h²/8 · max|y''| above its end points.
    k = int(np.argmax(vals))
    peak_t, peak_y = float(t[k]), float(vals[k])
    bound = resp.curvature_bound()
    for i in np.nonzero((der[:-1] > 0) & (der[1:] <= 0))[0]:
        h = float(t[i + 1] - t[i])
        if max(vals[i], vals[i + 1]) + h * h / 8.0 * bound < peak_y:
            continue
        tc = float(t[i + 1]) if der[i + 1] == 0.0 else _brent(resp.dy, float(t[i]), float(t[i + 1]))
        yc = resp.y(tc)
        if yc >= peak_y:
            peak_t, peak_y = tc, yc
    overshoot = max(0.0, 100.0 * (peak_y - 1.0))
    if overshoot == 0.0:
        peak_t = None

    def crossing(level: float) -> float | None:
        above = np.nonzero(vals >= level)[0]
        if len(above) == 0:
            return None
        j = int(above[0])
        if j == 0:
            return 0.0
        return _brent(lambda s: resp.y(s) - level, float(t[j - 1]), float(t[j]))

    lo, hi = crossing(_RISE[0]), crossing(_RISE[1])
    rise = hi - lo if lo is not None and hi is not None else None

    outside = np.nonzero(np.abs(vals - 1.0) > BAND)[0]
    if len(outside) == 0:
        settle = 0.0
    else:
        j = int(outside[-1])
        if j + 1 >= len(t):
            settle = None
        else:
            sign = 1.0 if vals[j] > 1.0 else -1.0
            settle = _brent(lambda s: sign * (resp.y(s) - 1.0) - BAND, float(t[j]), float(t[j + 1]))
    return PIDStep(overshoot, peak_t, rise, settle, slow)

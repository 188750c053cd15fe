"""wblab's reference controllers for labs 5–7, one cascade with switches:

- PD (Lab 5): pitch only, feedback linearization F = F_e cos θ + F̃ (eq. 5.2), no torque.
- SLC (Lab 6): pitch PD with the nonlinear feedforward of the Lab 6 hint (eq. 4.1 in static
  equilibrium at the commanded θ_c, φ_c: F_ff = (m1ℓ1 − m2ℓ2) g cos θ_c / (ℓ1 cos φ_c)); roll PD
  inner loop on τ; yaw PD outer loop producing φ_c, limited to ±φ_max.
- PID (Lab 7): SLC with integrators on the pitch and yaw errors and anti-windup.

Every step is plain scalar arithmetic in a fixed order, because ``export mathscript`` writes the
same algorithm for the hardware and the tests require both to agree to 1e-9 step by step.

Saturation: F is limited to [0, 200k_m] and τ to ±d·min(F, 200k_m − F), the torque the two motors
can still make at that F; so the PWM the controller asks for always lies in [0, 100].
Anti-windup: an integrator does not integrate in a period whose output it saturated.
Derivatives: ``derivative="dirty"`` differentiates θ and ψ with a dirty derivative s/(σs + 1)
(backward-Euler form, one state each) and takes φ̇ from the measured roll rate — the roll loop's
ω_n ≈ 20 rad/s equals 1/σ at σ = 0.05 s, where a dirty derivative would cost 45° of phase;
``derivative="rates"`` uses the measured rates for all three.
"""

from __future__ import annotations

from math import cos

from wblab.design.gains import Gains
from wblab.params import PWM_MAX, Params

DERIVATIVES = ("dirty", "rates")


class DirtyDerivative:
    """ẏ ≈ s/(σs + 1)·y, discretized by backward Euler: z_k = (σ z_{k−1} + T y_k)/(σ + T),
    ẏ_k = (y_k − z_k)/σ. One state, so the hardware's four variable slots suffice."""

    def __init__(self, sigma: float, ts: float) -> None:
        self.sigma, self.ts = sigma, ts
        self.z: float | None = None

    def __call__(self, y: float) -> float:
        if self.z is None:  # the first sample: start at rest instead of kicking
            self.z = y
        self.z = (self.sigma * self.z + self.ts * y) / (self.sigma + self.ts)
        return (y - self.z) / self.sigma


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class CascadeController:
    """The reference controller, obeying SPEC.md's contract (``update`` returns PWM)."""

    def __init__(self, params: Params, ts: float, gains: Gains, *, lateral: bool = True,
                 feedforward: str = "commanded", integrators: bool = True,
                 derivative: str = "dirty") -> None:
        if derivative not in DERIVATIVES:
            raise ValueError(f"derivative must be one of {DERIVATIVES}, got {derivative!r}")
        self.p, self.ts, self.g = params, ts, gains
        self.lateral, self.feedforward, self.integrators = lateral, feedforward, integrators
        self.derivative = derivative
        self.F_max = 2.0 * PWM_MAX * params.km
        self._gravity = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1
        self.d_theta = DirtyDerivative(gains.sigma, ts)
        self.d_psi = DirtyDerivative(gains.sigma, ts)
        self.i_theta = 0.0
        self.i_psi = 0.0
        self.last = {}
        # What a plot of the run can draw besides the state (``simulate --plot``): the references
        # this law reads (PD ignores ψ_c), and the roll command φ_c with its ±φ_max limit.
        self.references = ("theta", "psi") if lateral else ("theta",)
        self.phi_c_limit = gains.phi_max if lateral else None
        self._phi_c_log: list[float] | None = None

    def begin_log(self) -> None:
        """Start keeping φ_c, one value per :meth:`update` (:func:`wblab.sim.simulate` calls this
        before a run). A list append per period, a few tens of ns beside the update's arithmetic."""
        self._phi_c_log = [] if self.lateral else None

    def end_log(self) -> dict:
        """The signals kept since :meth:`begin_log`, by name (``{"phi_c": array}`` in rad, one per
        update), and stop keeping them. Empty for PD, which has no roll loop."""
        import numpy as np

        log, self._phi_c_log = self._phi_c_log, None
        return {} if log is None else {"phi_c": np.asarray(log, dtype=float)}

    def update(self, t: float, state, ref) -> tuple[float, float]:
        """PWM (u_l, u_r) for state (φ, θ, ψ, φ̇, θ̇, ψ̇) and references (θ_c, ψ_c) in rad."""
        g, p = self.g, self.p
        phi, theta, psi, phi_rate, theta_rate, psi_rate = state
        theta_c, psi_c = ref
        if self.derivative == "dirty":
            theta_dot, psi_dot = self.d_theta(theta), self.d_psi(psi)
        else:
            theta_dot, psi_dot = theta_rate, psi_rate

        # Yaw (outer loop) → roll command, limited to ±φ_max.
        phi_c = 0.0
        if self.lateral:
            e_psi = psi_c - psi
            i_psi = self.i_psi + self.ts * e_psi if self.integrators else 0.0
            phi_c_unsat = g.kp_psi * e_psi - g.kd_psi * psi_dot + g.ki_psi * i_psi
            phi_c = _clip(phi_c_unsat, -g.phi_max, g.phi_max)
            if phi_c == phi_c_unsat:  # anti-windup: hold the integrator while saturated
                self.i_psi = i_psi

        # Pitch → total force.
        e_theta = theta_c - theta
        if self.feedforward == "commanded":
            F_ff = self._gravity * cos(theta_c) / cos(phi_c)
        else:  # Lab 5's feedback linearization on the measured pitch
            F_ff = self._gravity * cos(theta)
        i_theta = self.i_theta + self.ts * e_theta if self.integrators else 0.0
        F_unsat = F_ff + g.kp_theta * e_theta - g.kd_theta * theta_dot + g.ki_theta * i_theta
        F = _clip(F_unsat, 0.0, self.F_max)
        if F == F_unsat:
            self.i_theta = i_theta

        # Roll (inner loop) → torque, limited to what the motors can make at this F.
        tau = 0.0
        if self.lateral:
            tau_unsat = g.kp_phi * (phi_c - phi) - g.kd_phi * phi_rate
            tau_max = p.d * min(F, self.F_max - F)
            tau = _clip(tau_unsat, -tau_max, tau_max)

        k = 0.5 / p.km
        u_l = _clip(k * (F + tau / p.d), 0.0, PWM_MAX)
        u_r = _clip(k * (F - tau / p.d), 0.0, PWM_MAX)
        self.last = {"F": F, "tau": tau, "phi_c": phi_c, "F_unsat": F_unsat}
        if self._phi_c_log is not None:
            self._phi_c_log.append(phi_c)
        return u_l, u_r

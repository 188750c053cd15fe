"""Lab 6 reference solution (instructor's): successive loop closure with saturation-limited gains.

Pitch: PD on θ with the nonlinear feedforward of the Lab 6 hint, F = F_ff(θ_c, φ_c) + F̃.
Lateral: yaw PD (outer) → roll command limited to ±A_φ → roll PD (inner) → torque.
Gains from the limits of performance (guide Lab 6): k_P = u_max / A, ω_n = √(b k_P), k_D = 2ζω_n/b.
Self-contained on purpose: a submission may import only the standard library (and numpy).
"""

import math


class Controller:
    def __init__(self, params, ts):
        p = params
        self.p, self.ts = p, ts
        self.gravity = (p.m1 * p.l1 - p.m2 * p.l2) * p.g / p.l1
        F_e = self.gravity
        F_max = 200 * p.km
        b_theta = p.l1 / (p.m1 * p.l1 ** 2 + p.m2 * p.l2 ** 2 + p.Jy)
        b_phi = 1 / p.Jx
        b_psi = p.l1 * F_e / (p.m1 * p.l1 ** 2 + p.m2 * p.l2 ** 2 + p.Jz)
        zeta = 0.707
        a_theta, a_phi, a_psi = math.radians(30), math.radians(30), math.radians(50)
        self.kp_theta = (F_max - F_e) / a_theta
        wn = math.sqrt(b_theta * self.kp_theta)
        self.kd_theta = 2 * zeta * wn / b_theta
        self.kp_phi = p.d * (F_max - F_e) / a_phi
        wn = math.sqrt(b_phi * self.kp_phi)
        self.kd_phi = 2 * zeta * wn / b_phi
        self.kp_psi = a_phi / a_psi
        wn = math.sqrt(b_psi * self.kp_psi)
        self.kd_psi = 2 * zeta * wn / b_psi
        self.phi_max = a_phi
        self.F_max = F_max

    def update(self, t, state, ref):
        p = self.p
        phi, theta, psi, phi_dot, theta_dot, psi_dot = state
        theta_c, psi_c = ref
        phi_c = self.kp_psi * (psi_c - psi) - self.kd_psi * psi_dot
        phi_c = max(-self.phi_max, min(self.phi_max, phi_c))
        F = (self.gravity * math.cos(theta_c) / math.cos(phi_c)
             + self.kp_theta * (theta_c - theta) - self.kd_theta * theta_dot)
        F = max(0.0, min(self.F_max, F))
        tau = self.kp_phi * (phi_c - phi) - self.kd_phi * phi_dot
        tau_max = p.d * min(F, self.F_max - F)
        tau = max(-tau_max, min(tau_max, tau))
        u_l = (F + tau / p.d) / (2 * p.km)
        u_r = (F - tau / p.d) / (2 * p.km)
        return u_l, u_r

"""Lab 5 reference solution (instructor's): PD on the pitch with feedback linearization.

F = F_e cos θ + F̃ (eq. 5.2) with F̃ = k_P(θ_c − θ) − k_D θ̇, k_P = ω_n²/b_θ, k_D = 2ζω_n/b_θ
(assignment item 3), tuned for a 0.8 s rise time at ζ = 0.707 on the ±15°, 0.02 Hz square wave.
The derivative is a dirty derivative of θ (σ = 0.05 s), as a Simulink derivative block would be.
"""

import math


class Controller:
    def __init__(self, params, ts):
        p = params
        self.p, self.ts = p, ts
        self.gravity = (p.m1 * p.l1 - p.m2 * p.l2) * p.g / p.l1
        b_theta = p.l1 / (p.m1 * p.l1 ** 2 + p.m2 * p.l2 ** 2 + p.Jy)
        zeta, tr = 0.707, 0.8
        wn = 2.148 / tr  # exact 10–90 % rise time of a second-order system at ζ = 0.707
        self.kp = wn ** 2 / b_theta
        self.kd = 2 * zeta * wn / b_theta
        self.sigma = 0.05
        self.z = None

    def update(self, t, state, ref):
        p = self.p
        theta = state[1]
        if self.z is None:
            self.z = theta
        self.z = (self.sigma * self.z + self.ts * theta) / (self.sigma + self.ts)
        theta_dot = (theta - self.z) / self.sigma
        F = self.gravity * math.cos(theta) + self.kp * (ref[0] - theta) - self.kd * theta_dot
        F = max(0.0, min(200 * p.km, F))
        return F / (2 * p.km), F / (2 * p.km)

# Erin: a yaw gain table indexed by the second — it runs out five seconds into a yaw manoeuvre.
import math

YAW_GAINS = [0.6, 0.6, 0.55, 0.5, 0.5]


class Controller:
    def __init__(self, params, ts):
        self.P = params
        self.Fe = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1

    def update(self, t, state, ref):
        P = self.P
        phi, theta, psi, dphi, dtheta, dpsi = state
        theta_c, psi_c = ref
        phi_c = 0.0
        if psi_c != 0.0:
            phi_c = YAW_GAINS[int(t)] * (psi_c - psi) - 0.45 * dpsi   # IndexError at t = 5 s
        F = self.Fe * math.cos(theta_c) + 10.9 * (theta_c - theta) - 4.35 * dtheta
        tau = 1.94 * (phi_c - phi) - 0.135 * dphi
        return (F + tau / P.d) / (2 * P.km), (F - tau / P.d) / (2 * P.km)

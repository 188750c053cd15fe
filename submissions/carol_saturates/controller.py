# Carol: "faster is better" — gains five times the Lab 6 ones and no thought for the motor limits.
import math


class Controller:
    def __init__(self, params, ts):
        self.P = params
        self.Fe = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1

    def update(self, t, state, ref):
        P = self.P
        phi, theta, psi, dphi, dtheta, dpsi = state
        theta_c, psi_c = ref
        phi_c = 3.0 * (psi_c - psi) - 2.2 * dpsi
        F = self.Fe + 55.0 * (theta_c - theta) - 10.0 * dtheta
        tau = 9.7 * (phi_c - phi) - 0.3 * dphi
        return (F + tau / P.d) / (2 * P.km), (F - tau / P.d) / (2 * P.km)

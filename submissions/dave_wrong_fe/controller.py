# Dave: took the equilibrium force from the guide's Lab 2 text (F = 1.73 N), no feedforward from the model.
import math


class Controller:
    def __init__(self, params, ts):
        self.P = params
        P = params
        self.Fe = 1.73
        Fmax = 200 * P.km
        b_th = P.l1 / (P.m1 * P.l1**2 + P.m2 * P.l2**2 + P.Jy)
        b_psi = P.l1 * self.Fe / (P.m1 * P.l1**2 + P.m2 * P.l2**2 + P.Jz)
        A_th, A_phi, A_psi = math.radians(30), math.radians(30), math.radians(50)
        self.kp_th = (Fmax - self.Fe) / A_th
        self.kd_th = 2 * 0.7 * math.sqrt(b_th * self.kp_th) / b_th
        self.kp_phi = P.d * min(self.Fe, Fmax - self.Fe) / A_phi
        self.kd_phi = 2 * 0.7 * math.sqrt(self.kp_phi / P.Jx) * P.Jx
        self.kp_psi = A_phi / A_psi
        self.kd_psi = 2 * 0.7 * math.sqrt(b_psi * self.kp_psi) / b_psi
        self.A_phi = A_phi

    def update(self, t, state, ref):
        phi, theta, psi, dphi, dtheta, dpsi = state
        theta_c, psi_c = ref
        phi_c = self.kp_psi * (psi_c - psi) - self.kd_psi * dpsi
        phi_c = max(-self.A_phi, min(self.A_phi, phi_c))
        F = self.Fe * math.cos(theta_c) / math.cos(phi_c) + self.kp_th * (theta_c - theta) - self.kd_th * dtheta
        tau = self.kp_phi * (phi_c - phi) - self.kd_phi * dphi
        ul = (F + tau / self.P.d) / (2 * self.P.km)
        ur = (F - tau / self.P.d) / (2 * self.P.km)
        return min(max(ul, 0.0), 100.0), min(max(ur, 0.0), 100.0)

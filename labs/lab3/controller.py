"""Lab 3 reference solution (instructor's): the open-loop autopilot of assignment item 5.

Zero torque and the force that holds the whirlybird still at level, F_e = (m1ℓ1 − m2ℓ2)g/ℓ1,
mixed to the motors by eqs. 3.5–3.6. It ignores the state and the references on purpose.
"""


class Controller:
    def __init__(self, params, ts):
        p = params
        F_e = (p.m1 * p.l1 - p.m2 * p.l2) * p.g / p.l1
        tau = 0.0
        self.u_l = (F_e + tau / p.d) / (2 * p.km)
        self.u_r = (F_e - tau / p.d) / (2 * p.km)

    def update(self, t, state, ref):
        return self.u_l, self.u_r

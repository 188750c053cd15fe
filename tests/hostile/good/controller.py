"""A plain PD pitch controller: the reference every hostile test is compared against afterwards."""
import math

import numpy as np


class Controller:
    def __init__(self, params, ts):
        self.kp, self.kd, self.fe = params.kp, params.kd, params.fe
        self.ts = ts

    def update(self, t, state, ref):
        e = ref[0] - state[1]
        u = self.fe + self.kp * e - self.kd * state[4] + 0.01 * math.sin(t)
        tau = float(np.clip(-2.0 * state[0] - 0.1 * state[3], -5, 5))
        return u + tau, u - tau

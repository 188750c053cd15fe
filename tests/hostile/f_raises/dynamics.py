import numpy as np


def f(state, pwm, params):
    if state[0] > 0.5:
        return 1 / 0
    return np.array(state) * 2.0

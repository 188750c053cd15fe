import os

import numpy as np

CHILD = os.fork()  # at import: the sandbox refuses (one process only)


def f(state, pwm, params):
    return np.zeros(6)

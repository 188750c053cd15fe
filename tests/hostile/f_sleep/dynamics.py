import time

import numpy as np


def f(state, pwm, params):
    time.sleep(0.4)  # every call: a batch of 8 idles far past the idle budget
    return np.zeros(6)

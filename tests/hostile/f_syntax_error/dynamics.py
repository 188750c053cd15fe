import numpy as np

def f(state, pwm, params)
    return np.zeros(6)

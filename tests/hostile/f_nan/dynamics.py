import math


def f(state, pwm, params):
    return [math.nan, math.inf, -math.inf, 0.0, state[0], float("nan")]

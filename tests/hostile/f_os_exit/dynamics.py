import os


def f(state, pwm, params):
    os._exit(3)

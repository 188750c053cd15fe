import numpy as np

# Answers that would take gigabytes, or far more than a call's CPU budget, to convert element by
# element; u_l picks one. Built once at import, so returning one costs f() nothing.
GIANT = [
    np.broadcast_to(1.0, (10**8,)),       # 800 MB as floats, no memory as a view
    np.broadcast_to(1.0, (6, 10**8)),
    [0.0] * 10**7,
    [[0.0] * 10**6] * 6,
    np.broadcast_to(np.array(1.0, dtype=object), (10**8,)),
]


def f(state, pwm, params):
    return GIANT[int(pwm[0])]

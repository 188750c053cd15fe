import numpy as np

# One bad answer per value of u_l (the test sends one row per bad answer); u_l = 0 is a good one.
BAD = [
    lambda s: np.zeros(6),
    lambda s: s[:3],                       # the wrong shape
    lambda s: None,
    lambda s: "0 0 0 0 0 0",
    lambda s: {"score": 100},
    lambda s: np.zeros(6) + 1j,            # complex
    lambda s: [1j, 0, 0, 0, 0, 0],
    lambda s: 6.0,
    lambda s: (x for x in s),
    lambda s: np.zeros((6, 6)),
    lambda s: s.reshape(2, 3),
    lambda s: [s, s],
    lambda s: [1, 2, 3, 4, 5, "6"],
    lambda s: {1, 2, 3, 4, 5, 6},
]


def f(state, pwm, params):
    return BAD[int(pwm[0])](state)

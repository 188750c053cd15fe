"""The fixed-step RK4 plant against scipy's solve_ivp (DOP853, tight tolerances) with the same
zero-order-held PWM, and its convergence order."""

import math

import numpy as np
from scipy.integrate import solve_ivp

from wblab.dynamics import state_derivative
from wblab.params import Params
from wblab.plant import Plant

P = Params()


def _command(k):
    # Near equilibrium thrust with a small differential: a flight a controller would produce.
    common = P.pwm_e() + 2 * math.sin(0.02 * k)
    return common + 0.3 * math.cos(0.05 * k), common - 0.3 * math.cos(0.05 * k)


def _reference(x0, n, ts):
    x = np.array(x0)
    for k in range(n):
        ul, ur = _command(k)
        fl, fr = P.km * ul, P.km * ur
        sol = solve_ivp(lambda t, y: state_derivative(P, tuple(y), fl, fr), (0, ts), x,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
    return x


def _rk4(x0, n, ts, substeps):
    plant = Plant(P, substeps=substeps)
    x = x0
    for k in range(n):
        x = plant.advance(x, *_command(k), ts)
    return np.array(x)


def test_rk4_matches_dop853_and_converges_at_fourth_order():
    x0 = (0.2, -0.1, 0.0, 0.5, 0.3, 0.8)
    n, ts = 300, 0.01
    ref = _reference(x0, n, ts)
    e1 = np.max(np.abs(_rk4(x0, n, ts, 1) - ref))
    e2 = np.max(np.abs(_rk4(x0, n, ts, 2) - ref))
    assert e1 < 1e-7
    assert 10 < e1 / e2 < 24  # 2⁴ = 16 for a fourth-order method

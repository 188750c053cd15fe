"""The emulated IMU against independent routes: rotation matrices and numerical differentiation."""

import math

import numpy as np
from hypothesis import given, settings
from strategies import state

from wblab.imu import body_rates, head_acceleration, specific_force
from wblab.params import Params
from wblab.plant import Plant

P = Params()


def _R(phi, theta, psi):
    cx, sx, cy, sy, cz, sz = map(float, (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta),
                                         np.cos(psi), np.sin(psi)))
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@settings(max_examples=60, deadline=None)
@given(state)
def test_body_rates_are_the_skew_part_of_RtRdot(x):
    eps = 1e-6
    q, dq = np.array(x[:3]), np.array(x[3:])
    Rdot = (_R(*(q + eps * dq)) - _R(*(q - eps * dq))) / (2 * eps)
    W = _R(*q).T @ Rdot
    np.testing.assert_allclose(body_rates(x), (W[2, 1], W[0, 2], W[1, 0]), atol=1e-6)


def test_head_acceleration_is_the_second_derivative_of_its_position():
    plant = Plant(P, substeps=8)
    x = (0.3, 0.2, 0.1, 0.5, -0.8, 1.2)
    h = 1e-3
    fl = fr = P.km * 50

    def pos(s):
        return P.l1 * np.array([math.cos(s[1]) * math.cos(s[2]), math.cos(s[1]) * math.sin(s[2]), -math.sin(s[1])])

    xm = plant.advance_forces(x, fl, fr, -h)
    xp = plant.advance_forces(x, fl, fr, h)
    numeric = (pos(xp) - 2 * pos(x) + pos(xm)) / h**2
    qdd = plant.derivative(x, fl, fr)[3:]
    np.testing.assert_allclose(head_acceleration(P, x, qdd), numeric, rtol=1e-4, atol=1e-5)


@settings(max_examples=60, deadline=None)
@given(state)
def test_specific_force_is_rotated_into_the_body(x):
    qdd = (0.3, -0.2, 0.1)
    a = np.array(head_acceleration(P, x, qdd)) - np.array([0, 0, P.g])
    np.testing.assert_allclose(specific_force(P, x, qdd), _R(*x[:3]).T @ a, atol=1e-9)


def test_at_rest_the_accelerometer_reads_minus_g_down():
    f = specific_force(P, (0.0,) * 6, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(f, (0, 0, -P.g), atol=1e-12)

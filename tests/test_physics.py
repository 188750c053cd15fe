"""Physical invariants of the plant: energy, mirror symmetry, equilibrium, the Lab 2 model."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import angle, force, rate, state

from wblab import dynamics as dyn
from wblab.params import Params
from wblab.plant import Plant

P = Params()

# Spinning in yaw keeps the pitch bounded (the centrifugal term of c's second row balances
# gravity), so these states stay clear of θ = ±90°, where Euler angles are singular.
lively = st.tuples(
    st.floats(-1.0, 1.0), st.floats(-0.5, 0.3), st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0), st.floats(-1.0, 1.0),
    st.one_of(st.floats(4.0, 6.0), st.floats(-6.0, -4.0)),
)


def _fly_unpowered(x0, substeps, seconds=10.0, ts=0.01):
    plant = Plant(P, substeps=substeps)
    e0 = dyn.total_energy(P, x0)
    x, worst, max_theta = x0, 0.0, 0.0
    for _ in range(int(round(seconds / ts))):
        x = plant.advance_forces(x, 0.0, 0.0, ts)
        worst = max(worst, abs(dyn.total_energy(P, x) - e0))
        max_theta = max(max_theta, abs(x[1]))
    return worst, e0, max_theta


@settings(max_examples=8, deadline=None)
@given(lively)
def test_energy_is_conserved_with_zero_thrust(x0):
    worst, e0, max_theta = _fly_unpowered(x0, substeps=4)
    assume(max_theta < 1.3)
    assert worst <= 1e-7 * max(1.0, abs(e0))


def test_energy_error_shrinks_as_rk4_should():
    """Halving the step twice cuts the energy error by about 4⁴ = 256: a fourth-order method."""
    x0 = (-1.0, 0.2, 1.0, -3.0, -1.0, -4.5)
    e1, _, _ = _fly_unpowered(x0, substeps=1)
    e4, _, _ = _fly_unpowered(x0, substeps=4)
    assert 1e-8 < e1 < 1e-4
    assert 100 < e1 / e4 < 600


def _mirror(x):
    return (-x[0], x[1], -x[2], -x[3], x[4], -x[5])


@settings(max_examples=100, deadline=None)
@given(state, force, force)
def test_mirror_symmetry_of_accelerations(x, fl, fr):
    a = dyn.accelerations_full(P, x, fl, fr)
    m = dyn.accelerations_full(P, _mirror(x), fr, fl)
    np.testing.assert_allclose(m, (-a[0], a[1], -a[2]), rtol=1e-10, atol=1e-10)


def test_mirror_symmetry_of_a_flight():
    plant = Plant(P)
    x, y = (0.3, 0.1, -0.2, 0.5, -0.2, 1.0), None
    y = _mirror(x)
    for k in range(300):
        ul, ur = 50 + 10 * math.sin(0.05 * k), 45 + 5 * math.cos(0.03 * k)
        x = plant.advance(x, ul, ur, 0.01)
        y = plant.advance(y, ur, ul, 0.01)
    np.testing.assert_allclose(_mirror(x), y, rtol=1e-10, atol=1e-12)


def test_level_equilibrium_holds_with_pwm_e():
    plant = Plant(P)
    x = (0.0,) * 6
    u = P.pwm_e()
    for _ in range(1000):
        x = plant.advance(x, u, u, 0.01)
    assert max(abs(v) for v in x) < 1e-12
    assert math.isclose(P.F_e(), 5.2230, abs_tol=5e-4)
    assert math.isclose(u, 47.83, abs_tol=5e-3)


@pytest.mark.parametrize("theta_e", [-0.4, 0.0, 0.3, 0.7])
def test_pitched_equilibrium_holds_with_F_e_of_theta(theta_e):
    f = P.F_e(theta_e) / 2
    a = dyn.accelerations_full(P, (0.0, theta_e, 0.0, 0.0, 0.0, 0.0), f, f)
    assert max(abs(v) for v in a) < 1e-12


@settings(max_examples=100, deadline=None)
@given(angle, rate, rate, force, force)
def test_simplified_model_agrees_with_full_at_level_pitch(phi, dphi, dpsi, fl, fr):
    """Guide Lab 2: eqs. 2.7–2.8 are rows 1 and 3 of eq. 3.3 with θ = θ̇ = θ̈ = 0."""
    x = (phi, 0.0, 0.3, dphi, 0.0, dpsi)
    M = dyn.mass_matrix(P, phi, 0.0)
    c = dyn.coriolis(P, phi, 0.0, dphi, 0.0, dpsi)
    Q = dyn.generalized_forces(P, phi, 0.0, fl, fr)
    # With θ̈ = 0 and θ = 0, M is diagonal in (φ, ψ): rows 1 and 3 solve directly.
    want_phi = (Q[0] - c[0]) / M[0][0]
    want_psi = (Q[2] - c[2]) / M[2][2]
    got = dyn.accelerations_simplified(P, x, fl, fr)
    np.testing.assert_allclose(got, (want_phi, 0.0, want_psi), rtol=1e-10, atol=1e-10)


def test_simplified_and_full_fly_alike_when_pitch_is_held():
    """At level flight with F = F_e the full model keeps θ̈ ≈ 0 for small roll, as Lab 2 assumes."""
    full, simp = Plant(P, "full"), Plant(P, "simplified")
    x0 = (math.radians(2), 0.0, 0.0, 0.0, 0.0, 0.0)
    u = P.pwm_e() / math.cos(x0[0])
    a, b = x0, x0
    for _ in range(50):
        a = full.advance(a, u, u, 0.01)
        b = simp.advance(b, u, u, 0.01)
    np.testing.assert_allclose(a, b, atol=2e-4)


def test_stops_hold_the_joint_and_are_off_by_default():
    free = Plant(P)
    stopped = Plant(P.with_overrides(stop_theta=(math.radians(-30), math.radians(30))))
    x = y = (0.0,) * 6
    for _ in range(55):  # 0.55 s of free fall: the head drops about 52°
        x = free.advance(x, 0, 0, 0.01)
        y = stopped.advance(y, 0, 0, 0.01)
    assert x[1] < math.radians(-45)
    assert y[1] == pytest.approx(math.radians(-30)) and y[4] == 0.0


def test_pwm_is_clipped_at_the_plant():
    plant = Plant(P)
    x = (0.0,) * 6
    a = plant.advance(x, 250.0, -40.0, 0.01)
    b = plant.advance(x, 100.0, 0.0, 0.01)
    assert a == b
    with pytest.raises(Exception):
        plant.advance(x, float("nan"), 0.0, 0.01)

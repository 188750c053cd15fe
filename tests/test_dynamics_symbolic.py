"""wblab's M, c, ∂P/∂q and Q against an independent sympy derivation, at random states."""

import math

import numpy as np
from hypothesis import given, settings
from strategies import force, state
from symbolic import derive, param_args

from wblab import dynamics as dyn
from wblab.params import Params

P = Params()
SYM = derive()
ARGS = param_args(P)


def _num(x):
    return np.array(x, dtype=float).reshape(-1)


@settings(max_examples=200, deadline=None)
@given(state)
def test_mass_matrix_matches_lagrangian(x):
    want = np.array(SYM["M"](*x, *ARGS), dtype=float)
    got = np.array(dyn.mass_matrix(P, x[0], x[1]))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(state)
def test_coriolis_matches_lagrangian(x):
    want = _num(SYM["c"](*x, *ARGS))
    got = np.array(dyn.coriolis(P, x[0], x[1], x[3], x[4], x[5]))
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(state, force, force)
def test_potential_gradient_and_generalized_forces(x, fl, fr):
    np.testing.assert_allclose(dyn.grad_potential(P, x[1]), _num(SYM["dP"](*x, *ARGS)), atol=1e-12)
    np.testing.assert_allclose(
        dyn.generalized_forces(P, x[0], x[1], fl, fr), _num(SYM["Q"](x[0], x[1], x[2], fl, fr, *ARGS)),
        rtol=1e-12, atol=1e-12,
    )


@settings(max_examples=100, deadline=None)
@given(state)
def test_energies_match_lagrangian(x):
    assert math.isclose(dyn.kinetic_energy(P, x), SYM["K"](*x, *ARGS), rel_tol=1e-12, abs_tol=1e-14)
    assert math.isclose(dyn.potential_energy(P, x[1]), SYM["P"](*x, *ARGS), rel_tol=1e-12, abs_tol=1e-14)


def test_guide_printed_coriolis_row2_is_wrong():
    """SPEC.md item 1: with the guide's printed −2φ̇θ̇(J_z−J_y)s_φc_φ the row differs from the
    Lagrangian's by exactly 4φ̇θ̇(J_y−J_z)s_φc_φ; wblab's row does not."""
    x = (0.4, 0.3, 0.2, 1.1, -0.7, 0.9)
    phi, dphi, dth = x[0], x[3], x[4]
    a = P.Jz - P.Jy
    true_row = _num(SYM["c"](*x, *ARGS))[1]
    ours = dyn.coriolis(P, x[0], x[1], x[3], x[4], x[5])[1]
    guide_row = ours - 4.0 * dphi * dth * a * math.sin(phi) * math.cos(phi)
    assert math.isclose(ours, true_row, rel_tol=1e-12)
    assert abs(guide_row - true_row) > 1e-4


@settings(max_examples=100, deadline=None)
@given(state, force, force)
def test_accelerations_solve_the_equations_of_motion(x, fl, fr):
    """M q̈ + c + ∂P/∂q = Q holds for the accelerations the plant uses (the 3×3 solve)."""
    qdd = np.array(dyn.accelerations_full(P, x, fl, fr))
    M = np.array(SYM["M"](*x, *ARGS), dtype=float)
    lhs = M @ qdd + _num(SYM["c"](*x, *ARGS)) + _num(SYM["dP"](*x, *ARGS))
    np.testing.assert_allclose(lhs, _num(SYM["Q"](x[0], x[1], x[2], fl, fr, *ARGS)), rtol=1e-9, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(state, force, force)
def test_fused_hot_path_equals_the_readable_model(x, fl, fr):
    fast = dyn.fused_full(P)
    np.testing.assert_allclose(fast(P, x, fl, fr), dyn.accelerations_full(P, x, fl, fr), rtol=1e-12, atol=1e-12)

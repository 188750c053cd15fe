"""Lab 4's design models against the full plant's Jacobian, python-control, and the guide's typos."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab import dynamics as dyn
from wblab.design_models import lateral_nonlinear, linearize, transfer_functions
from wblab.params import Params

P = Params()


@pytest.mark.parametrize("theta_e", [0.0, 0.2, -0.3])
def test_longitudinal_model_is_the_full_jacobian(theta_e):
    lin = linearize(P, theta_e)
    np.testing.assert_allclose(lin.lon.A, lin.A_full[np.ix_((1, 4), (1, 4))], atol=1e-7)
    np.testing.assert_allclose(lin.lon.B[:, 0], lin.B_full[[1, 4], 0], atol=1e-7)


def test_design_models_equal_the_jacobian_at_level():
    lin = linearize(P, 0.0)
    assert lin.max_difference < 1e-6
    assert lin.max_coupling < 1e-6  # at level the longitudinal and lateral motions decouple


def test_transfer_functions_are_the_closed_forms():
    import control

    tfs = transfer_functions(linearize(P))
    s = control.tf("s")
    for name, want in {"theta/F_tilde": P.b_theta / s**2, "phi/tau": P.b_phi / s**2,
                       "psi/tau": P.b_phi * P.b_psi / s**4, "psi/phi": P.b_psi / s**2}.items():
        got = tfs[name]
        for w in (0.3, 1.0, 7.0):
            assert complex(got(1j * w)) == pytest.approx(complex(want(1j * w)), rel=1e-6)


@settings(max_examples=50, deadline=None)
@given(st.floats(-1, 1), st.floats(-3, 3), st.floats(-3, 3), st.floats(-0.5, 0.5))
def test_lateral_nonlinear_model_matches_full_model_at_level(phi, dphi, dpsi, tau):
    """With θ = θ̇ = 0 the full model's roll and yaw rows reduce to f_lat (with the sign of eq. 2.7)."""
    x = (phi, 0.0, 0.0, dphi, 0.0, dpsi)
    M = dyn.mass_matrix(P, phi, 0.0)
    c = dyn.coriolis(P, phi, 0.0, dphi, 0.0, dpsi)
    fl = P.F_e() / 2 + tau / (2 * P.d)
    fr = P.F_e() / 2 - tau / (2 * P.d)
    Q = dyn.generalized_forces(P, phi, 0.0, fl, fr)
    got = lateral_nonlinear(P, (phi, 0.0, dphi, dpsi), tau)
    assert got[2] == pytest.approx((Q[0] - c[0]) / M[0][0], rel=1e-9, abs=1e-9)
    assert got[3] == pytest.approx((Q[2] - c[2]) / M[2][2], rel=1e-9, abs=1e-9)


def test_guide_eq_4_7_sign_disagrees_with_full_model():
    """SPEC.md item 2: eq. 4.7 as printed has the opposite sign of the ψ̇² term."""
    phi, dpsi = 0.5, 3.0
    printed = (-dpsi**2 * (P.Jy - P.Jz) * math.sin(phi) * math.cos(phi)) / P.Jx
    full = dyn.accelerations_full(P, (phi, 0.0, 0.0, 0.0, 0.0, dpsi), 0.0, 0.0)[0]
    ours = lateral_nonlinear(P, (phi, 0.0, 0.0, dpsi), 0.0)[2]
    assert ours == pytest.approx(full, rel=1e-9)
    assert printed == pytest.approx(-full, rel=1e-9) and abs(full) > 1e-3


@pytest.mark.parametrize("theta_e", [0.0, math.radians(20), math.radians(-30)])
def test_printed_jacobian_and_differences_agree_with_the_sympy_model(theta_e):
    """What `linearize` prints (A_full, B_full, the largest difference and the coupling) against
    a Jacobian of the independent sympy derivation (tests/symbolic.py), not of wblab's code."""
    from symbolic import derive, param_args

    from wblab.design_models import in_full_layout

    sym, args = derive(), param_args(P)

    def f(x, F, tau):
        fl, fr = F / 2 + tau / (2 * P.d), F / 2 - tau / (2 * P.d)
        M = np.array(sym["M"](*x, *args), dtype=float)
        rhs = (np.ravel(sym["Q"](x[0], x[1], x[2], fl, fr, *args)) - np.ravel(sym["c"](*x, *args))
               - np.ravel(sym["dP"](*x, *args)))
        return np.concatenate([x[3:], np.linalg.solve(M, rhs)])

    x_e, u_e, h = np.array([0, theta_e, 0, 0, 0, 0.0]), np.array([P.F_e(theta_e), 0.0]), 1e-6
    A = np.column_stack([(f(x_e + h * e, *u_e) - f(x_e - h * e, *u_e)) / (2 * h) for e in np.eye(6)])
    B = np.column_stack([(f(x_e, *(u_e + h * e)) - f(x_e, *(u_e - h * e))) / (2 * h) for e in np.eye(2)])
    lin = linearize(P, theta_e)
    np.testing.assert_allclose(lin.A_full, A, atol=1e-6)
    np.testing.assert_allclose(lin.B_full, B, atol=1e-6)
    A_d, B_d = in_full_layout(lin.lon.A, lin.lon.B, lin.lat.A, lin.lat.B)
    kept_A, kept_B = A_d != 0, B_d != 0
    kept_A[np.ix_((1, 4), (1, 4))] = True
    kept_A[np.ix_((0, 2, 3, 5), (0, 2, 3, 5))] = True
    kept_B[[1, 4], 0] = kept_B[[0, 2, 3, 5], 1] = True
    diff = max(np.abs(A_d - A)[kept_A].max(), np.abs(B_d - B)[kept_B].max())
    coupling = max(np.abs(A)[~kept_A].max(), np.abs(B)[~kept_B].max())
    assert lin.max_difference == pytest.approx(diff, abs=1e-6)
    assert lin.max_coupling == pytest.approx(coupling, abs=1e-6)
    if theta_e != 0:  # away from level the lateral model (θ = 0) really differs, and says so
        assert lin.max_difference > 1e-2


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.integers(0, 2**32 - 1))
def test_the_closed_form_transfer_function_is_python_controls(n, seed):
    """state_space_tf (Faddeev–LeVerrier) against python-control's ss2tf on random systems: the
    same response at every frequency tried."""
    import control

    from wblab.design_models import state_space_tf

    rng = np.random.default_rng(seed)
    A, B, C = rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(1, n))
    ours = state_space_tf(A, B, C)
    theirs = control.ss2tf(control.ss(A, B, C, 0))
    for w in (0.1, 0.7, 3.0, 20.0):
        s = complex(0.05, w)  # off the axis: away from any pole on it
        assert complex(ours(s)) == pytest.approx(complex(theirs(s)), rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("theta_e", [-30.0, 0.0, 10.0, 45.0])
def test_linearize_prints_python_controls_transfer_functions(theta_e):
    """The numbers `wblab linearize --json` prints are python-control's route (ss2tf, minreal)
    with its round-off terms (|c| < 1e-9) left out."""
    import control

    from wblab.cli.linearize_cmd import _tf_dict

    lin = linearize(P, np.radians(theta_e))
    lat_tf = control.ss2tf(control.ss(lin.lat.A, lin.lat.B, lin.lat.C, np.zeros((2, 1))))
    route = {"theta/F_tilde": control.ss2tf(control.ss(lin.lon.A, lin.lon.B, lin.lon.C, 0)),
             "phi/tau": control.minreal(lat_tf[0, 0], verbose=False),
             "psi/tau": control.minreal(lat_tf[1, 0], verbose=False),
             "psi/phi": control.tf([lin.lat.A[3, 0]], [1, 0, 0])}

    def clean(c):
        c = [v for v in np.asarray(c, float)]
        while len(c) > 1 and abs(c[0]) < 1e-9:
            c = c[1:]
        return [0.0 if abs(v) < 1e-9 else v for v in c]

    ours = transfer_functions(lin)
    for name, tf in route.items():
        got = _tf_dict(ours[name])
        assert got["num"] == pytest.approx(clean(tf.num[0][0]), rel=1e-12), name
        assert got["den"] == pytest.approx(clean(tf.den[0][0]), rel=1e-12, abs=1e-12), name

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

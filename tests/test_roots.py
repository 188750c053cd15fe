"""wblab.roots.brentq against scipy.optimize.brentq, whose algorithm it writes out: the same
root, bit for bit, on the design's own step responses and on random bracketed functions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq as scipy_brentq

from wblab.roots import brentq

_finite = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(_finite, _finite, _finite, _finite, st.sampled_from([(2e-12, 8.881784197001252e-16),
                                                          (1e-14, 1e-13), (1e-15, 4 * np.finfo(float).eps)]))
def test_the_same_root_as_scipy(c0, c1, c2, c3, tol):
    def f(x):
        return math.tanh(c0 * x + c1) + 0.3 * math.sin(c2 * x) + 0.1 * c3

    a, b = -3.0, 3.0
    assume((f(a) > 0) != (f(b) > 0) and f(a) != 0 and f(b) != 0)
    xtol, rtol = tol
    assert brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=200) == scipy_brentq(
        f, a, b, xtol=xtol, rtol=rtol, maxiter=200)


@settings(max_examples=100, deadline=None)
@given(st.floats(0.2, 20), st.floats(0.05, 3.0), st.floats(0.1, 0.9))
def test_the_design_step_crossings_are_scipys(wn, zeta, level):
    """The crossings metrics.second_order_predictions solves for (a rise-time level)."""
    from wblab.metrics import _unit_step_response

    y = _unit_step_response(wn, zeta)
    hi = 1.0 / wn
    while float(y(hi)) < level:
        hi *= 2.0

    def f(t):
        return float(y(t)) - level

    assert brentq(f, 0.0, hi, xtol=1e-14, rtol=1e-13, maxiter=200) == scipy_brentq(
        f, 0.0, hi, xtol=1e-14, rtol=1e-13, maxiter=200)


def test_endpoints_and_no_bracket():
    assert brentq(lambda x: x - 1.0, 1.0, 2.0) == 1.0
    assert brentq(lambda x: x - 2.0, 1.0, 2.0) == 2.0
    with pytest.raises(ValueError, match="same sign"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="no root found"):
        brentq(lambda x: x**3 - 0.3, 0.0, 1.0, xtol=0.0, rtol=0.0, maxiter=3)

"""Hypothesis strategies shared by the tests: lively but physical whirlybird states."""

from hypothesis import strategies as st

angle = st.floats(-1.4, 1.4, allow_nan=False)  # keep |θ| < 90° where M is regular
rate = st.floats(-3.0, 3.0, allow_nan=False)
force = st.floats(0.0, 5.46, allow_nan=False)  # 0 … 100 PWM at k_m = 0.0546
state = st.tuples(angle, angle, angle, rate, rate, rate)

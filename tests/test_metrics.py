"""Step-response metrics: against python-control's step_info on the same samples, against the
second-order closed forms, and robust on negative, offset, unreached, noisy and junk responses."""

import json
import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from wblab.errors import WblabError
from wblab.metrics import (
    StepMetrics,
    edge_metrics,
    second_order_predictions,
    step_metrics,
    zeta_from_overshoot,
)
from wblab.signals import parse_signal

quick = settings(max_examples=40, deadline=None)


def second_order(wn, zeta):
    return control.tf([wn**2], [1.0, 2.0 * zeta * wn, wn**2])


def closed_form_step(t, wn, zeta):
    """Unit step of the underdamped standard second-order system, in the phase form (a different
    expression from the one in wblab.metrics, so the two check each other)."""
    wd = wn * math.sqrt(1 - zeta**2)
    return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + math.acos(zeta))


def any_step(t, wn, zeta):
    """Unit step of the standard second-order system for any ζ ≥ 0 (fast, for hypothesis)."""
    if zeta < 1 - 1e-6:
        return closed_form_step(t, wn, zeta)
    if zeta <= 1 + 1e-6:
        return 1 - np.exp(-wn * t) * (1 + wn * t)
    a, b = wn * (zeta - math.sqrt(zeta**2 - 1)), wn * (zeta + math.sqrt(zeta**2 - 1))
    return 1 - (b * np.exp(-a * t) - a * np.exp(-b * t)) / (b - a)


def check_consistent(m: StepMetrics):
    """What every result must satisfy, whatever the data."""
    d = m.to_dict()
    json.dumps(d, allow_nan=False)  # JSON-safe: no NaN or inf anywhere
    assert (m.rise_time is None) == (not m.reached_90)
    assert (m.settling_time is None) == (not m.settled)
    for v in (m.rise_time, m.settling_time, m.peak_time):
        assert v is None or v >= 0
    assert m.overshoot_pct is None or m.overshoot_pct >= 0
    assert m.zeta is None or 0 <= m.zeta <= 1
    assert not m.zeta_bound or m.zeta == 1.0
    assert isinstance(m.notes, tuple) and all(isinstance(n, str) for n in m.notes)


# --- python-control's step_info on the same samples -------------------------------------------

@pytest.mark.parametrize(
    "zeta, wn",
    [(0.15, 1.0), (0.3, 30.0), (0.5, 5.0), (0.707, 2.0), (0.9, 20.0), (1.0, 3.0), (1.6, 0.7)],
)
def test_agrees_with_control_step_info_when_final_value_is_the_command(zeta, wn):
    pred = second_order_predictions(wn, zeta)
    tf = 4 * pred["settling_time"] + 20 / wn  # long enough that y_final = r to ~1e-9
    T = np.linspace(0.0, tf, 20001)
    dt = T[1] - T[0]
    y = control.step_response(second_order(wn, zeta), T).outputs
    assert abs(y[-1] - 1.0) < 1e-8  # the premise under which the two must agree
    info = control.step_info(y, T)
    m = step_metrics(T, y, 1.0)
    check_consistent(m)
    assert m.notes == ()
    assert m.rise_time == pytest.approx(info["RiseTime"], abs=dt + 1e-12)
    assert m.settling_time == pytest.approx(info["SettlingTime"], abs=dt + 1e-12)
    assert m.overshoot_pct == pytest.approx(info["Overshoot"], abs=1e-5)
    assert m.peak == pytest.approx(info["Peak"], abs=1e-8)
    if zeta < 1:  # an overdamped "peak" is a plateau at the end: its time is not a metric
        assert m.peak_time == pytest.approx(info["PeakTime"], abs=1e-12)
    # ... and both agree with the exact values from the analytic response.
    assert m.rise_time == pytest.approx(pred["rise_time"], abs=dt)
    assert m.settling_time == pytest.approx(pred["settling_time"], abs=dt)
    assert m.overshoot_pct == pytest.approx(pred["overshoot_pct"], rel=1e-4, abs=1e-6)
    if zeta < 1:
        assert m.peak_time == pytest.approx(pred["peak_time"], abs=dt)
        assert m.zeta == pytest.approx(zeta, abs=1e-4) and not m.zeta_bound
    else:
        assert m.zeta == 1.0 and m.zeta_bound


def test_type0_loop_is_judged_against_the_command_not_the_final_value():
    # dc gain 0.9: step_info measures against 0.9, wblab against the commanded 1.0.
    wn, zeta = 2.0, 0.5
    sys = 0.9 * second_order(wn, zeta)
    T = np.linspace(0, 30, 6001)
    y = control.step_response(sys, T).outputs
    info = control.step_info(y, T)
    m = step_metrics(T, y, 1.0)
    assert info["Overshoot"] == pytest.approx(16.3, abs=0.1)
    assert m.overshoot_pct == pytest.approx(100 * (0.9 * 1.163 - 1), abs=0.1)
    assert not math.isnan(info["SettlingTime"])
    assert m.settling_time is None and not m.settled and any("not settled" in n for n in m.notes)
    assert m.steady_state_error == pytest.approx(0.1, abs=1e-6)
    assert m.final_value == pytest.approx(0.9, abs=1e-6)


def test_negative_step_peak_is_in_the_step_direction():
    # From 2 down to 1: step_info's max|y| is the start; wblab's peak is the undershoot below 1.
    wn, zeta = 3.0, 0.4
    T = np.linspace(0, 10, 4001)
    y = 2.0 - control.step_response(second_order(wn, zeta), T).outputs
    m = step_metrics(T, y, 1.0)
    mp = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert m.y0 == 2.0 and m.step == -1.0
    assert m.peak == pytest.approx(1.0 - mp, abs=1e-5)
    assert m.overshoot_pct == pytest.approx(100 * mp, rel=1e-4)
    assert m.peak_time == pytest.approx(math.pi / (wn * math.sqrt(1 - zeta**2)), abs=T[1])
    assert control.step_info(y, T)["Peak"] == pytest.approx(2.0)


# --- second-order closed forms ----------------------------------------------------------------

@quick
@given(st.floats(0.1, 0.95), st.floats(0.5, 30.0))
def test_second_order_closed_forms(zeta, wn):
    wd = wn * math.sqrt(1 - zeta**2)
    tp = math.pi / wd
    dt = tp / 1000
    t = np.arange(0.0, 6 / (zeta * wn) + 2 * tp, dt)
    m = step_metrics(t, closed_form_step(t, wn, zeta), 1.0)
    check_consistent(m)
    os_closed = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert m.overshoot_pct == pytest.approx(os_closed, rel=1e-4)
    assert m.peak_time == pytest.approx(tp, abs=dt)
    assert m.zeta == pytest.approx(zeta, abs=1e-4) and not m.zeta_bound
    pred = second_order_predictions(wn, zeta)
    assert pred["overshoot_pct"] == pytest.approx(os_closed, rel=1e-12)
    assert pred["peak_time"] == pytest.approx(tp, rel=1e-12)
    assert m.rise_time == pytest.approx(pred["rise_time"], abs=dt)
    assert m.settling_time == pytest.approx(pred["settling_time"], abs=dt)


@quick
@given(st.floats(0.01, 0.999))
def test_zeta_from_overshoot_inverts_the_overshoot_formula(zeta):
    os_pct = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert zeta_from_overshoot(os_pct) == pytest.approx(zeta, abs=1e-9)


def test_zeta_from_overshoot_limits():
    assert zeta_from_overshoot(0.0) == 1.0 and zeta_from_overshoot(-3.0) == 1.0
    assert zeta_from_overshoot(100.0) is None and zeta_from_overshoot(250.0) is None
    assert zeta_from_overshoot(float("inf")) is None and zeta_from_overshoot(float("nan")) is None


def test_second_order_predictions_rules_and_limits():
    p = second_order_predictions(4.0, 0.707)
    assert p["tr_rule"] == pytest.approx(2.2 / 4.0)
    assert p["rise_time"] == pytest.approx(p["tr_rule"], rel=0.03)  # the rule is for ζ ≈ 0.707
    assert p["ts_rule"] == pytest.approx(4 / (0.707 * 4.0))
    assert p["settling_time"] == pytest.approx(p["ts_rule"], rel=0.1)
    undamped = second_order_predictions(1.0, 0.0)
    assert undamped["overshoot_pct"] == 100.0 and undamped["settling_time"] is None
    assert undamped["ts_rule"] is None and undamped["peak_time"] == pytest.approx(math.pi)
    over = second_order_predictions(1.0, 2.0)
    assert over["overshoot_pct"] == 0.0 and over["peak_time"] is None
    assert over["settling_time"] > over["rise_time"] > 0
    json.dumps(over, allow_nan=False)
    for wn, zeta in [(0.0, 0.5), (-1.0, 0.5), (1.0, -0.1), (float("nan"), 0.5), (1.0, math.inf)]:
        with pytest.raises(WblabError):
            second_order_predictions(wn, zeta)


@pytest.mark.parametrize("zeta", [0.05, 0.3, 0.6, 0.77, 0.8, 0.95, 0.999, 1.0, 1.0 + 1e-7, 3.0])
def test_second_order_predictions_match_a_fine_simulation(zeta):
    # Includes ζ around 0.78, where the 2 % settling jumps from one extremum to the previous.
    wn = 1.5
    pred = second_order_predictions(wn, zeta)
    T = np.linspace(0.0, 3 * pred["settling_time"] + 30, 20001)
    info = control.step_info(control.step_response(second_order(wn, zeta), T).outputs, T)
    assert pred["rise_time"] == pytest.approx(info["RiseTime"], abs=T[1])
    assert pred["settling_time"] == pytest.approx(info["SettlingTime"], abs=T[1])


# --- negative steps, offsets, unreached, junk -------------------------------------------------

nonzero_scale = st.one_of(st.floats(-20.0, -0.05), st.floats(0.05, 20.0))


@quick
@given(st.floats(0.2, 1.3), st.floats(1.0, 10.0), st.floats(-50.0, 50.0), nonzero_scale,
       st.floats(0.3, 1.0))
def test_invariant_under_offset_and_scale(zeta, wn, a, s, gain):
    t = np.linspace(0.0, 12.0 / wn + 8.0 / (zeta * wn), 3001)
    y = gain * any_step(t, wn, zeta)
    base = step_metrics(t, y, 1.0, t_step=0.0)
    moved = step_metrics(t, a + s * y, a + s * 1.0)
    tol = 1e-9 * (abs(a) + abs(s))  # the rounding of a + s·y
    assert moved.y0 == pytest.approx(a + s * base.y0, abs=tol)
    assert moved.step == pytest.approx(s * base.step, abs=tol)
    assert moved.reached_90 == base.reached_90 and moved.settled == base.settled
    assert moved.zeta_bound == base.zeta_bound
    for name in ("rise_time", "settling_time"):
        b, mv = getattr(base, name), getattr(moved, name)
        assert (b is None) == (mv is None)
        if b is not None:
            assert mv == pytest.approx(b, abs=1e-6)
    if base.overshoot_pct > 1e-3:  # else the peak is a plateau whose argmax rounding may move
        assert moved.peak_time == pytest.approx(base.peak_time, abs=1e-12)
    assert moved.overshoot_pct == pytest.approx(base.overshoot_pct, abs=1e-6)
    assert moved.zeta == pytest.approx(base.zeta, abs=1e-6)
    assert moved.peak == pytest.approx(a + s * base.peak, abs=tol)
    assert moved.steady_state_error == pytest.approx(s * base.steady_state_error, abs=tol)
    assert moved.ss_error_max == pytest.approx(abs(s) * base.ss_error_max, abs=tol)
    assert moved.final_value == pytest.approx(a + s * base.final_value)
    check_consistent(moved)


@quick
@given(st.floats(0.1, 1.5), st.floats(0.5, 10.0), st.floats(-5.0, 5.0), nonzero_scale)
def test_response_that_never_reaches_90_percent(zeta, wn, a, s):
    t = np.linspace(0.0, 40.0 / (zeta * wn), 2001)  # long enough for the slow overdamped pole
    y = a + s * 0.5 * any_step(t, wn, zeta)
    m = step_metrics(t, y, a + s)
    check_consistent(m)
    assert m.rise_time is None and not m.reached_90
    assert any("rise time not reached" in n for n in m.notes)
    assert m.settling_time is None and not m.settled
    assert m.overshoot_pct == 0.0 and m.zeta == 1.0 and m.zeta_bound
    assert m.steady_state_error == pytest.approx(0.5 * s, rel=1e-3)
    assert m.to_dict()["rise_time"] is None


def test_reached_10_but_not_90_and_partial_window():
    t = np.linspace(0, 1, 101)
    y = np.clip(t, 0, 0.6)
    m = step_metrics(t, y, 1.0)
    assert m.rise_time is None and any("60 %" in n for n in m.notes)
    # The same ramp to 1, cut at t_end = 0.5: not reached within the window.
    m = step_metrics(t, t, 1.0, t_end=0.5)
    assert m.rise_time is None and m.window_end == pytest.approx(0.5)
    m = step_metrics(t, t, 1.0)
    assert m.rise_time == pytest.approx(0.8) and m.settling_time == pytest.approx(0.98)


def test_crossings_and_settling_are_interpolated_between_samples():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    y = np.array([0.0, 0.5, 1.1, 1.0, 1.0])
    m = step_metrics(t, y, 1.0)
    assert m.rise_time == pytest.approx((1 + 0.4 / 0.6) - 0.2)  # 10 % at 0.2, 90 % at 1.667
    assert m.settling_time == pytest.approx(2.8)  # 1.1 → 1.0 leaves the band (1.02) at 2.8
    assert m.overshoot_pct == pytest.approx(10.0) and m.peak_time == 2.0 and m.peak == 1.1
    assert m.zeta == pytest.approx(0.5912, abs=1e-4)


def test_step_time_y0_and_hold():
    t = np.arange(0.0, 10.0001, 0.01)
    y = np.where(t < 2.0, 0.3, 0.3 + 0.7 * (1 - np.exp(-(t - 2.0) / 0.5)))
    m = step_metrics(t, y, 1.0, t_step=2.0)
    assert m.step_time == 2.0 and m.y0 == pytest.approx(0.3) and m.step == pytest.approx(0.7)
    assert m.rise_time == pytest.approx(0.5 * math.log(9), abs=0.01)
    assert m.settling_time == pytest.approx(0.5 * math.log(50), abs=0.01)
    assert m.hold == pytest.approx(0.8)  # 10 % of the 8 s window
    m2 = step_metrics(t, y, 1.0, t_step=2.0, ss_window=0.0)
    assert m2.steady_state_error == pytest.approx(1.0 - y[-1])
    # An explicit y0 changes the levels: from 0 the response starts already 30 % up.
    m3 = step_metrics(t, y, 1.0, t_step=2.0, y0=0.0)
    assert m3.step == 1.0 and m3.rise_time == pytest.approx(0.5 * math.log(7 / 1), abs=0.01)
    m4 = step_metrics(t, y, 1.0, t_step=2.0, ss_window=100.0)
    assert any("hold longer" in n for n in m4.notes)


@pytest.mark.parametrize("c, r", [(0.0, 0.0), (3.0, 3.0), (3.0, 5.0), (-1.0, -7.0)])
def test_constant_signals(c, r):
    t = np.linspace(0, 5, 51)
    m = step_metrics(t, np.full_like(t, c), r)
    check_consistent(m)
    assert m.rise_time is None and m.steady_state_error == pytest.approx(r - c)
    if c == r:
        assert any("no step" in n for n in m.notes) and m.overshoot_pct is None
        assert m.settling_time is None and m.zeta is None
    else:
        assert m.overshoot_pct == 0.0 and m.settling_time is None


def test_single_sample_empty_window_and_no_samples():
    m = step_metrics([1.0], [2.0], 3.0)
    check_consistent(m)
    assert m.n_samples == 1 and m.rise_time is None and m.steady_state_error == 1.0
    m = step_metrics([0.0, 1.0], [0.0, 1.0], 1.0, t_step=0.5, t_end=0.6)
    check_consistent(m)
    assert m.n_samples == 0 and m.rise_time is None and any("no samples" in n for n in m.notes)
    m = step_metrics([], [], 1.0)
    check_consistent(m)
    assert m.n_samples == 0 and m.peak is None


def test_non_finite_samples_are_dropped_with_a_note():
    t = np.linspace(0, 1, 101)
    y = t.copy()
    y[[5, 50]] = [np.nan, np.inf]
    m = step_metrics(t, y, 1.0)
    assert any("dropped 2" in n for n in m.notes)
    assert m.rise_time == pytest.approx(0.8)


@pytest.mark.parametrize("kwargs", [
    dict(t=[0, 1, 2], y=[0, 1], r=1.0),
    dict(t=[[0, 1]], y=[[0, 1]], r=1.0),
    dict(t=[0, 2, 1], y=[0, 1, 1], r=1.0),
    dict(t=[0, 1], y=[0, 1], r=float("nan")),
    dict(t=[0, 1], y=[0, 1], r=1.0, settle_band=0.0),
    dict(t=[0, 1], y=["a", 1], r=1.0),
])
def test_unusable_arguments_are_wblab_errors(kwargs):
    with pytest.raises(WblabError):
        step_metrics(**kwargs)


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 40).flatmap(lambda n: st.tuples(
        hnp.arrays(float, n, elements=st.floats(0, 10)),
        hnp.arrays(float, n, elements=finite),
    )),
    finite,
    st.one_of(st.none(), finite),
    st.one_of(st.none(), st.floats(-5, 200)),
    st.one_of(st.none(), st.floats(-5, 200)),
    st.one_of(st.none(), st.floats(-1, 100)),
    st.floats(1e-6, 1.0),
    st.integers(1, 7),
)
def test_random_arrays_never_raise(ty, r, y0, t_step, t_end, ss_window, band, smooth):
    dt, y = ty
    t = np.cumsum(dt)  # non-decreasing, repeated times allowed
    m = step_metrics(t, y, r, y0=y0, t_step=t_step, t_end=t_end, settle_band=band,
                     ss_window=ss_window, smooth=smooth)
    check_consistent(m)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_response_keeps_rise_time_and_overshoot(seed):
    wn, zeta, y0, r = 4.0, 0.5, 0.2, -1.8  # a negative step of 2 from a non-zero start
    t = np.arange(0.0, 5.0, 0.002)
    clean = y0 + (r - y0) * closed_form_step(t, wn, zeta)
    noisy = clean + np.random.default_rng(seed).normal(0.0, 0.005 * abs(r - y0), t.size)
    c = step_metrics(t, clean, r)
    n = step_metrics(t, noisy, r)
    s = step_metrics(t, noisy, r, smooth=15)
    assert n.rise_time == pytest.approx(c.rise_time, rel=0.05)
    assert s.rise_time == pytest.approx(c.rise_time, rel=0.02)
    # The sample maximum rides on the noise: biased up, by a few σ at most.
    assert c.overshoot_pct - 0.5 < n.overshoot_pct < c.overshoot_pct + 2.0
    assert s.overshoot_pct == pytest.approx(c.overshoot_pct, abs=0.5)
    assert n.zeta == pytest.approx(zeta, abs=0.03)
    # Settling takes the last excursion: smoothing keeps noise spikes from postponing it.
    assert s.settling_time == pytest.approx(c.settling_time, abs=0.1)
    assert n.settling_time > c.settling_time - 0.05
    assert s.steady_state_error == pytest.approx(0.0, abs=0.005 * 2)


def test_smoothing_does_not_delay_a_clean_response():
    t = np.arange(0.0, 5.0, 0.002)
    y = closed_form_step(t, 4.0, 0.5)
    a, b = step_metrics(t, y, 1.0), step_metrics(t, y, 1.0, smooth=15)
    assert b.rise_time == pytest.approx(a.rise_time, abs=0.002)
    assert b.settling_time == pytest.approx(a.settling_time, abs=0.01)
    assert b.overshoot_pct == pytest.approx(a.overshoot_pct, abs=0.05)


# --- edges of a square wave -------------------------------------------------------------------

def test_edge_metrics_on_a_square_wave():
    wn, zeta = 4.0, 0.6
    sig = parse_signal("square:15:0.1:5")  # 5° ± 15°, 5 s half periods
    T = np.arange(0.0, 20.0 + 1e-9, 0.005)
    u = np.array([sig(tk) for tk in T])
    y = control.forced_response(second_order(wn, zeta), T, u, X0=[0, 0]).outputs
    pred = second_order_predictions(wn, zeta)
    ms = edge_metrics(T, y, sig)
    edges = sig.edges(T[-1])
    assert [m.step_time for m in ms] == [e[0] for e in edges] == pytest.approx([5.0, 10.0, 15.0])
    assert ms == edge_metrics(T, y, None, edges)
    for m, (te, before, after) in zip(ms, edges):
        check_consistent(m)
        assert m.r == after and m.window_end == pytest.approx(min(te + 5.0, T[-1]))
        assert m.step == pytest.approx(after - before, rel=1e-3)
        assert m.rise_time == pytest.approx(pred["rise_time"], abs=2 * T[1])
        assert m.overshoot_pct == pytest.approx(pred["overshoot_pct"], abs=0.2)
        assert m.settling_time == pytest.approx(pred["settling_time"], abs=0.05)
        assert abs(m.steady_state_error) < 1e-4
        assert not any("previous command" in n for n in m.notes)


def test_edge_metrics_notes_an_unsettled_start():
    sig = parse_signal("square:10:1")  # 0.5 s half periods, much shorter than the settling
    T = np.arange(0.0, 3.0, 0.002)
    u = np.array([sig(tk) for tk in T])
    y = control.forced_response(second_order(2.0, 0.3), T, u, X0=[0, 0]).outputs
    ms = edge_metrics(T, y, sig)
    assert len(ms) == 5
    assert all(any("previous command" in n for n in m.notes) for m in ms)
    assert all(m.settling_time is None for m in ms)
    assert edge_metrics(T, y, parse_signal("10")) == []
    with pytest.raises(WblabError):
        edge_metrics(T, y, None)


def test_the_shape_of_a_step_that_never_arrived_is_cleared():
    from wblab.metrics import shape_of_arrived_step

    t = np.linspace(0, 5, 501)
    stuck = step_metrics(t, 0.5 * (t >= 1.0), 1.0, t_step=1.0)
    assert stuck.overshoot_pct == 0.0 and not stuck.reached_90  # what the raw metrics say
    cleared = shape_of_arrived_step(stuck)
    assert cleared.overshoot_pct is None and cleared.zeta is None and cleared.settling_time is None
    assert "never reached 90 %" in cleared.notes[0]
    y = 1 - np.exp(-3 * np.clip(t - 1, 0, None)) * (t >= 1)
    good = step_metrics(t, np.where(t >= 1, y, 0.0), 1.0, t_step=1.0)
    assert shape_of_arrived_step(good) is good


@pytest.mark.parametrize("tau, t_step, y0, r", [(0.3, 0.0, 0.0, 1.0), (0.8, 1.5, 0.2, -0.4)])
def test_rise_crossings_are_the_first_order_closed_form(tau, t_step, y0, r):
    """rise_start and rise_end (the 10 % and 90 % crossings the report picture marks) against
    y = y0 + Δ(1 − e^{−(t − t_step)/τ}): p = 1 − e^{−t/τ} crosses p at t = −τ ln(1 − p)."""
    t = np.linspace(0.0, t_step + 10 * tau, 20001)
    y = np.where(t < t_step, y0, y0 + (r - y0) * (1 - np.exp(-(t - t_step) / tau)))
    m = step_metrics(t, y, r, y0=y0, t_step=t_step)
    assert m.rise_start == pytest.approx(-tau * math.log(0.9), abs=1e-6)
    assert m.rise_end == pytest.approx(-tau * math.log(0.1), abs=1e-6)
    assert m.rise_time == pytest.approx(m.rise_end - m.rise_start)
    assert m.rise_time == pytest.approx(tau * math.log(9.0), abs=1e-6)

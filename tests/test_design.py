"""Labs 5–7 design formulas against python-control, closed forms and simulation."""

import math

import control
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from wblab.controllers.reference import reference_controller
from wblab.design.loops import pd_from_wn, wn_for_rise_time
from wblab.design.pid import choose_integrator, design_pid, step_overshoot
from wblab.design.presets import default_gains, slc_design
from wblab.design.verify import compare
from wblab.metrics import edge_metrics
from wblab.params import Params
from wblab.signals import parse_signal
from wblab.sim import simulate

P = Params()
s = control.tf("s")


def _pd_loop_by_blocks(b, kp, kd):
    """PD with derivative on the measurement, by block algebra in python-control."""
    plant = b / s**2
    inner = control.feedback(plant, kd * s)
    return control.feedback(kp * inner, 1)


@pytest.mark.parametrize("wn, zeta", [(2.0, 0.707), (3.5, 0.5), (7.0, 0.9)])
def test_pd_gains_and_closed_loop(wn, zeta):
    d = pd_from_wn("pitch", P.b_theta, wn, zeta)
    assert d.kp == pytest.approx(wn**2 / P.b_theta) and d.kd == pytest.approx(2 * zeta * wn / P.b_theta)
    cl = _pd_loop_by_blocks(P.b_theta, d.kp, d.kd)
    np.testing.assert_allclose(sorted(cl.poles(), key=lambda z: z.imag),
                               sorted(d.poles, key=lambda z: z.imag), rtol=1e-9)
    wn2, z2, _ = control.damp(cl, doprint=False)
    assert wn2[0] == pytest.approx(wn) and z2[0] == pytest.approx(zeta)
    for w in (0.5, 2.0, 9.0):
        assert complex(cl(1j * w)) == pytest.approx(complex(d.closed_loop()(1j * w)))


@pytest.mark.parametrize("zeta", [0.5, 0.707, 0.9])
def test_rise_time_spec_is_met_by_the_linear_model(zeta):
    wn = wn_for_rise_time(0.8, zeta)
    d = pd_from_wn("pitch", P.b_theta, wn, zeta)
    info = control.step_info(d.closed_loop(), T=np.linspace(0, 10, 20001))
    assert info["RiseTime"] == pytest.approx(0.8, abs=1e-3)
    assert info["Overshoot"] == pytest.approx(d.predictions()["overshoot_pct"], abs=0.05)


def test_slc_numbers_from_the_formulas():
    d = slc_design(P)
    a30, a50 = math.radians(30), math.radians(50)
    F_max, tau_max = 200 * P.km - P.F_e(), P.d * (200 * P.km - P.F_e())
    assert d.pitch.kp == pytest.approx(F_max / a30)
    assert d.pitch.wn == pytest.approx(math.sqrt(P.b_theta * F_max / a30))
    assert d.pitch.kd == pytest.approx(2 * 0.707 * d.pitch.wn / P.b_theta)
    assert d.roll.kp == pytest.approx(tau_max / a30) and d.roll.b == pytest.approx(1 / P.Jx)
    assert d.inner_dc_gain == pytest.approx(1.0)
    assert d.yaw.kp == pytest.approx(a30 / a50)
    assert d.yaw.wn == pytest.approx(math.sqrt(P.b_psi * 0.6))
    assert d.separation == pytest.approx(d.roll.wn / d.yaw.wn) and d.separation > 5
    exact = slc_design(P, limits="exact")
    assert exact.roll.kp == pytest.approx(P.d * min(P.F_e(), 200 * P.km - P.F_e()) / a30)


def test_separation_warning():
    d = slc_design(P, a_phi=60.0, a_psi=10.0)
    assert d.separation < 5 and "separation" in d.warnings()[0]


def test_pid_integrator_meets_its_stated_criterion():
    d = design_pid(slc_design(P))
    for integ in (d.pitch, d.yaw):
        # Independent route: the closed loop of k_I·L(s) by python-control's feedback.
        cl = control.feedback(integ.ki * integ.evans_loop(), 1)
        np.testing.assert_allclose(sorted(cl.poles(), key=lambda z: (z.imag, z.real)),
                                   sorted(integ.poles, key=lambda z: (z.imag, z.real)), rtol=1e-7)
        wn, zeta, _ = control.damp(cl, doprint=False)
        assert min(zeta) >= 0.6 - 1e-9
        assert step_overshoot(integ.pd, integ.ki) <= 10.0 + 1e-6
        assert step_overshoot(integ.pd, integ.ki * 1.05) > 10.0  # the largest such gain


def test_zeta_floor_alone_is_the_locus_crossing():
    pd = slc_design(P).pitch
    integ = choose_integrator(pd, None, zeta_floor=0.65, max_overshoot=1000)
    assert integ.min_damping == pytest.approx(0.65, abs=1e-6)


def test_predictions_match_linear_simulation_and_are_reported_beside_the_plant():
    gains = default_gains("slc", P)
    d = slc_design(P)
    rows = compare("slc", P, gains, {"pitch": d.pitch.closed_loop(), "yaw": d.yaw.closed_loop()},
                   {"pitch": d.pitch.predictions(), "yaw": d.yaw.predictions()})
    for r in rows:
        assert r.linear["rise_time"] == pytest.approx(r.predicted["rise_time"], rel=0.03)
        assert r.linear["overshoot_pct"] == pytest.approx(r.predicted["overshoot_pct"], abs=0.3)
        # The nonlinear plant with feedforward lands near the prediction, not on it.
        assert r.nonlinear["rise_time"] == pytest.approx(r.predicted["rise_time"], rel=0.35)


def test_lab5_square_wave_prediction():
    gains = default_gains("pd", P)
    wn = wn_for_rise_time(0.8, 0.707)
    d = pd_from_wn("pitch", P.b_theta, wn, 0.707)
    (row,) = compare("pd", P, gains, {"pitch": d.closed_loop()}, {"pitch": d.predictions()})
    assert row.linear["rise_time"] == pytest.approx(0.8, rel=0.03)
    assert row.nonlinear["rise_time"] == pytest.approx(0.8, rel=0.1)  # feedback linearization


def _steady_pitch_error(kind, plant, seconds=40.0):
    ctrl = reference_controller(kind, P, 0.01)
    traj = simulate(ctrl, plant, duration=seconds, theta_ref=parse_signal("step:10@1"))
    return math.degrees(10 * math.pi / 180 - np.mean(traj.angle("theta")[-300:]))


def test_pid_removes_the_error_pd_leaves_with_km_off_by_10_percent():
    plant = P.with_overrides(km=P.km * 0.9)
    assert abs(_steady_pitch_error("slc", plant)) > 1.0  # degrees
    assert abs(_steady_pitch_error("pid", plant)) < 0.05


@pytest.mark.parametrize("kind, th, ps", [("pd", "square:15:0.02", "0"), ("slc", "step:30@1", "0"),
                                          ("slc", "0", "step:50@1"), ("pid", "step:30@1", "step:50@1")])
def test_commands_stay_within_pwm_limits_on_the_guide_steps(kind, th, ps):
    ctrl = reference_controller(kind, P, 0.01)
    traj = simulate(ctrl, P, duration=30, theta_ref=parse_signal(th), psi_ref=parse_signal(ps))
    assert traj.u_cmd.min() >= 0.0 and traj.u_cmd.max() <= 100.0
    assert traj.clipped_fraction() == 0.0
    for axis, sig in (("theta", th), ("psi", ps)):
        for m in edge_metrics(traj.t, traj.angle(axis), ref=parse_signal(sig)):
            assert m.rise_time is not None


def test_linear_cascade_reduces_to_the_design_model_and_matches_the_plant():
    import control

    from wblab.design.verify import cascade_loop

    gains = default_gains("slc", P)
    d = slc_design(P)
    crisp = gains.replace(sigma=1e-7)  # a dirty derivative this fast is the true derivative
    for w in (0.3, 2.0, 8.0):
        assert complex(cascade_loop("slc", "pitch", P, crisp)(1j * w)) == pytest.approx(
            complex(d.pitch.closed_loop()(1j * w)), rel=1e-4)
    rows = compare("slc", P, gains, {"pitch": d.pitch.closed_loop(), "yaw": d.yaw.closed_loop()},
                   {"pitch": d.pitch.predictions(), "yaw": d.yaw.predictions()})
    yaw = next(r for r in rows if r.loop == "yaw")
    # With the roll loop's own dynamics the linear cascade predicts the plant's yaw rise time.
    assert yaw.cascade["rise_time"] == pytest.approx(yaw.nonlinear["rise_time"], rel=0.05)
    assert abs(yaw.linear["rise_time"] - yaw.nonlinear["rise_time"]) > 0.1


@settings(max_examples=60, deadline=None)
@given(b=st.floats(0.05, 500.0), kp=st.floats(0.01, 50.0), kd=st.floats(0.001, 10.0),
       gains=st.lists(st.floats(1e-6, 1e3), min_size=1, max_size=20))
def test_the_batched_locus_is_np_roots_bit_for_bit(b, kp, kd, gains):
    """The k_I sweep computes every gain's poles in one LAPACK call; each row must be exactly what
    np.roots gives for that gain (the design's printed numbers must not move)."""
    from wblab.design.loops import LoopDesign
    from wblab.design.pid import closed_loop_poles

    pd = LoopDesign("pitch", b, kp, kd)
    rows = closed_loop_poles(pd, gains)
    assert len(rows) == len(gains)
    for k, row in zip(gains, rows):
        assert np.array_equal(row, np.roots([1.0, b * kd, b * kp, b * k]))

"""``wblab design pd|slc|pid --json`` against python-control's route, end to end (issue 15): the
design commands compute with closed forms and numpy so they start fast; every number they print
must be what python-control gives from the same gains (here, where its import costs a user nothing).

python-control's route for each loop (guide Lab 5–7): the plant b/s², the derivative on the
measurement, the integrator on the error, closed by ``control.feedback``; its poles, ``damp`` and
``dcgain``; its ``step_info`` on a fine grid for the step metrics (those agree to the grid)."""

import json

import control
import numpy as np
import pytest

from cli_helpers import run

S = control.tf("s")
LOOPS = ("theta", "phi", "psi")


def _design(cmd: str, *args: str) -> dict:
    r = run("design", cmd, "--json", *args)
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def _pd_loop(b: float, kp: float, kd: float, ki: float = 0.0):
    """y/y_c of PD (or PID) on b/s², the derivative on the measurement (guide eq. 7.1)."""
    inner = control.feedback(b / S**2, kd * S)
    return control.minreal(control.feedback((kp + ki / S) * inner, 1), verbose=False)


def _pairs(poles) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in sorted(poles, key=lambda z: (round(z.imag, 9), z.real))]


def _step_info(sys, t_end: float):
    t = np.linspace(0.0, t_end, 200001)
    return control.step_info(sys, T=t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9)), t[1] - t[0]


def _check_pd_loop(j: dict, s: str) -> None:
    b, kp, kd = j[f"b_{s}"], j[f"kp_{s}"], j[f"kd_{s}"]
    cl = _pd_loop(b, kp, kd)
    den = np.asarray(cl.den[0][0], dtype=float)
    assert np.allclose(den / den[0], j[f"char_poly_{s}"], rtol=1e-12, atol=0)
    assert np.allclose(_pairs(control.poles(cl)), j[f"pd_poles_{s}"], rtol=1e-10, atol=1e-12)
    wn, zeta, _ = control.damp(cl, doprint=False)
    assert wn[0] == pytest.approx(j[f"wn_{s}"], rel=1e-12)
    assert zeta[0] == pytest.approx(j[f"zeta_{s}"], rel=1e-12)
    info, dt = _step_info(cl, 12.0 / j[f"wn_{s}"])
    assert info["RiseTime"] == pytest.approx(j[f"tr_{s}"], abs=2 * dt)
    assert info["Overshoot"] == pytest.approx(j[f"overshoot_{s}"], abs=1e-4)


@pytest.mark.parametrize("cmd,args,loops", [
    ("pd", (), ("theta",)), ("pd", ("--loop", "roll", "--wn", "15"), ("phi",)),
    ("slc", (), LOOPS), ("slc", ("--zeta-phi", "0.9", "--a-theta", "15"), LOOPS),
    ("pid", (), LOOPS)])
def test_each_pd_loop_is_python_controls(cmd, args, loops):
    j = _design(cmd, *args)
    for s in loops:
        _check_pd_loop(j, s)


def test_the_inner_loop_and_the_separation_are_python_controls():
    j = _design("slc")
    roll = _pd_loop(j["b_phi"], j["kp_phi"], j["kd_phi"])
    assert float(control.dcgain(roll)) == pytest.approx(j["inner_dc_gain"], rel=1e-12)
    wn_phi = control.damp(roll, doprint=False)[0][0]
    wn_psi = control.damp(_pd_loop(j["b_psi"], j["kp_psi"], j["kd_psi"]), doprint=False)[0][0]
    assert wn_phi / wn_psi == pytest.approx(j["separation"], rel=1e-12)


def test_each_integrator_is_python_controls():
    """k_I's closed loop: its poles, their least damping, stability, the slow real pole, and the
    PID step's overshoot and 2 % settling time, all from python-control's own closed loop."""
    j = _design("pid")
    for s in ("theta", "psi"):
        cl = _pd_loop(j[f"b_{s}"], j[f"kp_{s}"], j[f"kd_{s}"], j[f"ki_{s}"])
        poles = control.poles(cl)
        assert len(poles) == 3
        assert np.allclose(_pairs(poles), j[f"poles_{s}"], rtol=1e-9, atol=1e-12)
        _, zeta, _ = control.damp(cl, doprint=False)
        assert min(zeta) == pytest.approx(j[f"min_zeta_{s}"], rel=1e-9)
        assert j[f"stable_{s}"] is bool(max(p.real for p in poles) < 0)
        real = [p.real for p in poles if abs(p.imag) < 1e-12]
        assert max(real) == pytest.approx(j[f"slow_pole_{s}"], rel=1e-9)
        info, dt = _step_info(cl, 3.0 * j[f"settling_pid_{s}"])
        assert info["Overshoot"] == pytest.approx(j[f"overshoot_pid_{s}"], abs=1e-4)
        assert info["SettlingTime"] == pytest.approx(j[f"settling_pid_{s}"], abs=2 * dt)


def test_the_printed_pole_rates_of_a_large_ki_are_python_controls():
    """k_I,ψ = 1.55 moves the integrator's real pole past the PD pair: the table prints both the
    real pole and the slower pair's decay rate, each of which must be python-control's."""
    ki = 1.55
    j = _design("pid", "--ki-psi", str(ki))
    poles = control.poles(_pd_loop(j["b_psi"], j["kp_psi"], j["kd_psi"], ki))
    real = [p.real for p in poles if abs(p.imag) < 1e-12]
    pair = [p.real for p in poles if abs(p.imag) >= 1e-12]
    assert len(real) == 1 and len(pair) == 2 and max(pair) > real[0]
    out = " ".join(run("design", "pid", "--ki-psi", str(ki)).stdout.split())
    yaw = out[out.index("yaw: k_I"):]
    assert f"real pole {real[0]:.4g} s⁻¹" in yaw, yaw
    assert f"the complex pair decays slower, at {max(pair):.4g} s⁻¹" in yaw, yaw


def test_the_crossing_gain_in_the_json_is_python_controls():
    """``ki_crossing_θ/ψ``, the largest k_I the design model keeps stable: python-control's closed
    loop at that k_I has a pole on the jω axis, is stable just below it and unstable just above."""
    j = _design("pid")
    for s in ("theta", "psi"):
        k = j[f"ki_crossing_{s}"]
        b, kp, kd = j[f"b_{s}"], j[f"kp_{s}"], j[f"kd_{s}"]
        assert k > 0
        at = control.poles(_pd_loop(b, kp, kd, k))
        assert np.min(np.abs(at.real)) < 1e-6 * np.max(np.abs(at))
        assert np.max(control.poles(_pd_loop(b, kp, kd, 0.99 * k)).real) < 0
        assert np.max(control.poles(_pd_loop(b, kp, kd, 1.01 * k)).real) > 0

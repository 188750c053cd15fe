"""What a design predicts, next to what its linear design model and the nonlinear plant do on the
guide's scenarios (Lab 5: ±15° 0.02 Hz square wave on pitch; Lab 6/7: 30° pitch and 50° yaw steps)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wblab.design.gains import Gains
from wblab.design.pid import is_stable
from wblab.params import Params

# (loop, controller kind, pitch reference, yaw reference, duration, which edge to judge)
SCENARIOS = {
    "pd": [("pitch", "square:15:0.02", "0", 50.0, 0)],
    "slc": [("pitch", "step:30@1", "0", 15.0, 0), ("yaw", "0", "step:50@1", 25.0, 0)],
    "pid": [("pitch", "step:30@1", "0", 25.0, 0), ("yaw", "0", "step:50@1", 40.0, 0)],
}


@dataclass(frozen=True)
class Comparison:
    """Rise time (s) and overshoot (%) four ways for one loop and scenario: the prediction, the
    design model simulated, the linear cascade the controller really closes, the nonlinear plant."""

    loop: str
    scenario: str
    predicted: dict
    linear: dict
    cascade: dict
    nonlinear: dict
    max_pwm_command: float
    min_pwm_command: float
    #: Whether the linear cascade's poles are all in the left half-plane: past its own jω
    #: crossing (not the design model's) its step metrics are of a finite window of a growing run.
    cascade_stable: bool = True


def linear_step(closed_loop, t: np.ndarray, t_step: float, size: float):
    """Step metrics of ``closed_loop`` driven by a step of ``size`` at ``t_step`` on the grid t."""
    import control

    from wblab.metrics import step_metrics

    u = np.where(t >= t_step, size, 0.0)
    y = control.forced_response(closed_loop, t, u).outputs
    return step_metrics(t, y, size, y0=0.0, t_step=t_step)


def cascade_loop(kind: str, loop: str, p: Params, gains: Gains):
    """The linear closed loop the reference controller closes, without the design model's
    simplifications: the dirty derivative s/(σs + 1) on θ and ψ, the integrator for pid, and for
    yaw the roll loop's own dynamics instead of its DC gain (python-control block algebra)."""
    import control

    s = control.tf("s")
    dirty = s / (gains.sigma * s + 1)
    if loop == "pitch":
        plant = p.b_theta / s**2
        kp, kd, ki = gains.kp_theta, gains.kd_theta, gains.ki_theta
    else:
        roll = control.feedback(gains.kp_phi * control.feedback(p.b_phi / s**2, gains.kd_phi * s), 1)
        plant = roll * p.b_psi / s**2
        kp, kd, ki = gains.kp_psi, gains.kd_psi, gains.ki_psi
    c_err = kp + (ki / s if kind == "pid" and ki else 0)
    return control.minreal(control.feedback(plant * c_err, 1 + kd * dirty / c_err), verbose=False)


def compare(kind: str, p: Params, gains: Gains, closed_loops: dict, predicted: dict,
            plant_params: Params | None = None) -> list[Comparison]:
    """Run the guide's scenarios for ``kind`` (pd/slc/pid) on the nonlinear plant and the linear
    closed loops (``closed_loops[loop]``, python-control), measured by the same metrics code."""
    from wblab.controllers.reference import reference_controller
    from wblab.metrics import edge_metrics
    from wblab.signals import parse_signal
    from wblab.sim import simulate

    out = []
    for loop, th, ps, duration, edge_index in SCENARIOS[kind]:
        th_sig, ps_sig = parse_signal(th), parse_signal(ps)
        ctrl = reference_controller(kind, p, 0.01, gains)
        traj = simulate(ctrl, plant_params or p, duration=duration, theta_ref=th_sig, psi_ref=ps_sig)
        axis, sig = ("theta", th_sig) if loop == "pitch" else ("psi", ps_sig)
        edge = sig.edges(duration)[edge_index]
        nl = edge_metrics(traj.t, traj.angle(axis), edges=[edge])[0]
        end = sig.edges(duration)[edge_index + 1][0] if len(sig.edges(duration)) > edge_index + 1 else duration
        t_lin = traj.t[traj.t <= end]
        lin = linear_step(closed_loops[loop], t_lin - edge[0] + 1.0, 1.0, edge[2] - edge[1])
        cas_loop = cascade_loop(kind, loop, p, gains)
        cas = linear_step(cas_loop, t_lin - edge[0] + 1.0, 1.0, edge[2] - edge[1])
        out.append(Comparison(
            loop, sig.describe(),
            {"rise_time": predicted[loop]["rise_time"], "overshoot_pct": predicted[loop]["overshoot_pct"]},
            {"rise_time": lin.rise_time, "overshoot_pct": lin.overshoot_pct},
            {"rise_time": cas.rise_time, "overshoot_pct": cas.overshoot_pct},
            {"rise_time": nl.rise_time, "overshoot_pct": nl.overshoot_pct},
            float(np.max(traj.u_cmd)), float(np.min(traj.u_cmd)),
            is_stable(cas_loop.poles()),
        ))
    return out

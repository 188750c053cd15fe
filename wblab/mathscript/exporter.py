"""``wblab export mathscript``: the Lab 7 PID controller written as text for LabVIEW's MathScript
node (guide §7.2, Appendix B.4.2) — the same algorithm, in the same order, as
:class:`wblab.controllers.cascade.CascadeController`, using only what the node accepts.

The node has four state slots, so the state is reduced to fit (``derivative="dirty"``):
``Variable1``/``Variable2`` hold the one-state dirty derivatives of θ and ψ, ``Variable3``/
``Variable4`` the pitch and yaw error integrals; φ̇ comes from the encoders' ``RollRate`` (see the
cascade's docstring for why). With ``derivative="rates"`` the first two slots stay unused.
"""

from __future__ import annotations

import math

from wblab import __version__
from wblab.design.gains import Gains
from wblab.params import PWM_MAX, Params

# Gain1…Gain9 in order: the gains a student tunes on the front panel while flying.
GAIN_SLOTS: tuple[tuple[str, str], ...] = (
    ("kp_theta", "pitch proportional gain (N/rad)"),
    ("kd_theta", "pitch derivative gain (N·s/rad)"),
    ("ki_theta", "pitch integral gain (N/(rad·s))"),
    ("kp_phi", "roll proportional gain (N·m/rad)"),
    ("kd_phi", "roll derivative gain (N·m·s/rad)"),
    ("kp_psi", "yaw proportional gain (rad/rad)"),
    ("kd_psi", "yaw derivative gain (rad·s/rad)"),
    ("ki_psi", "yaw integral gain (rad/(rad·s))"),
    ("sigma", "dirty-derivative time constant sigma (s)"),
)
VARIABLE_SLOTS = {
    "dirty": (
        "dirty-derivative state of the pitch: a low-pass of Pitch (rad)",
        "dirty-derivative state of the yaw: a low-pass of Yaw (rad)",
        "integral of the pitch error (rad·s)",
        "integral of the yaw error (rad·s)",
    ),
    "rates": (
        "unused (derivatives from PitchRate and YawRate)",
        "unused (derivatives from PitchRate and YawRate)",
        "integral of the pitch error (rad·s)",
        "integral of the yaw error (rad·s)",
    ),
}


def gain_slots(gains: Gains) -> list[float]:
    """The nine values for Gain1…Gain9, in :data:`GAIN_SLOTS` order."""
    return [getattr(gains, name) for name, _ in GAIN_SLOTS]


def _num(v: float) -> str:
    # repr keeps every bit, so the exported constants equal the Python controller's.
    return repr(float(v))


def export_pid(params: Params, gains: Gains, *, derivative: str = "dirty", inline_gains: bool = False,
               setpoints: str = "degrees", source: str = "wblab defaults") -> str:
    """MathScript text of the Lab 7 PID controller for these gains and nominal parameters."""
    if derivative not in VARIABLE_SLOTS:
        raise ValueError(f"derivative must be 'dirty' or 'rates', got {derivative!r}")
    g = {name: (_num(getattr(gains, name)) if inline_gains else f"Gain{i}")
         for i, (name, _) in enumerate(GAIN_SLOTS, start=1)}
    gravity = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1
    F_max = 2.0 * PWM_MAX * params.km
    to_rad = "*pi/180" if setpoints == "degrees" else ""
    lines = [
        f"% whirlybird_ctrl.m: Lab 7 PID controller for the MathScript node (guide 7.2, Appendix B).",
        f"% Written by wblab {__version__} from {source}.",
        "% Pitch: PD + integral on F with the Lab 6 feedforward F_ff = gravity*cos(theta_c)/cos(phi_c).",
        "% Roll: PD inner loop on the torque. Yaw: PID outer loop giving the roll command, limited",
        f"% to +-{math.degrees(gains.phi_max):.6g} deg. Integrators hold while their output saturates (anti-windup).",
        "% Units: angles rad, rates rad/s, dt and ElapsedTime ms, "
        f"set points {'degrees' if setpoints == 'degrees' else 'radians'}, CommandL/CommandR PWM 0..100.",
        "%",
        "% Gains (front panel):" if not inline_gains else "% Gains (written into the text; the Gain inputs are not used):",
    ]
    for i, (name, meaning) in enumerate(GAIN_SLOTS, start=1):
        lines.append(f"% Gain{i} = {_num(getattr(gains, name))}  {name}: {meaning}")
    lines.append("%")
    lines.append("% State kept between calls (0 at start):")
    for i, meaning in enumerate(VARIABLE_SLOTS[derivative], start=1):
        lines.append(f"% Variable{i} = {meaning}")
    lines += ["", "Ts = dt/1000;", f"theta_c = PitchSetpoint{to_rad};", f"psi_c = YawSetpoint{to_rad};"]
    if derivative == "dirty":
        lines += [
            f"sigma = {g['sigma']};",
            "% First call: start the dirty derivatives at rest instead of kicking.",
            "if ElapsedTime < 0.5*dt",
            "    Variable1 = Pitch;",
            "    Variable2 = Yaw;",
            "end",
            "Variable1 = (sigma*Variable1 + Ts*Pitch)/(sigma + Ts);",
            "theta_dot = (Pitch - Variable1)/sigma;",
            "Variable2 = (sigma*Variable2 + Ts*Yaw)/(sigma + Ts);",
            "psi_dot = (Yaw - Variable2)/sigma;",
        ]
    else:
        lines += ["theta_dot = PitchRate;", "psi_dot = YawRate;"]
    lines += [
        "",
        "% Yaw (outer loop) -> roll command.",
        "e_psi = psi_c - Yaw;",
        "I_psi = Variable4 + Ts*e_psi;",
        f"phi_c_unsat = {g['kp_psi']}*e_psi - {g['kd_psi']}*psi_dot + {g['ki_psi']}*I_psi;",
        f"phi_c = min(max(phi_c_unsat, -{_num(gains.phi_max)}), {_num(gains.phi_max)});",
        "if phi_c == phi_c_unsat",
        "    Variable4 = I_psi;",
        "end",
        "",
        "% Pitch -> total force, limited to [0, 200 km].",
        "e_theta = theta_c - Pitch;",
        f"F_ff = {_num(gravity)}*cos(theta_c)/cos(phi_c);",
        "I_theta = Variable3 + Ts*e_theta;",
        f"F_unsat = F_ff + {g['kp_theta']}*e_theta - {g['kd_theta']}*theta_dot + {g['ki_theta']}*I_theta;",
        f"F = min(max(F_unsat, 0), {_num(F_max)});",
        "if F == F_unsat",
        "    Variable3 = I_theta;",
        "end",
        "",
        "% Roll (inner loop) -> torque, limited to what the motors can give at this F.",
        f"tau_unsat = {g['kp_phi']}*(phi_c - Roll) - {g['kd_phi']}*RollRate;",
        f"tau_max = {_num(params.d)}*min(F, {_num(F_max)} - F);",
        "tau = min(max(tau_unsat, -tau_max), tau_max);",
        "",
        "% Mix to the motors (guide eqs. 3.5-3.6) and keep the PWM in [0, 100].",
        f"k = 0.5/{_num(params.km)};",
        f"CommandL = min(max(k*(F + tau/{_num(params.d)}), 0), 100);",
        f"CommandR = min(max(k*(F - tau/{_num(params.d)}), 0), 100);",
    ]
    return "\n".join(lines) + "\n"

"""A representative Lab 7 controller written for the MathScript node, with gains that fly it.

The benchmark times it, the tests run it against Octave, and it shows a student the node's idiom:
gains from Gain1..Gain9, state in Variable1..Variable4, set points in degrees, dt in milliseconds.
"""

from __future__ import annotations

# PID on pitch; successive loop closure on yaw (PID outer loop) and roll (PD inner loop); the
# integrators use the trapezoidal rule with anti-windup; mixing to PWM saturated to [0, 100].
PID_CONTROLLER = """\
% Whirlybird controller for the MathScript node (Lab 7): PID on pitch, successive loop closure
% (PID yaw outer loop, PD roll inner loop). Gains from Main.vi; state kept in Variable1..4.
kp_theta = Gain1;  ki_theta = Gain2;  kd_theta = Gain3;
kp_phi = Gain4;    kd_phi = Gain5;
kp_psi = Gain6;    ki_psi = Gain7;    kd_psi = Gain8;
Fe = Gain9;                      % equilibrium force [N]
km = 0.0546;  d = 0.178;         % motor constant [N/PWM], rotor offset [m]
Ts = dt/1000;                    % loop period [s] (dt arrives in ms)
theta_c = PitchSetpoint*pi/180;  % set points arrive in degrees
psi_c = YawSetpoint*pi/180;
% --- longitudinal: PID on pitch, integrator with anti-windup
e_theta = theta_c - Pitch;
int_theta = Variable1;
if abs(PitchRate) < 0.05
  int_theta = int_theta + Ts/2*(e_theta + Variable2);
end
F_tilde = kp_theta*e_theta + ki_theta*int_theta - kd_theta*PitchRate;
F = Fe*cos(Pitch) + F_tilde;
F_max = 2*100*km;
if F > F_max
  F = F_max;
  int_theta = Variable1;         % stop integrating while saturated
elseif F < 0
  F = 0;
  int_theta = Variable1;
end
Variable1 = int_theta;
Variable2 = e_theta;
% --- lateral: yaw outer loop (PID) commands roll; roll inner loop (PD) commands torque
e_psi = psi_c - Yaw;
int_psi = Variable3;
if abs(YawRate) < 0.05
  int_psi = int_psi + Ts/2*(e_psi + Variable4);
end
phi_c = kp_psi*e_psi + ki_psi*int_psi - kd_psi*YawRate;
phi_max = 30*pi/180;
phi_c = max(min(phi_c, phi_max), -phi_max);
tau = kp_phi*(phi_c - Roll) - kd_phi*RollRate;
tau_max = d*(2*100*km - F);
if tau > tau_max
  tau = tau_max;
elseif tau < -tau_max
  tau = -tau_max;
end
Variable3 = int_psi;
Variable4 = e_psi;
% --- mixing: forces to PWM, saturated to [0, 100]
fl = (F + tau/d)/2;
fr = (F - tau/d)/2;
CommandL = fl/km;
CommandR = fr/km;
if CommandL > 100
  CommandL = 100;
elseif CommandL < 0
  CommandL = 0;
end
if CommandR > 100
  CommandR = 100;
elseif CommandR < 0
  CommandR = 0;
end
"""

# Gain1..Gain9 as PID_CONTROLLER reads them (Lab 6/7 magnitudes for the Appendix A whirlybird).
PID_GAINS: dict[str, float] = {
    "Gain1": 10.9, "Gain2": 2.0, "Gain3": 4.35,   # kp, ki, kd on pitch
    "Gain4": 1.94, "Gain5": 0.135,                # kp, kd on roll
    "Gain6": 0.6, "Gain7": 0.05, "Gain8": 0.447,  # kp, ki, kd on yaw
    "Gain9": 5.223,                               # F_e at level flight [N]
}

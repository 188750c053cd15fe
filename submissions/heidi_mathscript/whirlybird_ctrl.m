% Heidi's whirlybird controller for the MathScript node (successive loop closure).
% Gain1 = kp_theta, Gain2 = kd_theta, Gain4 = kp_phi, Gain5 = kd_phi, Gain6 = kp_psi, Gain7 = kd_psi
% Variable1 = previous pitch, Variable2 = previous yaw (for backward-difference rates)
Ts = dt/1000;
theta_c = PitchSetpoint*pi/180;
psi_c = YawSetpoint*pi/180;
if ElapsedTime == 0
    Variable1 = Pitch;
    Variable2 = Yaw;
end
theta_dot = (Pitch - Variable1)/Ts;
psi_dot = (Yaw - Variable2)/Ts;
Variable1 = Pitch;
Variable2 = Yaw;

phi_c = Gain6*(psi_c - Yaw) - Gain7*psi_dot;
if phi_c > 30*pi/180
    phi_c = 30*pi/180;
elseif phi_c < -30*pi/180
    phi_c = -30*pi/180;
end
Fe = (0.891*0.85 - 1*0.3048)*9.81/0.85;
F = Fe*cos(theta_c)/cos(phi_c) + Gain1*(theta_c - Pitch) - Gain2*theta_dot;
tau = Gain4*(phi_c - Roll) - Gain5*RollRate;
km = 0.0546;
d = 0.178;
CommandL = (F + tau/d)/(2*km);
CommandR = (F - tau/d)/(2*km);
CommandL = min(max(CommandL, 0), 100);
CommandR = min(max(CommandR, 0), 100);

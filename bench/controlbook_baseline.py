"""A controlbook-style simulation of the whirlybird, written for the plant benchmark (issue 2).

This is how the BYU controlbook's Python case studies are laid out: a parameters object, a
``Dynamics`` class holding ``self.state`` as a 6×1 numpy column whose ``f(state, u)`` builds M(q),
c(q, q̇), ∂P/∂q and Q as numpy arrays and solves M q̈ = Q − c − ∂P/∂q with ``np.linalg.solve``, an
``rk4_step`` and an ``update(u)`` that saturates the PWM first; a ``Controller`` with
``update(r, y)``; a ``SignalGenerator``; and a short simulation loop.

Only the *style* differs from wblab: the equations are the corrected ones of ``wblab/dynamics.py``
(c's second row has +2φ̇θ̇(J_z − J_y)s_φc_φ, SPEC.md item 1), the numbers come from the same
:class:`wblab.params.Params`, and the controller is the benchmark's one law (sampled pitch PD with
feedback-linearized F_e cos θ, roll/yaw successive loop closure), so the benchmark can compare
speed at equal accuracy. One deliberate departure from the course code: ``h()`` returns the whole
state, because the shared law feeds back the rates (the controlbook's labs estimate them with a
dirty derivative, which would make the two controllers differ).

Run it alone with ``python bench/controlbook_baseline.py`` to print the final state.
"""

from __future__ import annotations

import numpy as np

from wblab.params import Params


class WhirlybirdParam:
    """The controlbook's ``whirlybirdParam.py`` as an object (so it can take a TOML-overridden
    :class:`Params`): physical constants, simulation times, initial state, gains, mixing."""

    def __init__(self, params: Params | None = None, Ts: float = 0.01, t_end: float = 60.0):
        p = params if params is not None else Params()
        # physical parameters (Appendix A)
        self.g, self.l1, self.l2, self.m1, self.m2, self.d = p.g, p.l1, p.l2, p.m1, p.m2, p.d
        self.Jx, self.Jy, self.Jz, self.km = p.Jx, p.Jy, p.Jz, p.km
        # simulation
        self.t_start = 0.0
        self.t_end = t_end
        self.Ts = Ts
        # initial conditions
        self.phi0 = self.theta0 = self.psi0 = 0.0
        self.phidot0 = self.thetadot0 = self.psidot0 = 0.0
        # PWM limits of the motor driver
        self.pwm_min, self.pwm_max = 0.0, 100.0
        # gains: pitch PD, roll (inner) and yaw (outer) loops of successive loop closure
        self.kp_theta, self.kd_theta = 10.9, 4.35
        self.kp_phi, self.kd_phi = 1.94, 0.135
        self.kp_psi, self.kd_psi = 0.6, 0.447
        # [f_l; f_r] = mixing @ [F; tau]  (inverse of F = f_l + f_r, tau = d (f_l - f_r))
        self.mixing = np.linalg.inv(np.array([[1.0, 1.0], [self.d, -self.d]]))


def saturate(u, low_limit, up_limit):
    """Clip a scalar, or each row of a column array, to [low_limit, up_limit]."""
    if isinstance(u, float):
        if u > up_limit:
            u = up_limit
        if u < low_limit:
            u = low_limit
    else:
        for i in range(0, u.shape[0]):
            if u[i][0] > up_limit:
                u[i][0] = up_limit
            if u[i][0] < low_limit:
                u[i][0] = low_limit
    return u


class Dynamics:
    """The whirlybird's full Euler–Lagrange model, guide eq. 3.3, in the controlbook's style."""

    def __init__(self, P: WhirlybirdParam):
        self.P = P
        self.state = np.array([
            [P.phi0],       # roll angle
            [P.theta0],     # pitch angle
            [P.psi0],       # yaw angle
            [P.phidot0],    # roll rate
            [P.thetadot0],  # pitch rate
            [P.psidot0],    # yaw rate
        ])
        self.Ts = P.Ts

    def update(self, u):
        # The input (PWM of the left and right motors, 2x1) is held over one sample period.
        u = saturate(u, self.P.pwm_min, self.P.pwm_max)
        self.rk4_step(u)
        y = self.h()
        return y

    def f(self, state, u):
        # Return xdot = f(x, u).
        P = self.P
        phi = state[0][0]
        theta = state[1][0]
        phidot = state[3][0]
        thetadot = state[4][0]
        psidot = state[5][0]
        pwm_left = u[0][0]
        pwm_right = u[1][0]
        sphi, cphi = np.sin(phi), np.cos(phi)
        sth, cth = np.sin(theta), np.cos(theta)
        mc = P.m1 * P.l1**2 + P.m2 * P.l2**2
        a = P.Jz - P.Jy
        # mass matrix M(q)
        M11 = P.Jx
        M13 = -P.Jx * sth
        M22 = mc + P.Jy * cphi**2 + P.Jz * sphi**2
        M23 = (P.Jy - P.Jz) * sphi * cphi * cth
        M33 = (mc + P.Jy * sphi**2 + P.Jz * cphi**2) * cth**2 + P.Jx * sth**2
        M = np.array([[M11, 0.0, M13],
                      [0.0, M22, M23],
                      [M13, M23, M33]])
        # Coriolis and centripetal terms c(q, qdot); row 2 with the corrected sign
        inner = mc + P.Jy * sphi**2 + P.Jz * cphi**2
        c2m = cphi**2 - sphi**2
        C = np.array([
            [-thetadot**2 * a * sphi * cphi
             + psidot**2 * a * sphi * cphi * cth**2
             - thetadot * psidot * cth * (P.Jx - a * c2m)],
            [psidot**2 * sth * cth * (inner - P.Jx)
             + 2.0 * phidot * thetadot * a * sphi * cphi
             - phidot * psidot * cth * (a * c2m - P.Jx)],
            [thetadot**2 * a * sphi * cphi * sth
             - phidot * thetadot * cth * (P.Jx + a * c2m)
             - 2.0 * phidot * psidot * a * cth**2 * sphi * cphi
             + 2.0 * thetadot * psidot * sth * cth * (P.Jx - inner)],
        ])
        # gradient of the potential energy
        dP_dq = np.array([[0.0],
                          [(P.m1 * P.l1 - P.m2 * P.l2) * P.g * cth],
                          [0.0]])
        # generalized forces from the two motors
        force = P.km * (pwm_left + pwm_right)
        torque = P.d * P.km * (pwm_left - pwm_right)
        Q = np.array([[torque],
                      [P.l1 * force * cphi],
                      [P.l1 * force * cth * sphi - torque * sth]])
        qddot = np.linalg.solve(M, Q - C - dP_dq)
        xdot = np.array([[phidot], [thetadot], [psidot],
                         [qddot[0][0]], [qddot[1][0]], [qddot[2][0]]])
        return xdot

    def h(self):
        # The encoders and rates: the whole state (see the module docstring for why).
        return self.state.copy()

    def rk4_step(self, u):
        # Integrate the ODE with the Runge-Kutta RK4 algorithm over one sample period.
        F1 = self.f(self.state, u)
        F2 = self.f(self.state + self.Ts / 2 * F1, u)
        F3 = self.f(self.state + self.Ts / 2 * F2, u)
        F4 = self.f(self.state + self.Ts * F3, u)
        self.state = self.state + self.Ts / 6 * (F1 + 2 * F2 + 2 * F3 + F4)


class Controller:
    """Pitch PD with feedback-linearized F_e cos θ; roll/yaw successive loop closure."""

    def __init__(self, P: WhirlybirdParam):
        self.P = P
        self.Fe_coef = (P.m1 * P.l1 - P.m2 * P.l2) * P.g / P.l1

    def update(self, r, y):
        P = self.P
        theta_c = r[0][0]
        psi_c = r[1][0]
        phi, theta, psi = y[0][0], y[1][0], y[2][0]
        phidot, thetadot, psidot = y[3][0], y[4][0], y[5][0]
        # longitudinal: equilibrium force at the current pitch plus a PD on the pitch error
        F_tilde = P.kp_theta * (theta_c - theta) - P.kd_theta * thetadot
        force = self.Fe_coef * np.cos(theta) + F_tilde
        # lateral: the yaw (outer) loop commands roll, the roll (inner) loop commands torque
        phi_c = P.kp_psi * (psi_c - psi) - P.kd_psi * psidot
        torque = P.kp_phi * (phi_c - phi) - P.kd_phi * phidot
        # motor forces, then PWM (saturation is the plant's)
        motor_forces = P.mixing @ np.array([[force], [torque]])
        pwm = motor_forces / P.km
        return pwm


class SignalGenerator:
    """Reference signals; ``step`` goes from ``y_offset`` to ``y_offset + amplitude`` at t_step."""

    def __init__(self, amplitude=1.0, frequency=0.001, y_offset=0.0, t_step=0.0):
        self.amplitude = amplitude
        self.frequency = frequency
        self.y_offset = y_offset
        self.t_step = t_step

    def step(self, t):
        if t >= self.t_step:
            out = self.amplitude + self.y_offset
        else:
            out = self.y_offset
        return out

    def square(self, t):
        if t % (1.0 / self.frequency) <= 0.5 / self.frequency:
            out = self.amplitude + self.y_offset
        else:
            out = -self.amplitude + self.y_offset
        return out


def run(P: WhirlybirdParam, theta_step=(np.radians(20.0), 1.0), psi_step=(np.radians(30.0), 5.0)):
    """The simulation loop. Returns the state at each sample time t_k = k·Ts, k = 0 … N, as an
    (N + 1)×6 array, N = (t_end − t_start)/Ts."""
    whirlybird = Dynamics(P)
    controller = Controller(P)
    theta_reference = SignalGenerator(amplitude=theta_step[0], t_step=theta_step[1])
    psi_reference = SignalGenerator(amplitude=psi_step[0], t_step=psi_step[1])
    history = [whirlybird.state[:, 0].copy()]
    y = whirlybird.h()
    n_steps = int(round((P.t_end - P.t_start) / P.Ts))
    for k in range(n_steps):
        # t from the sample index, not t += Ts: accumulated rounding could move a step by a sample
        t = P.t_start + k * P.Ts
        r = np.array([[theta_reference.step(t)], [psi_reference.step(t)]])
        u = controller.update(r, y)
        y = whirlybird.update(u)
        history.append(whirlybird.state[:, 0].copy())
    return np.array(history)


if __name__ == "__main__":
    x = run(WhirlybirdParam())
    print("final state (phi, theta, psi, rates):", np.round(x[-1], 6))

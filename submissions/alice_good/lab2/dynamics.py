"""Lab 2 reference solution: the simplified equations of motion, guide eqs. 2.7 and 2.8 with θ̈ = 0.

State x = (φ, θ, ψ, φ̇, θ̇, ψ̇) in rad and rad/s (the order of Lab 3; the guide's Lab 2 item 3 lists
another). Inputs: the total force F = f_l + f_r (N) and the roll torque τ = d(f_l − f_r) (N·m), as
the sliders of item 5 give them.
"""

import numpy as np


def f(state, force, torque, params):
    """ẋ of the simplified model."""
    P = params
    phi, theta, psi, phidot, thetadot, psidot = state
    # item 5: from (F, τ) back to the two motor forces
    f_l = force / 2 + torque / (2 * P.d)
    f_r = force / 2 - torque / (2 * P.d)
    s, c = np.sin(phi), np.cos(phi)
    phiddot = (psidot**2 * s * c * (P.Jy - P.Jz) + P.d * (f_l - f_r)) / P.Jx            # eq. 2.7
    psiddot = ((-2 * psidot * phidot * s * c * (P.Jy - P.Jz) + P.l1 * (f_l + f_r) * s)
               / (P.m1 * P.l1**2 + P.m2 * P.l2**2 + P.Jy * s**2 + P.Jz * c**2))          # eq. 2.8
    return np.array([phidot, thetadot, psidot, phiddot, 0.0, psiddot])

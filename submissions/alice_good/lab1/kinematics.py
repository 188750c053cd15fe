"""Lab 1 reference solution: the rotation that poses the drawing, and where its key points land.

Frame (guide §1.3, Figure 1.7): origin at the pivot (point 2), i along the rod toward the head,
j to the right, k down (NED). The moving parts rotate roll first, then pitch, then yaw (Lab 1
item 2), so a body-frame point v is at R v in the world frame with R = Rz(ψ) Ry(θ) Rx(φ).
"""

import numpy as np


def rot_x(phi):
    """Roll about i by φ."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(theta):
    """Pitch about j by θ."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(psi):
    """Yaw about k by ψ."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotate(points, phi, theta, psi):
    """3×N body-frame points (columns) to the world frame: roll, then pitch, then yaw."""
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi) @ np.asarray(points, dtype=float)


def key_points(phi, theta, psi, params):
    """The head and the two rotor centres ℓ1 along the rod (the rotors d to either side of it:
    left is −j), and the counterweight ℓ2 behind the pivot, in metres in the world frame.

    The counterweight does not roll, but a roll about i leaves every point on the rod's axis
    where it is, so the same R places it."""
    body = np.array([[params.l1, params.l1, params.l1, -params.l2],
                     [0.0, -params.d, params.d, 0.0],
                     [0.0, 0.0, 0.0, 0.0]])
    world = rotate(body, phi, theta, psi)
    return {"head": world[:, 0], "left_rotor": world[:, 1], "right_rotor": world[:, 2],
            "counterweight": world[:, 3]}
